# a texture d1 range up to 1e300.
# expect: 7:113 tools.0.surface.texture.channels.d1.range.1 | got the number 1e+300 (expected a growth factor in [0.001, 1000] per time unit)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {all: true}, texture: {file: texture.png, channels: {d1: {channel: r, range: [1, 1e300]}, d2: r}}}
