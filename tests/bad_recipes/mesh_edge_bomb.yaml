# A target edge far below the shape size is refused before the mesh is built (it would take gigabytes).
# expect: 4:45 mesh.edge | edge 0.001 makes 14,520,252 vertices on this icosphere, over limits.max_vertices = 200,000 (raise it, e.g. --set limits.max_vertices=14520252)
name: x
mesh: {shape: icosphere, radius: 1.0, edge: 0.001}
time: {duration: 1.0, step: 0.1}
