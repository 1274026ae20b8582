# A hot curve whose anisotropy varies along it and whose growth runs along it as a wave (paper
# §4.2: parameters per control point, interpolated along the curve, and activation by a 1D texture
# over normalised local time). The curve crosses a free sheet along x. At its start (u = 0) it
# grows across only (d_normal 1.8, d_tangent 1): the band widens and bulges; at its end (u = 1) along
# only (d_tangent 1.5, d_normal 1): the band lengthens and ruffles. Each point grows over two time
# units, s = (t − t0(u))·pace from 0 to 1, with the tent profile I(s) = [0, 1, 0] (ramp up, ramp
# down), and t0 runs from 0 at the start to 1.5 at the end: the wave reaches the end 1.5 later.
# Test (tests/test_mechanisms.py): at reduced size, the band's across stretch is large at the start
# and small at the end, its along stretch the reverse, and the end has not grown yet at t = 0.75.
name: curve_wave
seed: 1
description: A hot curve with per-point anisotropy and a growth wave along it (paper §4.2).

mesh: {shape: rectangle, width: 2.0, height: 1.0, edge: 0.05}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: shell}
solver: {max_iterations: 3000}
time: {duration: 3.5, step: 0.25, frames: {every: 0.75}}
remesh: {enabled: false}     # growth is modest: vertices keep their identity, so stretches are measurable

tools:
  - curve:
      name: wave
      points: [{point: [-0.8, 0, 0]}, {point: [0.0, 0, 0]}, {point: [0.8, 0, 0]}]
      radius: 0.15
      kernel: smooth
      d_normal: [1.8, 1.4, 1.0]       # across: one value per control point
      d_tangent: [1.0, 1.25, 1.5]     # along
      time_offset: [0.0, 0.75, 1.5]   # t0(u)
      pace: [0.5]                     # each point grows over 1 / pace = 2 time units
      profile: [0.0, 1.0, 0.0]        # I(s): up, then down

output: {formats: [ply], attributes: [growth, strain], preview: true}
