# Paper figure 2(e): a tablecloth. An open cylinder (the cloth hanging around a round table) gets
# tangential growth painted at the bottom -- circumferential only (d2 across the cylinder's axis,
# d1 = 1 along it) -- and none on a top band, which is rigid: the circle resting on the table keeps
# its length. Between them the growth is interpolated by hand, in bands of decreasing intensity
# (an `interpolate` of painted points would do it smoothly). The extra hem length has nowhere to go
# but out of the cylinder: the bottom flares and falls into folds. The top circle lies on the table:
# it may only move in the plane z = 1 (free to shrink, grow or slide in that plane).
# Test: the top circle keeps its length while the bottom one grows (and waves).
name: tablecloth
seed: 1
description: Cylinder with tangential growth at the bottom and none on top folds like a tablecloth (fig. 2e).

mesh: {shape: cylinder, radius: 1.0, height: 1.0, edge: 0.05}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: hinge, pressure: 0.0}
time: {duration: 2.0, step: 0.1, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4}

tools:
  - surface: {name: hem, region: {height: {max: 0.35}}, growth: {d1: 1.0, d2: 1.3, angle: 0}}
  - surface: {name: skirt, region: {height: {min: 0.35, max: 0.55}}, growth: {d1: 1.0, d2: 1.3, angle: 0},
              intensity: 0.6}
  - surface: {name: drop, region: {height: {min: 0.55, max: 0.75}}, growth: {d1: 1.0, d2: 1.3, angle: 0},
              intensity: 0.25}
  - surface: {name: top, region: {height: {min: 0.9}}, rigid: true, stiffness: 5}   # zero growth

constraints:
  - plane: {select: {height: {min: 0.99}}, normal: [0, 0, 1]}   # the top circle, on the table

output: {formats: [ply], attributes: [growth, strain], preview: true}
