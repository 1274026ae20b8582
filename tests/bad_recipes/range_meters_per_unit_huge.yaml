# 1e300 metres per unit (GLB overflows).
# expect: 6:27 output.meters_per_unit | got the number 1e+300 (expected a scale in [1e-09, 1e+09] metres per model unit)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
output: {meters_per_unit: 1e300}
