# expect: 7:3 mesh.edge | duplicate key 'edge' (first defined at line 6)
name: t
mesh:
  shape: disc
  radius: 1.0
  edge: 0.2
  edge: 0.1
time: {duration: 1.0, step: 0.1}
