# a force tolerance of 1e300 (every solve stops at once).
# expect: 6:27 solver.force_tolerance | got the number 1e+300 (expected a force tolerance in [1e-16, 1000])
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
solver: {force_tolerance: 1e300}
