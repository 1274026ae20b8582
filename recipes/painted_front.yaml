# A hot surface whose time window is painted (paper §4.3: a time offset t0 and a pace per painted
# vertex; a vertex grows while 0 ≤ (t − t0)·pace < 1), spread by Laplace interpolation from two
# painted curves, the sheet's short sides. The left side starts at t0 = 0 and grows for one time
# unit (pace 1); the right side starts at t0 = 1 and grows for two (pace 0.5); in between both
# values are the harmonic (here linear) ramps. The growth is across the sweep, along y (angle 90
# from the flat sheet's painted x): a front crosses the sheet, and the right side ends 1.3² = 1.69
# times its length, the left 1.3 times: the sheet fans out (nearly flat: the growth varies
# smoothly across it, 1.3^(1/pace(x)), a metric of small negative curvature).
# Test (tests/test_mechanisms.py): at reduced size, the left edge has grown and the right not at
# t = 1; at the end the right edge is about 1.69x and the left about 1.3x their lengths.
name: painted_front
seed: 1
description: A growth front with a painted time window, interpolated from two painted curves (paper §4.3).

mesh: {shape: rectangle, width: 2.0, height: 1.0, edge: 0.05}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: shell}
time: {duration: 3.5, step: 0.25, frames: {every: 0.5}}
solver: {max_iterations: 3000}
remesh: {enabled: false}     # vertices keep their identity, so the edges' growth is measurable

tools:
  - surface:
      name: front
      region: {all: true}
      growth: {d1: 1.3, d2: 1.0, angle: 90}
      interpolate:
        curves:
          - {points: [{point: [-1, -0.5, 0]}, {point: [-1, 0.5, 0]}], time_offset: 0.0, pace: 1.0}
          - {points: [{point: [1, -0.5, 0]}, {point: [1, 0.5, 0]}], time_offset: 1.0, pace: 0.5}

output: {formats: [ply], attributes: [growth, strain], preview: true}
