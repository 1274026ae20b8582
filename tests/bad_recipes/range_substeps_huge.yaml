# a million substeps per step.
# expect: 6:20 solver.substeps | got the integer 1000000 (expected <= 1,000)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
solver: {substeps: 1000000}
