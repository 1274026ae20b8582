# The run folder is named after the recipe: a name that is a path must be refused.
# expect: 3:7 name | got the string 'runs/demo' (expected letters, digits, '_', '.' and '-' only)
name: "runs/demo"
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
