# expect: 4:22 material.pressure | got true (expected a number)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
material: {pressure: true}
time: {duration: 1.0, step: 0.1}
