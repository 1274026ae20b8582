# expect: 6:14 colliders.0.sphere.center | got 2 numbers (expected 3: [x, y, z])
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
colliders:
  - sphere: {center: [0, 1], radius: 0.5}
