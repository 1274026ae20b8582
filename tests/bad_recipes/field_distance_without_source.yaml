# expect: 10:26 tools.0.surface.field.intensity | uses d, the geodesic distance from source, but there is no source
name: t
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
tools:
  - surface:
      name: band
      region: {all: true}
      growth: {d1: 1.2, d2: 1.0}
      field: {intensity: "smoothstep(0.4, 0.5, d)"}
