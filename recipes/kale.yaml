# Issue 22: a kale leaf, whose margin ruffles in two generations (waves on waves). A flat, thin
# disc (thickness 0.002) grows isotropically in two bands along its rim, each set by a field of
# the material radius: a broad one, 1 + 0.5 exp((r - 1) / 0.15) per unit time, from the start, that
# buckles the margin into a few long waves; and from t = 0.5 a narrow strong one at the very rim,
# 1 + 2.5 exp((r - 1) / 0.035), that buckles the already waved edge into short waves on them. The
# waves' length follows each band's width (Audoly & Boudaoud's cascade near a growing edge; Sharon,
# Roman & Swinney), so the narrow band needs a mesh that resolves it: adaptive remeshing keeps the
# flat middle at 0.1 and refines to 0.015 where the broad band grows (its growth rate at the rim,
# ln 1.5 = 0.41, is past growth_rate 0.35), before the narrow band starts. The start mesh is 0.04:
# from 0.02 the same recipe gave one band of 12 waves (the 20-wave band at 4.6 % of its power).
# One step per frame (0.5): the first step off the flat state is the slowest however small it is.
# Solved with `lbfgs_newton` (L-BFGS on the exact membrane + shell Hessian, docs/engine.md "The Newton
# initial Hessian"): 2.3x less CPU than `lbfgs` here, and every solve ends on the force tolerance.
# Measured on the recipe (`.venv/bin/python bench/rim_bands.py --run recipes/kale.yaml outputs/trials/kale`):
# `done`, 0 capped steps, 0 intersecting pairs in both frames, 21 316 vertices, 41 334 faces; 2219
# then 1092 iterations, 65.6 CPU-s (824 s wall on the 2 cores loaded ~12 deep; `lbfgs` beside it:
# 150.3 CPU-s, 14 841 then 20 273 iterations). Two generations: the rim (17.7 long, 2.8x its start)
# has a band of 6 waves and one of 20 with 3.5x its power (>= 3x as many, >= 0.1 of the power:
# growcli/rim.py two_generations), a 12-wave band between and a faint fourth at 34 (0.04). With
# `lbfgs` the bands were 5 and 16 (0.29). Short of issue 22's kale in size (>= 100k faces in <= 10
# minutes): refined to 99k faces (min_edge 0.0095) Newton took 736 CPU-s and kept one generation.
# Test (tests/test_ruffles.py, a 0.05 start refined to 0.045): done, 0 pairs in every frame, the
# narrow band doubles the rim and puts its length into waves from mode 10 up (> 10x the power the
# broad band alone leaves there), and two generations stand (6 and 18 waves, measured) where the
# broad band alone has none. From the old test size's 0.06 start Newton's rim has 10, 20 and 32
# waves (no two generations) where `lbfgs`'s has 6 and 20: two stable equilibria of one energy
# (both solves end on the force tolerance, lowest curvature > 0), the Newton one ~6 % lower on its own mesh, and
# which one a step reaches follows the solver's path from the flat state (docs/engine.md).
name: kale
seed: 1
description: A thin disc grown in a broad band along its rim, then in a narrow strong one at its very edge, ruffles into waves on waves like a kale leaf.
mesh: {shape: disc, radius: 1.0, edge: 0.04}
material: {young: 1.0, poisson: 0.3, thickness: 0.002, bending: shell, pressure: 0.0}
time: {duration: 1.0, step: 0.5, frames: {every: 0.5}}
solver: {method: lbfgs_newton, perturbation: 1.0e-4, max_iterations: 30000}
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
