# a time budget of 1e300 seconds.
# expect: 6:23 limits.max_seconds | got the number 1e+300 (expected a number of seconds in [0.001, 1e+07] seconds)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
limits: {max_seconds: 1e300}
