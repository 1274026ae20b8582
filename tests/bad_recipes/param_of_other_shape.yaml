# expect: 3:21 mesh.width | unknown key 'width' (expected one of: shape, edge, radius)
name: t
mesh: {shape: disc, width: 2.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
