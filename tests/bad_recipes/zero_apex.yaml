# expect: 8:12 tools.0.spot.at.apex | got [0, 0, 0] (expected a non-zero direction)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - spot:
      name: a
      at: {apex: [0, 0, 0]}
      radius: 0.3
      growth: {d1: 1.1, d2: 1.1}
