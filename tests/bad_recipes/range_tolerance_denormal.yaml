# a solver tolerance of 1e-320 (never met).
# expect: 6:21 solver.tolerance | got the number 9.99989e-321 (expected a tolerance in [1e-16, 1])
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
solver: {tolerance: 1e-320}
