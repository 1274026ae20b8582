# expect: 6:5 tools.0 | has 'spot' and 'curve' (expected exactly one of: spot, curve, surface)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: a, at: {vertex: 0}, radius: 0.3, growth: {d1: 1.1, d2: 1.1}}
    curve: {name: b, points: [{vertex: 0}, {vertex: 5}], radius: 0.1}
