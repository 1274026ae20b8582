# expect: 8:29 events.0.split.tool | only spots can split, and 'rim' is a curve
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - curve: {name: rim, points: [{vertex: 0}, {vertex: 5}], radius: 0.1, d_tangent: 1.2}
events:
  - {at: 0.5, split: {tool: rim, into: 2, spread: 0.1}}
