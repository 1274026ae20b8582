# Paper figure 2(c), right: a flower whose corners grow into petals. A flat disc carries five hot
# spots on its rim, evenly spaced (the "corners" of a pentagon); each grows the rim around it, mostly
# radially (d1 along the direction away from the spot, d2 barely around it), so five petals push out
# of the disc and, having more length than the flat disc can hold, bend out of its plane.
# The side they bend to is set by a rest curvature: along each petal's axis a hot curve (from r = 0.5
# to the rim, its control points carried out as the petal grows) grows no length but bends
# (`bend: -10`: H̄ falls by 10 per unit time on the axis, towards the disc's +z normal), so every
# petal curls up, the same way. A bend on the spots themselves does not do it: a round patch of
# rest curvature on a flat sheet curls about an axis its boundary picks (docs/engine.md, "Bend"),
# and the petals kept falling either way; a narrow band curls along its length.
# Test: the rim has as many petals (maxima of its distance to the centre) as spots, each grown well
# beyond the disc, the rim leaves the plane, and every petal stands above the centre.
name: flower
seed: 1
description: Five growing rim spots on a disc grow five petals that all curl up (fig. 2c).

mesh: {shape: disc, radius: 1.0, edge: 0.035}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: hinge, pressure: 0.0}
time: {duration: 2.0, step: 0.1, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 3000}   # the petals settle in up to ~1600 iterations a step (500 ended on the cap)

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
  # the petals' axes, from r = 0.5 to just inside the rim: a rest curvature that curls them towards +z
  - curve: {name: curl1, points: [{point: [0.0000, 0.5000, 0]}, {point: [0.0000, 0.9800, 0]}],
          radius: 0.15, kernel: smooth, bend: -10.0}
  - curve: {name: curl2, points: [{point: [-0.4755, 0.1545, 0]}, {point: [-0.9320, 0.3028, 0]}],
          radius: 0.15, kernel: smooth, bend: -10.0}
  - curve: {name: curl3, points: [{point: [-0.2939, -0.4045, 0]}, {point: [-0.5760, -0.7928, 0]}],
          radius: 0.15, kernel: smooth, bend: -10.0}
  - curve: {name: curl4, points: [{point: [0.2939, -0.4045, 0]}, {point: [0.5760, -0.7928, 0]}],
          radius: 0.15, kernel: smooth, bend: -10.0}
  - curve: {name: curl5, points: [{point: [0.4755, 0.1545, 0]}, {point: [0.9320, 0.3028, 0]}],
          radius: 0.15, kernel: smooth, bend: -10.0}

output: {formats: [ply], attributes: [growth, strain], preview: true}
