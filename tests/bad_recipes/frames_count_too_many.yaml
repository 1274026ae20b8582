# expect: 7:19 time.frames.count | count 20 is more than the 10 steps
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time:
  duration: 1.0
  step: 0.1
  frames: {count: 20}
