# a texture tile 1e-300 wide.
# expect: 7:80 tools.0.surface.texture.size | got the number 1e-300 (expected a length in [1e-06, 10000] model units)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {all: true}, texture: {file: texture.png, size: 1e-300, channels: {d1: r, d2: r}}}
