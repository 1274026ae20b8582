# Paper figure 2(f): a cabbage leaf grown from an expansion texture shipped with the recipe. A flat
# disc is painted, through a planar projection of recipes/textures/cabbage_leaf.png, with isotropic
# expansion that rises from none at the centre to most at the rim and is modulated by nine "veins"
# around it. The rim gains more length than the interior can accommodate: the flat disc buckles into
# a saddle-shaped cup, a few large waves along its edge (thinner sheets give more, smaller ones).
# The texture is a 64 x 64 8-bit RGB image (r = g = b), generated with numpy + OpenImageIO:
#   texel centre (u, v) in [-1, 1]^2 (v up), r = min(|(u, v)|, 1), theta = atan2(v, u),
#   value = r^2 * (0.75 + 0.25 * (0.5 + 0.5 cos(9 theta)))
# Test (tests/test_textures.py): the rim grows more than the centre, and the leaf leaves the plane.
name: cabbage_leaf
seed: 1
description: A disc painted with an expansion texture rising to the rim crinkles like a cabbage leaf (fig. 2f).

mesh: {shape: disc, radius: 1.0, edge: 0.04}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: hinge, pressure: 0.0}
time: {duration: 2.0, step: 0.1, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4}     # seeded noise so the flat sheet leaves its unstable flat state

tools:
  - surface:
      name: leaf
      region: {all: true}
      texture:
        file: textures/cabbage_leaf.png
        projection: planar          # along +z: s along x, t along y
        size: 2.0                   # one tile covers the disc's bounding square
        offset: [-1.0, -1.0]
        wrap: clamp
        channels:                   # red: isotropic expansion, 1 (none) to 1.3 per unit time
          d1: {channel: r, range: [1.0, 1.3]}
          d2: {channel: r, range: [1.0, 1.3]}

output: {formats: [ply], attributes: [growth, strain], preview: true}
