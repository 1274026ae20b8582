# expect: 10:36 tools.0.surface.texture.channels | a texture needs at least one of: d1, d2, angle, intensity
name: t
mesh: {shape: rectangle, width: 1.0, height: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface:
      name: s
      region: {all: true}
      growth: {d1: 1.2, d2: 1.2}
      texture: {file: texture.png, channels: {}}
