# expect: 6:18 output.formats.1 | got the string 'fbx' (expected 'ply', 'obj', 'glb' or 'stl')
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
output:
  formats: [ply, fbx]
