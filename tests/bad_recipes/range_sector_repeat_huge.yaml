# a sector repeated 10^9 times.
# expect: 7:60 tools.0.surface.region.sector.repeat | got the integer 1000000000 (expected <= 360)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {sector: {width: 1, repeat: 1000000000}}, growth: {d1: 1.2, d2: 1.2}}
