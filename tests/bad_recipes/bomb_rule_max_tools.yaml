# a split-forever rule with a budget of a billion spots.
# expect: 9:38 rules.limits.max_tools | got the integer 1000000000 (expected <= 256)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
rules:
  limits: {max_depth: 64, max_tools: 1000000000}
  productions:
    - {match: tip, split: {into: 2, spread: 0.2}}
