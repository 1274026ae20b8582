# expect: 7:12 tools.0.spot.tropism | a tropism steers a tracked tip: it needs track: true on this spot
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: s, at: {point: [0, 0, 0]}, radius: 0.3, growth: {d1: 2, d2: 2},
           tropism: {strength: 1}}
