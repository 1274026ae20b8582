# expect: 6:3 material.youngs | did you mean 'young'?
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
material:
  poisson: 0.3
  youngs: 2.0
time: {duration: 1.0, step: 0.1}
