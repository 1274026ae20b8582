# expect: 10:7 tools.0.surface.texture | a rigid surface does not grow (remove texture or rigid)
name: t
mesh: {shape: rectangle, width: 1.0, height: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface:
      name: s
      region: {all: true}
      rigid: true
      texture: {file: texture.png, channels: {intensity: r}}
