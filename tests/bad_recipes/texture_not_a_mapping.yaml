# expect: 6:82 tools.0.surface.texture | got the string 'leaf.png' (expected a mapping)
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {all: true}, growth: {d1: 1.1, d2: 1.0}, texture: leaf.png}
