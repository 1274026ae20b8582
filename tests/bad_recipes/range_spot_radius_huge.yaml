# a spot radius of 1e300.
# expect: 7:54 tools.0.spot.radius | got the number 1e+300 (expected a length in [1e-06, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 1e300, growth: {d1: 1.5, d2: 1.5}}
