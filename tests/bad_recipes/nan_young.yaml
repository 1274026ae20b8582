# expect: 4:19 material.young | got the number nan (expected a finite number)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
material: {young: .nan}
time: {duration: 1.0, step: 0.1}
