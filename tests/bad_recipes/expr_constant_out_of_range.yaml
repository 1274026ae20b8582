# a constant d1 expression of 1e300.
# expect: 7:57 tools.0.surface.field.d1 | '10^300' is 1e+300 (expected a growth factor in [0.001, 1000])
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {all: true}, field: {d1: "10^300", d2: "1"}}
