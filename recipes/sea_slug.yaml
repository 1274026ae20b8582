# Issue 22: a frill along a body, like a lettuce sea slug's (Elysia crispata) parapodia. A long flat
# ribbon (3 x 0.12) is pinned along its bottom edge (the body) and grown along its length only
# (d1 along x, d2 = 1 across), most at its free edge: 1 + 2 exp((y - 0.06) / 0.03) per unit time,
# 3x at the edge, a tenth of that excess 0.07 below it (2.5 edges of 0.012 across the growth
# length). The free edge gains length the attached ribbon cannot take flat, so it ruffles out of
# its plane (Sharon, Roman & Swinney's edge-growth buckling). The waves' length follows the growth length (the band's width), not the ribbon's
# height nor its length: a longer body gets more waves of the same size. Measured at the test size
# (width 1.5, edge 0.02; waves along the free edge by growcli/rim.py frill_waves): growth length
# 0.04 -> 10 waves, 0.08 -> 6 (and 15 crossing pairs); the ribbon twice as high (0.24) -> 11;
# thickness 0.006 -> 5, 0.0007 -> 8 (at 0.02 an edge the thinnest sheet's waves are under-resolved).
# One step per frame (0.5): the first step, off the flat state, is the slowest, and fewer larger steps
# cost fewer iterations in all (as for cabbage_leaf): 55 773 iterations over its 4 contact solves,
# then 9000; `done`, 0 capped steps, 0 intersecting pairs in both frames, 9997 faces, 12 waves along
# the free edge (8.4 long, 2.8x its start), 933 s of solves on a machine loaded ~15 deep (2 cores).
# Short of issue 22's sea slug (>= 50k triangles, >= 20 waves): the waves keep their length when the
# body is longer, so a 6-long ribbon should hold ~24, but its run (13.5k vertices from the start,
# edge 0.008) did not finish its first step in 44 minutes on the loaded machine and was stopped.
# At this edge the test-size counts above are the mesh's as much as the band's: here (edge 0.012,
# growth length 0.03) 4 waves per unit length, at the test size (0.02, 0.04) 6.7.
# Test (tests/test_ruffles.py, width 1.5, edge 0.02, growth length 0.04): done, 0 intersecting pairs
# in every frame, the free edge > 2.2x its start and >= 7 waves along it (growcli/rim.py frill_waves),
# the pinned row kept whole on its line.
name: sea_slug
seed: 1
description: A ribbon attached along one long edge and grown along the other ruffles into a frill of many short waves, like a lettuce sea slug's.

mesh: {shape: rectangle, width: 3.0, height: 0.12, edge: 0.012}
material: {young: 1.0, poisson: 0.3, thickness: 0.002, bending: shell, pressure: 0.0}
time: {duration: 1.0, step: 0.5, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 30000}

tools:
  - surface:
      name: frill
      region: {all: true}
      frame: [1, 0, 0]
      field:
        d1: "1 + 2 * exp((y - 0.06) / 0.03)"
        d2: "1"
        angle: "0"

constraints:
  - pin: {select: {box: {center: [0, -0.06, 0], size: [7, 0.004, 1]}}}

contact: {enabled: true}

output: {formats: [ply], attributes: [growth, strain], preview: true}
