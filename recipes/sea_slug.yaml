# Issue 22: a frill along a body, like a lettuce sea slug's (Elysia crispata) parapodia. A long flat
# strip (6 x 0.64) is one sheet: its middle 0.4 is the body, bent across (`bend: {across: 5}`, five
# times stiffer) into a half-tube round its midline, which is pinned; the 0.12 on each side are the
# frills, grown along the body only (d1 along x, d2 = 1), most at the two free edges:
# 1 + 2 exp((|y| - 0.32) / 0.03) per unit time, 3x at the edge. A free edge gains length the sheet
# behind it cannot take flat, so each frill ruffles out of its surface (Sharon, Roman & Swinney's
# edge-growth buckling) and hangs in waves down the body's side. The body's curvature, 5, drops its
# sides R (1 - cos(0.2 / R)) = 0.092 below the midline (R = 0.2): measured 0.091 at the test size.
# One step per frame (0.5): the first step, off the flat state, is the slowest, and fewer larger steps
# cost fewer iterations in all (as for cabbage_leaf).
# Measured at the test size (tests/test_ruffles.py: 1.5 long, edge 0.02, growth length 0.04):
# `done`, 0 capped steps, 0 intersecting pairs in both frames, 7816 faces, 4 waves along a frill 4.1
# long (2.7x its start; growcli/rim.py frill_waves from mode 2, height along the sheet's mean normal),
# 14 217 then 7692 iterations, 276 s of solves loaded ~14 deep. At 1.5 long on the recipe's edge and
# growth length (0.015, 0.03): 5 waves; the body 30x stiffer instead of 5x: 5; bent the other way
# (frills rising from a trough): 3. About 3 waves per unit length of body, ~0.3 apart in the material.
# The frills' growth fades over the last ~0.2 of each end (1 - exp((|x| - 3) / 0.1)): grown to the
# strip's corners, a corner folded through itself in the first step (hidden from the counter while
# its faces shared a vertex) and the second step's splits made it 2 intersecting pairs.
# Measured on the recipe (`.venv/bin/growcli run recipes/sea_slug.yaml -o outputs/trials/slug`):
# `done`, 0 capped steps, 0 intersecting pairs in both frames (and no fan folded through itself),
# 43 048 then 50 743 faces, 26 641 vertices, 19 waves along each frill (15.7 long, 2.6x its start;
# frill_waves from mode 2), 30 007 then 12 061 iterations, ~15 min wall loaded ~5 deep.
# With `solver.method: lbfgs_newton` (its test size costs the same CPU as `lbfgs`'s): 651 CPU-s,
# 5142 then 1989 iterations, 19 waves, 50 777 faces, but 1 intersecting pair in frame 2 at a corner
# (x = 2.97, y = 0.27) and `done_with_warnings` (docs/engine.md): it stays on `lbfgs`.
# Narrower frills for more waves (growth length 0.027 for 0.03, on Newton): its first step had not
# ended after 15.8 CPU-min (Newton's 0.03 took ~8 for it); stopped, no figure.
name: sea_slug
seed: 1
description: A long strip whose middle bends into a half-tube body, and whose two free edges, grown along their length, ruffle into frills along the body like a lettuce sea slug's.

mesh: {shape: rectangle, width: 6.0, height: 0.64, edge: 0.015}
material: {young: 1.0, poisson: 0.3, thickness: 0.002, bending: shell, pressure: 0.0}
time: {duration: 1.0, step: 0.5, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 30000}

tools:
  - surface:                  # the body: the middle 0.4 of the strip bends across into a half-tube
      name: body
      region: {box: {center: [0, 0, 0], size: [13, 0.4, 1]}}
      frame: [1, 0, 0]
      stiffness: 5
      bend: {across: 5}
  - surface:                  # the frills: growth along the body, most at the two free edges, none at its ends
      name: frill
      region: {all: true}
      frame: [1, 0, 0]
      field:
        d1: "1 + 2 * exp((abs(y) - 0.32) / 0.03) * (1 - exp((abs(x) - 3) / 0.1))"
        d2: "1"
        angle: "0"

constraints:
  - pin: {select: {box: {center: [0, 0, 0], size: [13, 0.02, 1]}}}   # the body's midline

contact: {enabled: true}

output: {formats: [ply], attributes: [growth, strain], preview: true}
