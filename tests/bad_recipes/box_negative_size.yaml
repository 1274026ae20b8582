# expect: 6:31 colliders.0.box.size | got [1.0, -1.0, 1.0] (expected three sizes > 0)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
colliders:
  - box: {center: [0, 0, -1], size: [1, -1, 1]}
