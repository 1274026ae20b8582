# expect: 10:51 tools.0.surface.texture.channels.d1.channel | got the string 'x' (expected 'r', 'g', 'b' or 'a')
name: t
mesh: {shape: rectangle, width: 1.0, height: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface:
      name: s
      region: {all: true}
      growth: {d1: 1.2, d2: 1.2}
      texture: {file: texture.png, channels: {d1: x}}
