# an edge of 5e-324.
# expect: 4:45 mesh.edge | got the number 4.94066e-324 (expected a length in [1e-06, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 5e-324}
time: {duration: 1.0, step: 0.1}
