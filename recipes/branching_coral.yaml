# Paper figure 2(g): a coral grown by random apex splitting, the mechanics pushing the branches
# apart. A tracked hot spot (`track: true`: re-anchored on its tip before every step, so it stays on
# the apex of its branch) grows a stalk from a small seed sphere pinned at its bottom; every tip
# that has grown for 1.8 time units splits, into two (weight 3) or three (weight 1) children placed
# 0.14 away on the flanks of its dome at a random phase drawn from the tip's own random stream, and
# each child grows its own branch. A tip older than 1 that comes within 0.25 of another tip stops
# (`clearance`), contact keeps their surfaces apart, and the depth budget ends the branching: splits
# that would make a fourth generation are pruned (and recorded as such).
# `growcli run recipes/branching_coral.yaml --explain` prints which tip split when, into what;
# `--seed N` grows another coral of the same family.
# bending: hinge, not the default shell: on the shell's tan(theta/2) mid-edge normal the test size
# (tests/test_plants.py, edge 0.085) stalls 4 steps and passes one fold through another at t = 7.2
# (done_with_warnings); on hinge it ends done, 0 pairs, every segment > 3 radii. A holdfast coral on
# the shell (no seed sphere) is done and clean there but its middle segments are 2.90 radii (the
# test asks > 3): not shipped yet.
name: branching_coral
seed: 2
description: Random apex splitting grows a coral from a sphere (fig. 2g).

mesh: {shape: icosphere, radius: 0.5, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: hinge, pressure: 0.0}
time: {duration: 7.2, step: 0.15, frames: {every: 2.4}}
contact: {enabled: true, distance: 0.025}
constraints:
  - pin: {select: {apex: [0, 0, -1]}}

tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}
      radius: 0.36
      kernel: smooth
      growth: {d1: 6.5, d2: 6.5, angle: 0}
      track: true

rules:
  limits: {max_depth: 3, max_tools: 16, on_limit: prune}
  productions:
    - {match: tip, age: {min: 1.8}, weight: 3, split: {into: 2, spread: 0.14}}
    - {match: tip, age: {min: 1.8}, weight: 1, split: {into: 3, spread: 0.14}}
    - {match: tip, age: {min: 1.0}, clearance: {max: 0.25}, stop: true}

output: {formats: [ply, glb], attributes: [growth, strain], preview: true}
