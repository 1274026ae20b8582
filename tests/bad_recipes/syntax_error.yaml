# expect: 3:7 - | YAML syntax error: a '{' mapping that is not closed
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2
time: {duration: 1.0, step: 0.1}
