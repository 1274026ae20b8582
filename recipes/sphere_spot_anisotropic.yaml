# Paper figure 2(a), second shape: an anisotropic hot spot. d1 acts along the spot's radial
# direction (angle 0: away from the anchor, along the meridians), d2 across it (around the anchor).
# With d1 > d2 the grown patch gains length along the meridians much more than around: the bulge is
# long and narrow along d1 -- a horn rather than a bulb.
# Test: against the same run with d1 and d2 swapped, the apex rises higher (more meridional length)
# and the bulge is narrower (less circumferential length).
# seed 2: on the shell's tan(theta/2) normal seed 1's last step stalls at this size (1 cut step,
# done_with_warnings); seeds 2 and 3 end done, 0 cut steps, 0 intersecting pairs.
name: sphere_spot_anisotropic
seed: 2
description: Anisotropic hot spot (radial d1 > circumferential d2) grows a horn (fig. 2a).

mesh: {shape: icosphere, radius: 1.0, edge: 0.06}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: shell, pressure: 0.01}
time: {duration: 3.0, step: 0.1, frames: {every: 0.5}}

tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}
      radius: 0.7
      kernel: smooth
      growth: {d1: 1.8, d2: 1.1, angle: 0}     # d1 radial (along the meridians), d2 circumferential

output: {formats: [ply], attributes: [growth, strain], preview: true}
