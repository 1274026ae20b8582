# a vertex number of 10^30.
# expect: 7:28 constraints.0.pin.select.vertex | got the integer 1000000000000000000000000000000 (expected <= 1,000,000,000)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
constraints:
  - pin: {select: {vertex: 1000000000000000000000000000000}}
