# an apex direction whose squared norm underflows.
# expect: 7:28 tools.0.spot.at.apex | got [1e-200, 0.0, 0.0] (expected a direction with a component of at least 1e-06 in size)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [1e-200, 0, 0]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
