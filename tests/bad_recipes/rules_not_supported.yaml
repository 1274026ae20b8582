# expect: 5:1 rules | rules are not supported yet (issue 5)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
rules:
  - {match: tip, split: 2}
