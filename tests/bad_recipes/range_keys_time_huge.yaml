# an activation key at t = 1e300.
# expect: 7:115 tools.0.spot.activation.keys.1 | time 1e+300 is past 1e+06 (expected a time in [0, 1e+06])
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}, activation: {keys: [[0, 0], [1e300, 1]]}}
