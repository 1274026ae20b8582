# expect: 10:64 tools.0.surface.texture.channels.d1.range | got [0.0, 1.5] (expected expansion factors > 0)
name: t
mesh: {shape: rectangle, width: 1.0, height: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface:
      name: s
      region: {all: true}
      growth: {d1: 1.2, d2: 1.2}
      texture: {file: texture.png, channels: {d1: {channel: r, range: [0.0, 1.5]}}}
