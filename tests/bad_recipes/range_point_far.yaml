# a spot at 1e300 grew in the wrong place with numpy warnings.
# expect: 7:36 tools.0.spot.at.point.0 | got the number 1e+300 (expected a coordinate in [-10000, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {point: [1e300, 0, 0]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
