# expect: 5:1 tools | got a mapping (expected a list)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  spot: {name: a, at: {vertex: 0}, radius: 0.3, growth: {d1: 1.1, d2: 1.1}}
