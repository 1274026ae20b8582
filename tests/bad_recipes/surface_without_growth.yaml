# expect: 6:14 tools.0.surface.growth | missing required key 'growth' (a surface that is not rigid needs growth, bend or both)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: band, region: {height: {min: 0.2}}}
