# a box collider 1e300 wide.
# expect: 7:31 colliders.0.box.size | got the number 1e+300 (expected a length in [1e-06, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
colliders:
  - box: {center: [0, 0, -5], size: [1e300, 1, 1]}
