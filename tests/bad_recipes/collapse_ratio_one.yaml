# expect: 5:44 remesh.collapse_ratio | got the number 1.2 (expected < 1)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
remesh: {split_ratio: 1.5, collapse_ratio: 1.2}
