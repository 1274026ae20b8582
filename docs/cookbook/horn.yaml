# docs/cookbook.md, "A horn": the bulb's spot, growing more along the meridians than around them.
name: horn
seed: 1
mesh: {shape: icosphere, radius: 1.0, edge: 0.12}
material: {thickness: 0.02, bending: hinge, pressure: 0.01}
time: {duration: 3.0, step: 0.1}
tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}
      radius: 0.7
      kernel: smooth
      growth: {d1: 1.8, d2: 1.1}    # d1 radial (towards the tip), d2 around it
output: {formats: [ply]}
