# expect: 3:53 mesh.edge | edge 3 is larger than the rectangle's smaller side (1) (expected edge <= smaller side)
name: t
mesh: {shape: rectangle, width: 4, height: 1, edge: 3}
time: {duration: 1.0, step: 0.1}
