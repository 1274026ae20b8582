# an apex direction whose squared norm overflows.
# expect: 8:35 tools.0.spot.at.apex.0 | got the number 1e+200 (expected a coordinate in [-10000, 10000] model units)
# expect: 8:42 tools.0.spot.at.apex.1 | got the number 1e+200 (expected a coordinate in [-10000, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [1e200, 1e200, 0]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
