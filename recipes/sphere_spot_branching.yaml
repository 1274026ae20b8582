# Paper figure 2(a), fourth shape: branching. An anisotropic hot spot (radial growth) grows a stalk at the top of a sphere; at
# t = 1 it splits into three spots placed `spread` away from it in seeded directions, and each child
# keeps growing its own tip.
# Test: the final shape has as many tips (local maxima of the distance to the sphere's centre, far
# apart) as the split produces spots.
# Ends done_with_warnings at this size: why its last steps stall (measured, one run with the solver
# instrumented): at t = 3.8 the solve folds one triangle pair in the crotch between the fingers flat
# onto itself (the two face normals opposite, |n_f + n_g| = 1e-12; dihedral turns there were already
# ~150 deg at t = 3.7). The shell's averaged mid-edge normal (growcli/mechanics/shell.py) gives a
# crease a cost that saturates (its in-plane part is sin(theta/2), bounded) so a compressed crotch can
# close a fold at a finite energy; at the closed fold the normal is undefined and the gradient
# (proportional to 1 / |n_f + n_g|) reached 900 there, so every line search after stalls, cut halves
# too. The mid-edge normal 2u / |u|^2 (in-plane tan(theta/2), libshell's tan-angle form: the same to
# O(theta^3), a closing fold costs without bound) removed it in a trial: done, 0 capped or stalled,
# 0 pairs, and it also let sphere_spot_twisted and mushroom run clean on the shell; but at their test
# sizes unmade_bed's folds then rose 0.023 (< 0.05), leaf_from_stem's blade came out 0.37x as thick as
# long (> 0.35) and branching_coral stalled 4 steps, so that change waits for those to be retuned.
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
