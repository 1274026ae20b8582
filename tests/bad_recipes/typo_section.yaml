# expect: 4:1 materail | did you mean 'material'?
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
materail: {young: 2.0}
time: {duration: 1.0, step: 0.1}
