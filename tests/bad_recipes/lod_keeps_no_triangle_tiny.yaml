# expect: 5:16 output.lod.0 | 1e-300 of 320 triangles keeps 0
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
output: {lod: [1e-300]}
