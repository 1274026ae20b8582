# A staghorn coral for set dressing: upward branches from a holdfast. A flat disc (the holdfast,
# pinned at its rim) has a tracked hot spot at its centre (`track: true`: re-anchored on its tip
# before every step) that raises a stalk out of it; every tip that has grown for 1.5 time units
# splits into two (weight 3) or three (weight 1) children 0.14 away on the flanks of its dome, at a
# random phase from the tip's own stream. Each tip's anchor is biased upwards (`tropism`: strength
# 1.2, times 0.9 per branch order, plus a per-tip wander of 0.3 in a direction drawn from the seed
# and its lineage), so a child that leaves its parent's dome sideways turns up as it grows: the
# antlers of a staghorn, not a splayed bush. A tip older than 1 that comes within 0.25 of another
# stops (`clearance`), contact keeps branches apart, and splits past the third generation are pruned.
# `growcli run recipes/staghorn_coral.yaml --explain` lists the splits; `--seed N` grows another.
name: staghorn_coral
seed: 3
description: Upward branches from a holdfast, steered by a tropism (split tips turn up as they grow).

mesh: {shape: disc, radius: 0.6, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, pressure: 0.005}
time: {duration: 7.0, step: 0.15, frames: {every: 3.5}}
contact: {enabled: true, distance: 0.025}
constraints:
  - pin: {select: {boundary: {within: 0.05}}}   # the holdfast's rim: the ground

tools:
  - spot:
      name: tip
      at: {point: [0, 0, 0]}
      radius: 0.36
      kernel: smooth
      growth: {d1: 6.5, d2: 6.5, angle: 0}
      track: true
      tropism: {direction: [0, 0, 1], strength: 1.2, decay: 1.0, wander: 0.15}

rules:
  limits: {max_depth: 2, max_tools: 9, on_limit: prune}
  productions:
    - {match: tip, age: {min: 2.0}, weight: 3, split: {into: 2, spread: 0.16}}
    - {match: tip, age: {min: 2.0}, weight: 1, split: {into: 3, spread: 0.16}}
    - {match: tip, age: {min: 1.0}, clearance: {max: 0.2}, stop: true}

output: {formats: [ply, glb], attributes: [growth, strain], preview: true}
