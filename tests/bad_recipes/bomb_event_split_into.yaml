# one event splitting a spot into a million.
# expect: 9:40 events.0.split.into | got the integer 1000000 (expected <= 16)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
events:
  - {at: 0.5, split: {tool: tip, into: 1000000, spread: 0.2}}
