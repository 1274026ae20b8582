# expect: 6:5 tools.0.curve | a curve needs exactly one of: points, around
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - curve:
      name: ring
      points: [{vertex: 0}, {vertex: 4}]
      around: {apex: [0, 0, 1], distance: 0.3}
      radius: 0.1
