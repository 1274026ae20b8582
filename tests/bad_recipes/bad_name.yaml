# expect: 2:7 name | got the string 'my shape' (expected letters, digits, '_', '.' and '-' only)
name: my shape
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
