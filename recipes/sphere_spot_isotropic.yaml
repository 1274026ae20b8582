# Paper figure 2(a), first shape: a hot spot with isotropic growth (d1 = d2) at the top of a sphere.
# The spot's disc of surface grows in every tangent direction alike, so it swells into a round bulb
# whose axis is the spot's normal (+z). A light follower pressure keeps the sphere inflated.
# Test (tests/test_gallery.py): the bulb is round about its axis (its horizontal cross-sections are
# circles) and the apex rises well above the sphere.
name: sphere_spot_isotropic
seed: 1
description: Isotropic hot spot on a sphere grows a round bulb (Combaz & Neyret 2006, fig. 2a).

mesh: {shape: icosphere, radius: 1.0, edge: 0.06}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: shell, pressure: 0.01}
time: {duration: 3.0, step: 0.1, frames: {every: 0.5}}

tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}
      radius: 0.7
      kernel: smooth
      growth: {d1: 1.6, d2: 1.6, angle: 0}     # same factor radially and circumferentially

output: {formats: [ply], attributes: [growth, strain], preview: true}
