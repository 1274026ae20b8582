# a duration of 1e300.
# expect: 6:18 time.duration | got the number 1e+300 (expected a time span in [1e-06, 1e+06] time units)
# expect: 6:31 time.step | got the number 1e+299 (expected a time span in [1e-06, 1e+06] time units)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1e300, step: 1e299}
