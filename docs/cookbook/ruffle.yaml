# docs/cookbook.md, "A ruffled edge": a disc that grows only near its border.
name: ruffle
seed: 1
mesh: {shape: disc, radius: 1.0, edge: 0.06}
material: {thickness: 0.01, bending: hinge}
time: {duration: 2.0, step: 0.1}
solver: {perturbation: 1.0e-4, max_iterations: 3000}    # a little seeded noise lets the flat sheet buckle
tools:
  - surface:
      name: rim
      region: {boundary: {within: 0.15}}    # within 0.15 of the border
      growth: {d1: 1.25, d2: 1.25}
output: {formats: [ply]}
