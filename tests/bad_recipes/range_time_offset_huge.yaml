# a time offset of -1e300.
# expect: 7:86 tools.0.surface.time_offset | got the number -1e+300 (expected a time offset in [-1e+06, 1e+06] time units)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {all: true}, growth: {d1: 1.2, d2: 1.2}, time_offset: -1e300}
