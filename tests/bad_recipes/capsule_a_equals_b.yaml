# expect: 6:30 colliders.0.capsule.b | a capsule needs two distinct end points
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
colliders:
  - capsule: {a: [0, 0, -3], b: [0, 0, -3], radius: 0.5}
