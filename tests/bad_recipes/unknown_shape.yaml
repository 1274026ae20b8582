# expect: 3:15 mesh.shape | got the string 'hexagon' (expected 'icosphere', 'disc', 'rectangle', 'cylinder' or 'triangle')
name: t
mesh: {shape: hexagon, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
