# Paper figure 2(c), right: a flower whose corners grow into petals. A flat disc carries five hot
# spots on its rim, evenly spaced (the "corners" of a pentagon); each grows the rim around it, mostly
# radially (d1 along the direction away from the spot, d2 barely around it), so five petals push out
# of the disc and, having more length than the flat disc can hold, bend out of its plane.
# The petals roll by a rest curvature along their axes only: a hot curve on each axis (from r = 0.5
# to the rim, its control points carried out as the petal grows) grows no length but bends along its
# tangent (`bend: {along: -6}`: the normal curvature along the petal falls by 6 per unit time,
# towards the disc's +z normal), so every petal rolls up and over, the same way. An isotropic bend
# (a number) asks for the curvature across the petal too, which a flat sheet cannot take with it:
# the petals then lift into a cup and never roll (docs/recipes.md, `bend`).
# Test: the rim has as many petals (maxima of its distance to the centre) as spots, each grown well
# beyond the disc, the rim leaves the plane, every petal stands above the centre, and each petal's
# tip turns past vertical.
name: flower
seed: 1
description: Five growing rim spots on a disc grow five petals that all roll up and over (fig. 2c).

mesh: {shape: disc, radius: 1.0, edge: 0.035}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: shell, pressure: 0.0}
time: {duration: 2.0, step: 0.1, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 6000}   # the rolling petals settle slowly (3000 ended a step on the cap at the test size)

tools:   # the same petal spot at azimuths 90 + 72 k degrees on the rim
  - spot: {name: petal1, at: {point: [0, 1, 0]}, radius: 0.4, kernel: smooth,
          growth: {d1: 1.8, d2: 1.05, angle: 0}}
  - spot: {name: petal2, at: {point: [-0.9511, 0.309, 0]}, radius: 0.4, kernel: smooth,
          growth: {d1: 1.8, d2: 1.05, angle: 0}}
  - spot: {name: petal3, at: {point: [-0.5878, -0.809, 0]}, radius: 0.4, kernel: smooth,
          growth: {d1: 1.8, d2: 1.05, angle: 0}}
  - spot: {name: petal4, at: {point: [0.5878, -0.809, 0]}, radius: 0.4, kernel: smooth,
          growth: {d1: 1.8, d2: 1.05, angle: 0}}
  - spot: {name: petal5, at: {point: [0.9511, 0.309, 0]}, radius: 0.4, kernel: smooth,
          growth: {d1: 1.8, d2: 1.05, angle: 0}}
  # the petals' axes, from r = 0.5 to just inside the rim: a rest curvature along them that rolls them towards +z
  - curve: {name: curl1, points: [{point: [0.0000, 0.5000, 0]}, {point: [0.0000, 0.9800, 0]}],
          radius: 0.3, kernel: smooth, bend: {along: -6.0}}
  - curve: {name: curl2, points: [{point: [-0.4755, 0.1545, 0]}, {point: [-0.9320, 0.3028, 0]}],
          radius: 0.3, kernel: smooth, bend: {along: -6.0}}
  - curve: {name: curl3, points: [{point: [-0.2939, -0.4045, 0]}, {point: [-0.5760, -0.7928, 0]}],
          radius: 0.3, kernel: smooth, bend: {along: -6.0}}
  - curve: {name: curl4, points: [{point: [0.2939, -0.4045, 0]}, {point: [0.5760, -0.7928, 0]}],
          radius: 0.3, kernel: smooth, bend: {along: -6.0}}
  - curve: {name: curl5, points: [{point: [0.4755, 0.1545, 0]}, {point: [0.9320, 0.3028, 0]}],
          radius: 0.3, kernel: smooth, bend: {along: -6.0}}

output: {formats: [ply], attributes: [growth, strain], preview: true}
