# a pressure beyond the Young's modulus: past any material.
# expect: 6:34 material.pressure | got -3, more than young = 2 in size (expected |pressure| <= young)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
material: {young: 2.0, pressure: -3.0}
