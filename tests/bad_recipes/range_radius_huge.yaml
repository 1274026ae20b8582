# a sphere of radius 1e300.
# expect: 4:34 mesh.radius | got the number 1e+300 (expected a length in [1e-06, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1e300, edge: 0.3}
time: {duration: 1.0, step: 0.1}
