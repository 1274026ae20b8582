# Shelf fungus (Trametes / Ganoderma brackets): three shelves stacked up one side of a trunk,
# each grown out of the bark by a hot curve, not placed. The trunk is an open cylinder (radius 0.4,
# height 2.4) pinned everywhere but three windows on its +x side (a 140 degree sector, 0.3 high,
# centred at z = 0.6, 1.2 and 1.8): the pinned bark, a capsule collider just inside it as the wood.
# Along the middle of each window runs a horizontal hot curve (a 120 degree arc round the trunk)
# that grows its band across (d_normal 2 per time unit, smooth kernel of radius 0.15: the window's
# height) and a little along (d_tangent 1.3). Between the pinned strips above and below, the band's
# new height cannot stay in the trunk's surface: it buckles out into a fold whose two sides become
# the shelf's upper and lower surfaces (contact keeps them apart where they meet). A second, narrow curve on the
# same line (radius 0.06, no growth) grows rest curvature across it (`bend: {across: 8}`): the fold's
# crest, the bracket's margin, wants to turn tightly, so the fold closes into a wedge-shaped
# shelf with a rounded margin instead of a round puffy roll (without it, and with a light inflating
# pressure, the same growth gave rolls as thick as they jut: thickness 0.30 for a jut of 0.31 at
# mesh.edge 0.08). The fold is symmetric about its curve, so the shelf comes out level (no gravity
# needed); the lateral ends of each window are pinned, so in plan each bracket is a half-lens round
# the trunk, as brackets are, and the crest's extra length along it buckles the margin into lobes.
# Contact rings 1: with the default 3, d_tangent 1.3 crossed 10 triangle pairs at t = 3 (the lobed
# margin's layers are presumably within 3 rings of each other across its crest, which contact
# exempts; not traced). Grown
# on to t = 3.5 the lobes deepen and the full-size run stays clean, but at the test size a step
# stalls: the recipe stops at 3.
# Full size (one run, 181 s wall on the shared 2 cores, 43 s CPU): done, 3903 vertices, 0 capped or
# crossed steps, 0 intersecting pairs in all 6 frames; each bracket juts 0.27-0.28 out of the trunk
# from a base 0.24 high, its outer half tilted 3-18 degrees (the margin's middle lobe), its profile
# thinning from 0.23 at the base to 0.11-0.16 at the rounded margin: a stubby, hollow wedge (a young
# Ganoderma more than a thin Trametes; docs/gallery.md compares it with a real bracket).
# Test (tests/test_gallery.py, mesh.edge 0.08, step 0.25): done, 0 intersecting pairs in every frame,
# each bracket juts at least its base's height, within 25 degrees of level, three stacked > 0.4 apart.
name: shelf_fungus
seed: 1
description: Three bracket fungi stacked on a trunk, each a fold grown out of the bark by a hot curve and closed into a level shelf by a bend across it.

mesh: {shape: cylinder, radius: 0.4, height: 2.4, edge: 0.05}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, pressure: 0.0}
time: {duration: 3.0, step: 0.1, frames: {every: 0.5}}
contact: {enabled: true, rings: 1}         # the margin's lobes fold its layers together: keep them apart
solver: {max_iterations: 3000}
constraints:                                # the bark: all but three windows on the +x side
  - pin: {select: {sector: {center: 180, width: 220}}}   # the back, outside -70 .. 70 degrees
  - pin: {select: {height: {max: 0.45}}}                # below the lowest window
  - pin: {select: {height: {min: 0.75, max: 1.05}}}     # between the windows
  - pin: {select: {height: {min: 1.35, max: 1.65}}}
  - pin: {select: {height: {min: 1.95}}}                # above the highest
colliders:
  - capsule: {a: [0, 0, -1], b: [0, 0, 3.4], radius: 0.36}   # the wood: no fold goes inwards

tools:
  - curve:                                   # bracket 1: its band grows out of the bark
      name: shelf1
      points: [{point: [0.2, -0.35, 0.6]}, {point: [0.35, -0.2, 0.6]}, {point: [0.4, 0, 0.6]}, {point: [0.35, 0.2, 0.6]}, {point: [0.2, 0.35, 0.6]}]
      radius: 0.15
      kernel: smooth
      d_normal: 2.0
      d_tangent: 1.3
  - curve:                                   # ... and its crest, the margin, curls tightly
      name: margin1
      points: [{point: [0.2, -0.35, 0.6]}, {point: [0.35, -0.2, 0.6]}, {point: [0.4, 0, 0.6]}, {point: [0.35, 0.2, 0.6]}, {point: [0.2, 0.35, 0.6]}]
      radius: 0.06
      kernel: smooth
      bend: {across: 8.0}
  - curve:                                   # bracket 2: its band grows out of the bark
      name: shelf2
      points: [{point: [0.2, -0.35, 1.2]}, {point: [0.35, -0.2, 1.2]}, {point: [0.4, 0, 1.2]}, {point: [0.35, 0.2, 1.2]}, {point: [0.2, 0.35, 1.2]}]
      radius: 0.15
      kernel: smooth
      d_normal: 2.0
      d_tangent: 1.3
  - curve:                                   # ... and its crest, the margin, curls tightly
      name: margin2
      points: [{point: [0.2, -0.35, 1.2]}, {point: [0.35, -0.2, 1.2]}, {point: [0.4, 0, 1.2]}, {point: [0.35, 0.2, 1.2]}, {point: [0.2, 0.35, 1.2]}]
      radius: 0.06
      kernel: smooth
      bend: {across: 8.0}
  - curve:                                   # bracket 3: its band grows out of the bark
      name: shelf3
      points: [{point: [0.2, -0.35, 1.8]}, {point: [0.35, -0.2, 1.8]}, {point: [0.4, 0, 1.8]}, {point: [0.35, 0.2, 1.8]}, {point: [0.2, 0.35, 1.8]}]
      radius: 0.15
      kernel: smooth
      d_normal: 2.0
      d_tangent: 1.3
  - curve:                                   # ... and its crest, the margin, curls tightly
      name: margin3
      points: [{point: [0.2, -0.35, 1.8]}, {point: [0.35, -0.2, 1.8]}, {point: [0.4, 0, 1.8]}, {point: [0.35, 0.2, 1.8]}, {point: [0.2, 0.35, 1.8]}]
      radius: 0.06
      kernel: smooth
      bend: {across: 8.0}

output: {formats: [ply, glb], attributes: [growth, strain], preview: true}
