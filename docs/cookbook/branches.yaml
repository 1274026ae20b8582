# docs/cookbook.md, "Branches": a small spot that splits into three after one time unit.
name: branches
seed: 1
mesh: {shape: icosphere, radius: 1.0, edge: 0.1}
material: {thickness: 0.02, bending: hinge, pressure: 0.01}
time: {duration: 4.0, step: 0.1}
tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}
      radius: 0.3
      kernel: smooth
      growth: {d1: 2.0, d2: 1.2}
events:
  - {at: 1.0, split: {tool: tip, into: 3, spread: 0.3}}    # children tip.1, tip.2, tip.3
output: {formats: [ply]}
