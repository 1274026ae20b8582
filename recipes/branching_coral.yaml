# Paper figure 2(g), grown from the ground: a coral of rounded branches, thick at the base, grown by
# random apex splitting from a holdfast, the mechanics pushing the branches apart. A flat disc (the
# holdfast, pinned at its rim: what the coral grows from, not a seed sphere) has a tracked hot spot at
# its centre (`track: true`: re-anchored on its tip before every step) that raises a stalk out of it;
# every tip that has grown for 1.9 time units splits, into two (weight 3) or three (weight 1) children
# placed 0.16 away on the flanks of its dome at a random phase drawn from the tip's own random
# stream, and each child grows its own branch, thinner than its parent (`set: radius` per depth:
# 0.44 at the foot, 0.36, 0.32, 0.3), so the coral is thickest at its base. Each tip's anchor is
# biased upwards (`tropism`: strength 1.15, times 0.9 per branch order, plus a per-tip wander of 0.2;
# growcli/tools/apex.py), felt once a tip is 1.5-3 spot radii clear of the others, so children
# first leave their parent's dome sideways, then rise: fingers that reach up and out, not antlers. A
# tip older than 1 that comes within 0.3 of another stops (`clearance`), contact keeps their surfaces
# apart, and the depth budget ends the branching: splits that would make a fourth generation are
# pruned (and recorded as such). Tried at the test size (edge 0.085): a stronger pull (1.4) creased
# the inside of the bends (29 intersecting pairs, stalled steps); 0.9 left the upper branches level;
# splits every 1.5 left middle branches under 3 of their radii long. On the shell's tan(θ/2) normal
# (test size, edge 0.085): seed 2 done, 0 crossing pairs, shortest segment 2.90 radii (the test asks
# > 3), seed 1 2.37: the short ones are middle segments whose measured radius is their parent's fat
# crotch (0.23-0.27 against ~0.16 for a free tube of R 0.32). Tried and not shipped: faster growth for
# the thinner generations (d 7.5 at depth 2, 8.5 at depth 3) 2.77 / 2.79 (seeds 1 / 2), with d 7 at
# depth 1 too it stalled (seeds 1-3); splits at 2.0-2.1 (8.1-8.4 long) 2.25 and stalled; a pull of
# 1.5 2.37; gentler thinning (0.4, 0.37, 0.35) 2.41. `growcli run
# recipes/branching_coral.yaml --explain` prints which tip split when, into what; `--seed N` grows
# another coral of the same family (docs/gallery/coral_batch.png: 8 of them).
name: branching_coral
seed: 2
description: Random apex splitting grows a coral of rounded, rising branches from a holdfast (fig. 2g).

mesh: {shape: disc, radius: 0.6, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, pressure: 0.005}
time: {duration: 7.8, step: 0.15, frames: {every: 3.9}}
contact: {enabled: true, distance: 0.025}
constraints:
  - pin: {select: {boundary: {within: 0.05}}}   # the holdfast's rim: the ground

tools:
  - spot:
      name: tip
      at: {point: [0, 0, 0]}
      radius: 0.44
      kernel: smooth
      growth: {d1: 6.0, d2: 6.0, angle: 0}
      track: true
      tropism: {direction: [0, 0, 1], strength: 1.15, decay: 0.9, wander: 0.2}

rules:
  limits: {max_depth: 3, max_tools: 16, on_limit: prune}
  productions:
    - {match: tip, age: {min: 1.9}, weight: 3, split: {into: 2, spread: 0.16}}
    - {match: tip, age: {min: 1.9}, weight: 1, split: {into: 3, spread: 0.16}}
    # thinner at each generation: thick at the base
    - {match: tip, depth: {min: 1, max: 1}, age: {max: 0.3}, set: {radius: 0.36}}
    - {match: tip, depth: {min: 2, max: 2}, age: {max: 0.3}, set: {radius: 0.32}}
    - {match: tip, depth: {min: 3}, age: {max: 0.3}, set: {radius: 0.3}}
    - {match: tip, age: {min: 1.0}, clearance: {max: 0.3}, stop: true}

output: {formats: [ply, glb], attributes: [growth, strain, branch], preview: true}
