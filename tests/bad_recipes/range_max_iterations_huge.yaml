# a billion iterations per solve.
# expect: 6:26 solver.max_iterations | got the integer 1000000000 (expected <= 1,000,000)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
solver: {max_iterations: 1000000000}
