# a frame count of 10^12.
# expect: 5:50 time.frames.count | got the integer 1000000000000 (expected <= 1,000,000)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1, frames: {count: 1000000000000}}
