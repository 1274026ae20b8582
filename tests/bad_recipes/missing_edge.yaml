# expect: 3:1 mesh.edge | missing required key 'edge'
name: t
mesh:
  shape: rectangle
  width: 2.0
time: {duration: 1.0, step: 0.1}
