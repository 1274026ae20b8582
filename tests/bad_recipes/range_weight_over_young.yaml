# a weight per unit area beyond the Young's modulus, like a pressure: past any material.
# expect: 6:42 material.gravity.weight | got 3, more than young = 2 (expected weight <= young)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
material: {young: 2.0, gravity: {weight: 3.0}}
constraints:
  - pin: {select: {vertex: 0}}
