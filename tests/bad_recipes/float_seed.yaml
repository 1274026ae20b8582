# expect: 3:7 seed | got the number 1.5 (expected an integer)
name: t
seed: 1.5
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
