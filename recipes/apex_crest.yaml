# The automatic small curve across an apex (paper §4.2: "a very short curve across an apex", made
# from geometric parameters; figure 2b's leaves start from "a half-circle crossing the apex at the
# stem tip"). A ring at the equator of a small sphere first extrudes a stem (as
# recipes/leaf_from_stem.yaml); the second curve is made from the apex normal and a heading alone:
# `around: {across: true}` puts its control points on the tip's normal section along the heading
# (the x-z plane), from 0.3 on the -x side over the apex to 0.3 on the +x side. From t = 3 it grows
# across (normalised, as the leaf's blade): the head flattens into a crest in the curve's plane,
# 0.81 wide along x and 0.64 across along y at the shipped size (24 s), where the stem alone is
# round. Partial, as the leaf from a stem: a thick crest, not a thin blade (docs/gallery.md).
# Test (tests/test_mechanisms.py): at reduced size the head is wider along the heading than across
# it, for heading 0 (x) and heading 90 (y).
name: apex_crest
seed: 1
description: A hot curve made across a stem's apex grows a crest in its plane (paper §4.2).

mesh: {shape: icosphere, radius: 0.3, edge: 0.06}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: shell, pressure: 0.0}
time: {duration: 7.0, step: 0.2, frames: {every: 1.0}}

tools:
  - curve:                                   # the stem: an extruding ring at the equator
      name: stem
      around: {apex: [0, 0, 1], distance: 0.4712}
      radius: 0.15
      kernel: constant
      d_normal: 2.0
      activation: {start: 0, duration: 3}
  - curve:                                   # the blade: a half circle across the apex
      name: blade
      around: {apex: [0, 0, 1], distance: 0.3, heading: 0, across: true}
      radius: 0.12
      kernel: smooth
      d_normal: 3.5
      normalize: {factor: 0.6}
      intensity: [0.3, 1, 1, 1, 0.3]         # resampled along the curve: its ends fade
      activation: {start: 3, duration: 4}

output: {formats: [ply], attributes: [growth, strain], preview: true}
