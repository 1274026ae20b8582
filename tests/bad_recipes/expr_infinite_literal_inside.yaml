# an infinite literal inside a varying expression.
# expect: 7:57 tools.0.surface.field.d1 | the number '1e999' at column 13 is not finite (expected a number of at most 1.8e+308 in size)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {all: true}, field: {d1: "1 + 0 * x * 1e999", d2: "1"}}
