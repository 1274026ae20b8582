# pressure 1e308 stalled on the untouched sphere and ended `done`.
# expect: 6:22 material.pressure | got the number 1e+308 (expected a pressure in [-1e+12, 1e+12] force per area)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
material: {pressure: 1e308}
