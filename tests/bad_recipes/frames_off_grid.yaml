# expect: 4:50 time.frames.every | every 0.25 is not a whole number of steps of 0.1 (expected a multiple of time.step)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1, frames: {every: 0.25}}
