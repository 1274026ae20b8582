# expect: 3:14 mesh.file | unsupported mesh format '.fbx'
name: t
mesh: {file: model.fbx, edge: 0.1}
time: {duration: 1.0, step: 0.1}
