# expect: 3:29 mesh.radius | got the string '1' (expected a number; remove the quotes)
name: t
mesh: {shape: disc, radius: "1", edge: 0.2}
time: {duration: 1.0, step: 0.1}
