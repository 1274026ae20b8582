# a growth factor of 1e-300 (log of it is -690 per unit time).
# expect: 6:19 growth.uniform | got the number 1e-300 (expected a growth factor in [0.001, 1000] per time unit)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
growth: {uniform: 1e-300}
