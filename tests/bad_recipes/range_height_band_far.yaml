# a height band at 1e300.
# expect: 7:47 tools.0.surface.region.height.min | got the number 1e+300 (expected a coordinate in [-10000, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {height: {min: 1e300}}, growth: {d1: 1.2, d2: 1.2}}
