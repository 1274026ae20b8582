# expect: 4:3 - | YAML syntax error: 'radius 1.0' is a key with no ':' after it
name: t
mesh:
  radius 1.0
  shape: disc
  edge: 0.2
time: {duration: 1.0, step: 0.1}
