# expect: 8:51 events.0.split.spread | spread 0.5 is larger than the radius of 'tip' (0.3)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.3, growth: {d1: 1.1, d2: 1.1}}
events:
  - {at: 0.5, split: {tool: tip, into: 3, spread: 0.5}}
