# Paper figure 2(a), fourth shape: branching. An anisotropic hot spot (radial growth) grows a stalk at the top of a sphere; at
# t = 1 it splits into three spots placed `spread` away from it in seeded directions, and each child
# keeps growing its own tip.
# Test: the final shape has as many tips (local maxima of the distance to the sphere's centre, far
# apart) as the split produces spots.
# Why the shell's mid-edge normal is 2u / |u|^2 (in-plane tan(theta/2)): with the normalised mean
# (sin(theta/2), bounded) this recipe's crotch between the fingers folded a triangle pair flat at
# t = 3.8 (|n_f + n_g| = 1e-12, gradient 900) and every later line search stalled; with tan(theta/2)
# a closing fold costs without bound and the run ends done (growcli/mechanics/shell.py).
name: sphere_spot_branching
seed: 1
description: A hot spot that splits into three grows three branches (fig. 2a).

mesh: {shape: icosphere, radius: 1.0, edge: 0.06}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: shell, pressure: 0.01}
time: {duration: 4.0, step: 0.1, frames: {every: 0.5}}

tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}
      radius: 0.3
      kernel: smooth
      growth: {d1: 2.0, d2: 1.2, angle: 0}    # mostly radial: each spot grows a finger

events:
  - {at: 1.0, split: {tool: tip, into: 3, spread: 0.3}}   # children tip.1, tip.2, tip.3

output: {formats: [ply], attributes: [growth, strain], preview: true}
