# Paper figure 2(d): an unmade bed. A sheet (2.0 x 2.6) larger than the mattress (a box collider,
# 1.2 x 1.8 x 0.6, its length along y) starts flat just above it; its weight (material.gravity)
# drapes the 0.4 overhang down over the mattress's four sides. Folds are painted as three bands
# across the bed that grow along its length (d1 at angle 90: along +y, the painted direction):
# each band gains length the sheet around it does not, so it buckles, and the mattress under it
# sends the fold up: ridges that run across the bed, as painted. (Across the bed is along the
# mesh's rows, x: a ridge along them follows its edges; ridges across the rows zig-zagged at this
# edge length.)
# What holds the sheet: the mattress is frictionless, and the overhang's weight pulls the sheet
# outwards on every side; a growing band can push the sheet out over the edge (a longer overhang)
# instead of folding (held at only four points over the corners, two of three bands barely rose).
# A real bed holds its sheet by friction and by the tucked-in ends; here two short rows over the
# mattress's head and foot edges are pinned (y = +-0.85, |x| < 0.55, 0.05 in from the edge),
# standing in for the tucked-in ends: the sheet between them cannot slide, so the bands buckle,
# and the long sides and the ends beyond the rows hang free.
# The weight sets the bending length (D / weight)^(1/3) ~ 0.11 (D = Y t^3 / 12(1 - nu^2)),
# a quarter of the overhang: the sheet turns over the mattress edge in a short bend and hangs
# nearly straight down; it stretches by ~ weight * 0.4 / (Y t) = 1.1 % where it hangs.
# Thickness and weight on the shell bending (test size, edge 0.1): t = 0.0144 (the old hinge's
# stiffness at t = 0.01) folded the band at y = -0.45 into low waves (it rose 0.013) and t = 0.01
# self-intersected; t = 0.018 rose every band (0.09-0.14) but with the old weight 2e-4 its
# overhang stood out (0.10 below the top, not 0.11); t = 0.018 with weight 4e-4 (about the same
# bending length as before) rises 0.09-0.11 and hangs 0.47 below the top (these on the current layout).
# On the shell's tan(θ/2) mid-edge normal (docs/model.md, "Bending"; test size) t = 0.018 / 4e-4
# split the band at y = -0.45 into low ripples (it rose 0.023); t = 0.02 rose the bands 0.11/0.16/0.11
# but its overhang stood out (0.12 below the top); t = 0.02 with weight 5.5e-4 (the same bending
# length as 0.018 / 4e-4, t / weight^(1/3)) rises 0.115/0.117/0.109 and hangs 0.47-0.48 below the top.
# The bands start at t = 0.4, once the sheet has draped (the drape and the first growth in one solve
# took over 6000 iterations; apart, 1500 + 2000). perturbation: 1e-3 of an edge per step breaks the
# flat bands' symmetry (at 1e-4 one band of the coarse test mesh stayed flat). (The trials quoted
# here ran this bed turned by 90 degrees on the mesh.)
# Test: nothing ends inside the mattress, the painted bands rise, the overhang hangs down on every
# side.
name: unmade_bed
seed: 1
description: A sheet draped by its weight over a mattress (a box collider), painted folds on top (fig. 2d).

mesh: {shape: rectangle, width: 2.0, height: 2.6, edge: 0.06}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, gravity: {weight: 5.5e-4}}
time: {duration: 2.4, step: 0.4, frames: {every: 0.4}}
# the drape and the folds are bending-dominated, slow modes for the solver's membrane-stiffness
# preconditioner: each step takes 1300-3000 iterations to its energy stop (docs/gallery.md)
solver: {perturbation: 1.0e-3, max_iterations: 6000}

tools:
  - surface:
      name: fold_a
      region: {box: {center: [0.1, -0.45, 0], size: [1.0, 0.3, 0.2]}}
      growth: {d1: 1.25, d2: 1.0, angle: 90}
      activation: {start: 0.4, duration: 2.0}
  - surface:
      name: fold_b
      region: {box: {center: [-0.1, 0.15, 0], size: [1.1, 0.3, 0.2]}}
      growth: {d1: 1.25, d2: 1.0, angle: 90}
      activation: {start: 0.4, duration: 2.0}
  - surface:
      name: fold_c
      region: {box: {center: [0.2, 0.6, 0], size: [0.7, 0.3, 0.2]}}
      growth: {d1: 1.25, d2: 1.0, angle: 90}
      activation: {start: 0.4, duration: 2.0}

constraints:   # the tucked-in head and foot (see above)
  - pin: {select: {box: {center: [0, -0.85, 0], size: [1.1, 0.04, 0.1]}}}
  - pin: {select: {box: {center: [0, 0.85, 0], size: [1.1, 0.04, 0.1]}}}

colliders:
  - box: {center: [0, 0, -0.31], size: [1.2, 1.8, 0.6]}   # mattress: top face at z = -0.01, just under the sheet

output: {formats: [ply], attributes: [growth, strain], preview: true}
