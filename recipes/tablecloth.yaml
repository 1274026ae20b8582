# Paper figure 2(e): a tablecloth. An open cylinder (the cloth hanging around a round table) is
# painted as in the paper: a totally tangential expansion on its bottom circle (d2 = 1.3 around the
# cylinder's axis, d1 = 1 along it), none on a circle above it, and the growth in between spread by
# Laplace interpolation (`interpolate`: intensity 1 at 36 points of the bottom circle, 0 at 18 points
# of the circle z = 0.6; above that circle the interpolated intensity is 0). A rigid band at the top
# (zero growth) keeps the circle resting on the table at its length; that circle may only move in
# the plane z = 1 (free to shrink, grow or slide in it). The extra hem length has nowhere to go but
# out of the cylinder: the bottom flares and falls into folds.
# Why the zero circle is at z = 0.6 and not on the top edge: interpolated over the whole height, the
# growth is almost that of a cone (circumference growing about linearly with height), which the
# cloth takes without folding: it grows a smooth lampshade, and creeps there slowly (~1000 solver
# iterations a step). Over 0.6 the hem gains more length than a cone can hold, so it folds.
# Test: the top circle keeps its length while the bottom one grows (and waves).
name: tablecloth
seed: 1
description: Cylinder with tangential growth painted at the bottom, none on top, interpolated between, folds like a tablecloth (fig. 2e).

mesh: {shape: cylinder, radius: 1.0, height: 1.0, edge: 0.05}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: shell, pressure: 0.0}
time: {duration: 2.0, step: 0.1, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 1500}   # the folding hem takes up to ~300 iterations a step

tools:
  - surface:
      name: cloth
      region: {all: true}
      growth: {d1: 1.0, d2: 1.3, angle: 0}       # around the cylinder only
      interpolate:
        points:                                 # bottom circle: full growth; z = 0.6: none
          - {at: {point: [1.0000, 0.0000, 0.0]}, intensity: 1}
          - {at: {point: [0.9848, 0.1736, 0.0]}, intensity: 1}
          - {at: {point: [0.9397, 0.3420, 0.0]}, intensity: 1}
          - {at: {point: [0.8660, 0.5000, 0.0]}, intensity: 1}
          - {at: {point: [0.7660, 0.6428, 0.0]}, intensity: 1}
          - {at: {point: [0.6428, 0.7660, 0.0]}, intensity: 1}
          - {at: {point: [0.5000, 0.8660, 0.0]}, intensity: 1}
          - {at: {point: [0.3420, 0.9397, 0.0]}, intensity: 1}
          - {at: {point: [0.1736, 0.9848, 0.0]}, intensity: 1}
          - {at: {point: [0.0000, 1.0000, 0.0]}, intensity: 1}
          - {at: {point: [-0.1736, 0.9848, 0.0]}, intensity: 1}
          - {at: {point: [-0.3420, 0.9397, 0.0]}, intensity: 1}
          - {at: {point: [-0.5000, 0.8660, 0.0]}, intensity: 1}
          - {at: {point: [-0.6428, 0.7660, 0.0]}, intensity: 1}
          - {at: {point: [-0.7660, 0.6428, 0.0]}, intensity: 1}
          - {at: {point: [-0.8660, 0.5000, 0.0]}, intensity: 1}
          - {at: {point: [-0.9397, 0.3420, 0.0]}, intensity: 1}
          - {at: {point: [-0.9848, 0.1736, 0.0]}, intensity: 1}
          - {at: {point: [-1.0000, 0.0000, 0.0]}, intensity: 1}
          - {at: {point: [-0.9848, -0.1736, 0.0]}, intensity: 1}
          - {at: {point: [-0.9397, -0.3420, 0.0]}, intensity: 1}
          - {at: {point: [-0.8660, -0.5000, 0.0]}, intensity: 1}
          - {at: {point: [-0.7660, -0.6428, 0.0]}, intensity: 1}
          - {at: {point: [-0.6428, -0.7660, 0.0]}, intensity: 1}
          - {at: {point: [-0.5000, -0.8660, 0.0]}, intensity: 1}
          - {at: {point: [-0.3420, -0.9397, 0.0]}, intensity: 1}
          - {at: {point: [-0.1736, -0.9848, 0.0]}, intensity: 1}
          - {at: {point: [-0.0000, -1.0000, 0.0]}, intensity: 1}
          - {at: {point: [0.1736, -0.9848, 0.0]}, intensity: 1}
          - {at: {point: [0.3420, -0.9397, 0.0]}, intensity: 1}
          - {at: {point: [0.5000, -0.8660, 0.0]}, intensity: 1}
          - {at: {point: [0.6428, -0.7660, 0.0]}, intensity: 1}
          - {at: {point: [0.7660, -0.6428, 0.0]}, intensity: 1}
          - {at: {point: [0.8660, -0.5000, 0.0]}, intensity: 1}
          - {at: {point: [0.9397, -0.3420, 0.0]}, intensity: 1}
          - {at: {point: [0.9848, -0.1736, 0.0]}, intensity: 1}
          - {at: {point: [1.0000, 0.0000, 0.6]}, intensity: 0}
          - {at: {point: [0.9397, 0.3420, 0.6]}, intensity: 0}
          - {at: {point: [0.7660, 0.6428, 0.6]}, intensity: 0}
          - {at: {point: [0.5000, 0.8660, 0.6]}, intensity: 0}
          - {at: {point: [0.1736, 0.9848, 0.6]}, intensity: 0}
          - {at: {point: [-0.1736, 0.9848, 0.6]}, intensity: 0}
          - {at: {point: [-0.5000, 0.8660, 0.6]}, intensity: 0}
          - {at: {point: [-0.7660, 0.6428, 0.6]}, intensity: 0}
          - {at: {point: [-0.9397, 0.3420, 0.6]}, intensity: 0}
          - {at: {point: [-1.0000, 0.0000, 0.6]}, intensity: 0}
          - {at: {point: [-0.9397, -0.3420, 0.6]}, intensity: 0}
          - {at: {point: [-0.7660, -0.6428, 0.6]}, intensity: 0}
          - {at: {point: [-0.5000, -0.8660, 0.6]}, intensity: 0}
          - {at: {point: [-0.1736, -0.9848, 0.6]}, intensity: 0}
          - {at: {point: [0.1736, -0.9848, 0.6]}, intensity: 0}
          - {at: {point: [0.5000, -0.8660, 0.6]}, intensity: 0}
          - {at: {point: [0.7660, -0.6428, 0.6]}, intensity: 0}
          - {at: {point: [0.9397, -0.3420, 0.6]}, intensity: 0}
  - surface: {name: top, region: {height: {min: 0.9}}, rigid: true, stiffness: 5}   # zero growth

constraints:
  - plane: {select: {height: {min: 0.99}}, normal: [0, 0, 1]}   # the top circle, on the table

output: {formats: [ply], attributes: [growth, strain], preview: true}
