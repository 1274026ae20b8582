# a plasticity threshold of 1e300.
# expect: 6:36 material.plasticity.threshold | got the number 1e+300 (expected a ratio in [0, 1000])
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
material: {plasticity: {threshold: 1e300, rate: 0.5}}
