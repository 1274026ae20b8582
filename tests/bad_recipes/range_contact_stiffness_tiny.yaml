# a contact stiffness of 1e-300.
# expect: 6:37 contact.stiffness | got the number 1e-300 (expected a stiffness ratio in [1e-06, 1e+06])
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
contact: {enabled: true, stiffness: 1e-300}
