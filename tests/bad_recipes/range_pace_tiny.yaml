# a surface pace of 1e-300.
# expect: 7:79 tools.0.surface.pace | got the number 1e-300 (expected a pace in [1e-06, 1e+06] per time unit)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {all: true}, growth: {d1: 1.2, d2: 1.2}, pace: 1e-300}
