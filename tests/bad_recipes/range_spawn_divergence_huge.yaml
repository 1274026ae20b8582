# a leaf divergence of 1e300 degrees.
# expect: 10:69 rules.productions.0.spawn.divergence | got the number 1e+300 (expected an angle in [-3600, 3600] degrees)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
rules:
  productions:
    - {match: tip, spawn: {distance: 0.3, radius: 0.05, divergence: 1e300}}
