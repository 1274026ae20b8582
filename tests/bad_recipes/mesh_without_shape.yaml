# expect: 3:1 mesh | needs exactly one of: shape, file (has: radius, edge)
name: t
mesh:
  radius: 1.0
  edge: 0.2
time: {duration: 1.0, step: 0.1}
