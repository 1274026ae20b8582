# expect: 5:31 output.attributes | attributes are written only to ply and glb (formats has obj, stl)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
output: {formats: [obj, stl], attributes: [growth]}
