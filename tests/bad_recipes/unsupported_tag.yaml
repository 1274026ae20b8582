# expect: 3:29 mesh.radius | unsupported YAML tag
name: t
mesh: {shape: disc, radius: !!binary AAAA, edge: 0.2}
time: {duration: 1.0, step: 0.1}
