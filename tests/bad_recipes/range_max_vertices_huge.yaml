# a vertex budget of 10^30.
# expect: 6:24 limits.max_vertices | got the integer 1000000000000000000000000000000 (expected <= 100,000,000)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
limits: {max_vertices: 1000000000000000000000000000000}
