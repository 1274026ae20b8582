# expect: 5:16 output.lod.0 | got the integer 50 (expected a fraction of the face count, in (0, 1); 50% is 0.5)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
output: {lod: [50, 0.2]}
