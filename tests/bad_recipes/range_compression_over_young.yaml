# compression_pressure beyond young.
# expect: 6:34 material.compression_pressure | got 5, more than young = 1 in size (expected |compression_pressure| <= young)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
material: {compression_pressure: 5}
