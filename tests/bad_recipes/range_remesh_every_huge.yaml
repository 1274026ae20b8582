# remeshing every 1e12 steps.
# expect: 6:17 remesh.every | got the integer 1000000000000 (expected <= 1,000,000)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
remesh: {every: 1000000000000}
