# a split ratio of 1e300 (never splits).
# expect: 6:23 remesh.split_ratio | got the number 1e+300 (expected <= 10)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
remesh: {split_ratio: 1e300}
