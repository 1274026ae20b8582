# a rigid surface 1e300 times stiffer.
# expect: 7:69 tools.0.surface.stiffness | got the number 1e+300 (expected a stiffness ratio in [1e-06, 1e+06])
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {all: true}, rigid: true, stiffness: 1e300}
