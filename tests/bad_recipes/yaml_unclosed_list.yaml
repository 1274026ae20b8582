# expect: 6:8 - | YAML syntax error: a '[' list that is not closed with ']' (PyYAML stopped at line 7
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
output:
  lod: [0.5, 0.25
  formats: [ply]
