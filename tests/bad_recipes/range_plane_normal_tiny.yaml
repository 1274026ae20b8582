# a plane normal of 1e-300.
# expect: 7:32 colliders.0.plane.normal | got [0.0, 0.0, 1e-300] (expected a direction with a component of at least 1e-06 in size)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
colliders:
  - plane: {point: [0, 0, -2], normal: [0, 0, 1e-300]}
