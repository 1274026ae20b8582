# expect: 9:15 rules.productions.0.match | unknown symbol 'tpi' (did you mean 'tip'?
# expect: 10:7 rules.productions.1 | a production needs exactly one action: split, spawn, stop, set
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools: [{spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.3, growth: {d1: 1.2, d2: 1.2}}}]
rules:
  productions:
    - {match: tpi, split: {into: 2, spread: 0.1}}
    - {match: tip, age: {min: 1}}
