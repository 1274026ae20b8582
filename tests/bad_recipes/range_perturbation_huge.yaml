# a perturbation of 1e300 edge lengths.
# expect: 6:24 solver.perturbation | got the number 1e+300 (expected <= 1)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
solver: {perturbation: 1e300}
