# docs/cookbook.md, "A bulb": one isotropic hot spot at the top of a slightly pressurised sphere.
name: bulb
seed: 1
mesh: {shape: icosphere, radius: 1.0, edge: 0.12}
material: {thickness: 0.02, bending: hinge, pressure: 0.01}
time: {duration: 3.0, step: 0.1}
tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}    # the vertex furthest along +z
      radius: 0.7
      kernel: smooth
      growth: {d1: 1.6, d2: 1.6}    # the same in both directions: a round bulb
output: {formats: [ply], attributes: [growth]}
