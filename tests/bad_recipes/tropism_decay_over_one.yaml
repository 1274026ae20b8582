# expect: 7:42 tools.0.spot.tropism.decay | got the number 1.5 (expected <= 1)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: s, at: {point: [0, 0, 0]}, radius: 0.3, growth: {d1: 2, d2: 2}, track: true,
           tropism: {strength: 1, decay: 1.5}}
