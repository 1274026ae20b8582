# a denormal thickness made the stiffness exactly singular.
# expect: 6:23 material.thickness | got the number 9.99989e-321 (expected a length in [1e-06, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
material: {thickness: 1e-320}
