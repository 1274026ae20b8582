# an expression with an infinite literal validated, then died with LinAlgError.
# expect: 7:57 tools.0.surface.field.d1 | the number '1e400' at column 1 is not finite (expected a number of at most 1.8e+308 in size)
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: s, region: {all: true}, field: {d1: "1e400", d2: "1"}}
