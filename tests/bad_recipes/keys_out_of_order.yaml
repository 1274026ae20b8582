# expect: 12:32 tools.0.spot.activation.keys.2 | time 0.5 does not come after 1 (expected increasing times)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 2.0, step: 0.1}
tools:
  - spot:
      name: a
      at: {vertex: 0}
      radius: 0.3
      growth: {d1: 1.1, d2: 1.1}
      activation:
        keys: [[0, 0], [1, 1], [0.5, 0]]
