# a painted d1 of 1e300.
# expect: 10:59 tools.0.surface.interpolate.points.0.d1 | got the number 1e+300 (expected a growth factor in [0.001, 1000] per time unit)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface:
      name: s
      region: {all: true}
      interpolate: {points: [{at: {point: [0, 0, 0]}, d1: 1e300, d2: 1.0}]}
