# a leaf blade 1e300 long.
# expect: 10:50 rules.productions.0.leaf.length | got the number 1e+300 (expected a length in [1e-06, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
rules:
  productions:
    - {match: tip, leaf: {distance: 0.4, length: 1e300, width: 0.1}}
