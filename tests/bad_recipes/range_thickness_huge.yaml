# a thickness past the scene extent.
# expect: 6:23 material.thickness | got the number 100000 (expected a length in [1e-06, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
material: {thickness: 1e5}
