# expect: 5:31 remesh.adaptive.min_edge | 0.3 is above remesh.edge = 0.2 (the coarsest, flat size)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
remesh: {adaptive: {min_edge: 0.3}}
