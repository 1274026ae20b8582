# expect: 9:28 events.1.stop.tool | tool 'tip' no longer exists at t=0.8: it was split at t=0.5 into tip.1, tip.2
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.3, growth: {d1: 1.1, d2: 1.1}}
events:
  - {at: 0.5, split: {tool: tip, into: 2, spread: 0.2}}
  - {at: 0.8, stop: {tool: tip}}
  - {at: 0.9, stop: {tool: tip.2}}
