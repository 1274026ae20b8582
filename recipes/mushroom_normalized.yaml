# Paper figure 2(b), second mushroom: a circular hot curve at a stem tip, with the regularity
# normalisation (paper §4.2). A small sphere first grows a stem: a ring at its equator grows across
# (d_normal) but not along (d_tangent = 1), so the band lengthens the sphere into a capsule of the
# sphere's radius. Then a ring round the top grows across, and along by the normalisation
# dT = 1 + λ (dN − 1) r_eff / ρ: the band's two sides fold out into a cap whose rim circle lengthens
# in step with its radius ρ (the ring's radius of curvature in space, which grows with the rim).
# λ = 0.6 rather than the paper's first-order 1: at dN = 2.5 per unit time the exact balance of
# length across and around is ln dT = (r_eff / ρ) ln dN, and ln 2.5 / 1.5 ≈ 0.6.
# The same recipe with a constant d_tangent (recipes/mushroom.yaml) pleats its cap.
# Test: the cap is > 1.8x wider than the stem and close to a surface of revolution (normals in the
# meridian planes), far closer than the constant-dT cap.
name: mushroom_normalized
seed: 1
description: A normalised circular hot curve at a stem tip grows a smooth mushroom cap (fig. 2b).

mesh: {shape: icosphere, radius: 0.3, edge: 0.05}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: hinge, pressure: 0.005}
time: {duration: 7.0, step: 0.2, frames: {every: 1.0}}

tools:
  - curve:                                   # the stem: an extruding ring at the equator
      name: stem
      around: {apex: [0, 0, 1], distance: 0.4712}   # a quarter of the great circle: the equator
      radius: 0.15
      kernel: constant
      d_normal: 2.0
      d_tangent: 1.0
      activation: {start: 0, duration: 3}
  - curve:                                   # the cap: a ring round the stem tip
      name: cap
      around: {apex: [0, 0, 1], distance: 0.3}
      radius: 0.25
      kernel: smooth
      d_normal: 2.5
      normalize: {factor: 0.6}
      activation: {start: 3, duration: 4}

output: {formats: [ply], attributes: [growth, strain], preview: true}
