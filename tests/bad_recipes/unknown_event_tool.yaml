# expect: 8:29 events.0.split.tool | unknown tool 'tpi' (did you mean 'tip'?
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 10.0, step: 0.5}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.4, growth: {d1: 1.2, d2: 1.2}}
events:
  - {at: 3.0, split: {tool: tpi, into: 2, spread: 0.2}}
