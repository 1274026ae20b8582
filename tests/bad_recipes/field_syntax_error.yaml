# expect: 10:13 tools.0.surface.field.d1 | unexpected ')' (no '(' to close) at column 18 (after "1 + 0.5 * (x > 0)")
name: t
mesh: {shape: rectangle, width: 1.0, height: 1.0, edge: 0.2}
time: {duration: 1.0, step: 0.1}
tools:
  - surface:
      name: s
      region: {all: true}
      field:
        d1: 1 + 0.5 * (x > 0))
        d2: 1 + 0.5 * (x > 0)
