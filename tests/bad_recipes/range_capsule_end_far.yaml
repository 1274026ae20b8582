# a capsule end at -1e300.
# expect: 7:33 colliders.0.capsule.b.0 | got the number -1e+300 (expected a coordinate in [-10000, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
colliders:
  - capsule: {a: [0, 0, 3], b: [-1e300, 0, 3], radius: 0.2}
