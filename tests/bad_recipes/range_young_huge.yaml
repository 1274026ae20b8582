# a Young's modulus of 1e300.
# expect: 6:19 material.young | got the number 1e+300 (expected a modulus in [1e-09, 1e+12] force per area)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
material: {young: 1e300}
