# a normalisation factor of 1e300.
# expect: 7:112 tools.0.curve.normalize.factor | got the number 1e+300 (expected a ratio in [0, 1000])
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - curve: {name: c, around: {apex: [0, 0, 1], distance: 0.3}, radius: 0.1, d_normal: 1.5, normalize: {factor: 1e300}}
