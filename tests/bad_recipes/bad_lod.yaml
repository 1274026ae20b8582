# expect: 5:21 output.lod.1 | got the number 1.5 (expected a fraction of the face count, in (0, 1))
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
output: {lod: [0.5, 1.5]}
