# expect: 3:14 mesh.file | mesh file not found: {dir}/meshes/nope.ply
name: t
mesh: {file: meshes/nope.ply, edge: 0.1}
time: {duration: 1.0, step: 0.1}
