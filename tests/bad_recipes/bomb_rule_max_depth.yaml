# a split-forever rule a billion generations deep.
# expect: 9:23 rules.limits.max_depth | got the integer 1000000000 (expected <= 64)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
rules:
  limits: {max_depth: 1000000000}
  productions:
    - {match: tip, split: {into: 2, spread: 0.2}}
