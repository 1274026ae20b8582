# Paper figure 2(d): an unmade bed. A flat sheet lies on a box (the mattress, a collider). Folds are
# painted as bands across the sheet that grow along its length (d1 along +x, the sheet's painted
# direction): each band gains length the flat sheet around it does not, so it buckles. The sheet
# starts just above the mattress, which blocks every fold going down, and its edge is tucked in (a
# pin holds the boundary: tucked under the mattress, it can neither lift nor slide): the bands
# buckle up into ridges; the collider keeps every vertex out of the box.
# Test: nothing ends inside the collider, and the painted bands rise into folds.
name: unmade_bed
seed: 1
description: Painted folds on a sheet lying on a box collider (fig. 2d).

mesh: {shape: rectangle, width: 2.0, height: 1.4, edge: 0.035}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: hinge, pressure: 0.0}
time: {duration: 2.0, step: 0.2, frames: {every: 0.4}}
solver: {perturbation: 1.0e-4}

tools:
  - surface:
      name: fold_a
      region: {box: {center: [-0.45, 0.1, 0], size: [0.25, 1.0, 0.2]}}
      growth: {d1: 1.25, d2: 1.0, angle: 0}
  - surface:
      name: fold_b
      region: {box: {center: [0.2, -0.1, 0], size: [0.3, 1.1, 0.2]}}
      growth: {d1: 1.25, d2: 1.0, angle: 0}
  - surface:
      name: fold_c
      region: {box: {center: [0.7, 0.2, 0], size: [0.25, 0.7, 0.2]}}
      growth: {d1: 1.25, d2: 1.0, angle: 0}

constraints:
  - pin: {select: {boundary: {within: 0.02}}}   # tucked-in edge: held where it is (under the mattress)

colliders:
  - box: {center: [0, 0, -0.31], size: [1.8, 1.2, 0.6]}   # mattress: top face at z = -0.01, just under the sheet

output: {formats: [ply], attributes: [growth, strain], preview: true}
