# an arc of 1e-300 degrees (its points coincide).
# expect: 7:68 tools.0.curve.around.arc | got the number 1e-300 (expected >= 0.1)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - curve: {name: c, around: {apex: [0, 0, 1], distance: 0.3, arc: 1e-300}, radius: 0.1, d_normal: 1.5}
