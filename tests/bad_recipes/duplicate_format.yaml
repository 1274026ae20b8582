# expect: 5:30 output.formats.2 | 'ply' is listed twice
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
output: {formats: [ply, obj, ply]}
