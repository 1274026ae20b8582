# expect: 9:23 tools.0.surface.texture.file | texture file not found: {dir}/textures/nope.png
name: t
mesh: {shape: rectangle, width: 1.0, height: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface:
      name: s
      region: {all: true}
      texture: {file: textures/nope.png, channels: {d1: r, d2: r}}
