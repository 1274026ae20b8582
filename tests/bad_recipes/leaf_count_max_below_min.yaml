# expect: 9:89 rules.productions.0.leaf.count.max | max 2 is below min 5 (expected min <= max)
name: t
mesh: {shape: icosphere, radius: 0.5, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: apex, at: {apex: [0, 0, 1]}, radius: 0.4, growth: {d1: 2, d2: 2}}
rules:
  productions:
    - {match: apex, leaf: {distance: 0.3, length: 0.2, width: 0.1, count: {min: 5, max: 2}}}
