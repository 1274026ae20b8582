# a sector centred at 1e300 degrees.
# expect: 7:50 tools.0.surface.region.sector.center | got the number 1e+300 (expected an angle in [-3600, 3600] degrees)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {sector: {center: 1e300, width: 10}}, growth: {d1: 1.2, d2: 1.2}}
