# expect: 4:42 material.pressure_mode | volume pressure needs a closed mesh, and a disc is open
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
material: {pressure: 0.1, pressure_mode: volume}
time: {duration: 1.0, step: 0.1}
