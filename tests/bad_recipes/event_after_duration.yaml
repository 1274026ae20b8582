# expect: 8:9 events.0.at | at 12 is after the end of the run (expected 0 <= at <= duration 10)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 10.0, step: 0.5}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.4, growth: {d1: 1.2, d2: 1.2}}
events:
  - at: 12
    stop: {tool: tip}
