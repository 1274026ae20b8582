# a curve pace list with 1e-300.
# expect: 7:108 tools.0.curve.pace.1 | got the number 1e-300 (expected a pace in [1e-06, 1e+06] per time unit)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - curve: {name: c, points: [{apex: [1, 0, 0]}, {apex: [0, 1, 0]}], radius: 0.1, d_normal: 1.5, pace: [1, 1e-300]}
