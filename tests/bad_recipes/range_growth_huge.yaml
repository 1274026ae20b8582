# a growth factor of 1e300 per unit time.
# expect: 7:72 tools.0.spot.growth.d1 | got the number 1e+300 (expected a growth factor in [0.001, 1000] per time unit)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1e300, d2: 1.5}}
