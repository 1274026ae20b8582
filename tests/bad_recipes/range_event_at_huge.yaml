# an event time of 1e300.
# expect: 9:10 events.0.at | got the number 1e+300 (expected a time in [0, 1e+06] time units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
events:
  - {at: 1e300, stop: {tool: tip}}
