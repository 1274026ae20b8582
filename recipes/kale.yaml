# Issue 22: a kale leaf, whose margin ruffles in two generations (waves on waves). A flat, thin
# disc (thickness 0.002) grows isotropically in two bands along its rim, each set by a field of
# the material radius: a broad one, 1 + 0.5 exp((r - 1) / 0.15) per unit time, from the start, that
# buckles the margin into a few long waves; and from t = 0.5 a narrow strong one at the very rim,
# 1 + 2.5 exp((r - 1) / 0.035), that buckles the already waved edge into short waves on them. The
# waves' length follows each band's width (Audoly & Boudaoud's cascade near a growing edge; Sharon,
# Roman & Swinney), so the narrow band needs a mesh that resolves it: adaptive remeshing keeps the
# flat middle at 0.1 and refines to 0.015 where the broad band grows (its growth rate at the rim,
# ln 1.5 = 0.41, is past growth_rate 0.35), before the narrow band starts. The start mesh is 0.02:
# from 0.04 the first remesh of the curled rim left 13 pairs of nearby triangles overlapping.
# One step per frame (0.5): the first step off the flat state is the slowest however small it is.
# Measured on the recipe (bench/rim_bands.py on the final mesh): `done`, 0 capped steps, 0
# intersecting pairs in both frames, 20 999 vertices, 40 676 faces; 9406 then 20 485 iterations
# (the second step cut once), 1648 s of solves on the 2 cores loaded ~15 deep. Partial: ONE
# generation. The rim (17.7 long, 2.8x) has its waves in one band, 12 waves; the bands at 6 and 20
# hold 1.3 % and 4.6 % of its power, where two generations need a coarser band >= 5 waves and a
# finer one >= 3x as many with >= 10 % of its power. The same recipe from a 0.04 start had bands at
# 5 and 19 waves, the finer with 0.14 of the coarser's power (two generations by that rule), but 13
# overlapping triangle pairs after its first remesh: the split into generations is not yet robust.
# Test (tests/test_ruffles.py, a 0.06 start refined to 0.045): done, 0 pairs in every frame, and the
# narrow band is what puts the rim's length into waves from mode 10 up (> 10x the power the broad
# band alone leaves there, measured ~50x; rim 17.6 against 9.4).
name: kale
seed: 1
description: A thin disc grown in a broad band along its rim, then in a narrow strong one at its very edge, ruffles into waves on waves like a kale leaf.
mesh: {shape: disc, radius: 1.0, edge: 0.02}
material: {young: 1.0, poisson: 0.3, thickness: 0.002, bending: shell, pressure: 0.0}
time: {duration: 1.0, step: 0.5, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 30000}
remesh: {edge: 0.1, adaptive: {min_edge: 0.015, growth_rate: 0.35}}
tools:
  - surface:
      name: lamina
      region: {all: true}
      field:
        d1: "1 + 0.5 * exp((r - 1) / 0.15)"
        d2: "1 + 0.5 * exp((r - 1) / 0.15)"
  - surface:
      name: margin
      region: {all: true}
      time_offset: 0.5
      field:
        d1: "1 + 2.5 * exp((r - 1) / 0.035)"
        d2: "1 + 2.5 * exp((r - 1) / 0.035)"
contact: {enabled: true}
output: {formats: [ply], attributes: [growth, strain], preview: true}
