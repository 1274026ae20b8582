# expect: 6:22 tools.0.curve.points | got 1 item (expected at least 2)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - curve: {name: c, points: [{vertex: 0}], radius: 0.1}
