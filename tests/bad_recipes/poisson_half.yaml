# expect: 4:33 material.poisson | got the number 0.5 (expected < 0.5)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
material: {young: 1.0, poisson: 0.5}
time: {duration: 1.0, step: 0.1}
