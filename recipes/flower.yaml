# Paper figure 2(c), right: a flower whose corners grow into petals. A flat disc carries five hot
# spots on its rim, evenly spaced (the "corners" of a pentagon); each grows the rim around it, mostly
# radially (d1 along the direction away from the spot, d2 barely around it), so five petals push out
# of the disc and, having more length than the flat disc can hold, bend out of its plane.
# Limitation: the side each petal bends to is left to the seeded symmetry-breaking noise -- the paper's
# petals all curl the same way; a compression pressure (balanced on this free sheet, 2e-4 to 0.1)
# does not make them curl one way either: they twist or fold over.
# Test: the rim has as many petals (maxima of its distance to the centre) as spots, each grown well
# beyond the disc, and the rim leaves the plane.
name: flower
seed: 1
description: Five growing rim spots on a disc grow five petals that curl up (fig. 2c).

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

output: {formats: [ply], attributes: [growth, strain], preview: true}
