# a rule condition bound of 1e300.
# expect: 10:31 rules.productions.0.age.min | got the number 1e+300 (expected a bound in [-1e+09, 1e+09])
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
rules:
  productions:
    - {match: tip, age: {min: 1e300}, stop: true}
