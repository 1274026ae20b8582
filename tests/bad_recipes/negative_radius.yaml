# expect: 5:11 mesh.radius | got the integer -1 (expected > 0)
name: t
mesh:
  shape: icosphere
  radius: -1
  edge: 0.2
time: {duration: 1.0, step: 0.1}
