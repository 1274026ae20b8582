# expect: 5:1 - | a second YAML document ('---')
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
---
name: u
