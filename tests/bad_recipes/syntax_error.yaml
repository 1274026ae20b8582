# expect: 4:5 - | YAML syntax error
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2
time: {duration: 1.0, step: 0.1}
