# a growth angle of 1e300 degrees.
# expect: 6:35 growth.angle | got the number 1e+300 (expected an angle in [-3600, 3600] degrees)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
growth: {d1: 1.2, d2: 1.0, angle: 1e300}
