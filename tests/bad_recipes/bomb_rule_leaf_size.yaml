# expect: 9:50 rules.productions.0.leaf.length | a blade of 10000 x 10000 at edge 0.3 takes up to 1,111,222,225 vertices, over limits.max_vertices = 200,000
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 0.4, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
rules:
  productions:
    - {match: tip, leaf: {distance: 0.3, length: 10000, width: 10000}}
