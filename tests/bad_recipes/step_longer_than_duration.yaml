# expect: 4:27 time.step | step 2 is longer than duration 1 (expected step <= duration)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1, step: 2}
