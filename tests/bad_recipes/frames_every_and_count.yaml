# expect: 4:34 time.frames | has 'every' and 'count' (expected exactly one of: every, count)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1, frames: {every: 0.5, count: 2}}
