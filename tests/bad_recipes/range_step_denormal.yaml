# a time step of 1e-320.
# expect: 6:18 time.duration | got the number 9.99999e-319 (expected a time span in [1e-06, 1e+06] time units)
# expect: 6:32 time.step | got the number 9.99989e-321 (expected a time span in [1e-06, 1e+06] time units)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1e-318, step: 1e-320}
