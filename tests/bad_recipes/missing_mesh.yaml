# expect: 2:1 mesh | missing required key 'mesh'
name: t
time: {duration: 1.0, step: 0.1}
