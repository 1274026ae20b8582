# expect: 5:1 colour | unknown key 'colour'
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
colour: red
