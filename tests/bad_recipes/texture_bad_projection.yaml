# expect: 10:48 tools.0.surface.texture.projection | got the string 'conic' (expected 'planar', 'cylindrical', 'spherical' or 'uv')
name: t
mesh: {shape: rectangle, width: 1.0, height: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface:
      name: s
      region: {all: true}
      growth: {d1: 1.2, d2: 1.2}
      texture: {file: texture.png, projection: conic, channels: {d1: r}}
