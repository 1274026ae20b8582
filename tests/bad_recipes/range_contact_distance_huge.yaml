# a contact distance of 1e300.
# expect: 6:36 contact.distance | got the number 1e+300 (expected a length in [1e-06, 10000] model units)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
contact: {enabled: true, distance: 1e300}
