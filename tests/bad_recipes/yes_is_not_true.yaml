# expect: 6:12 remesh.enabled | YAML 1.2 reads only true and false as booleans
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
remesh:
  enabled: yes
