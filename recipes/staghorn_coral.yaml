# A staghorn coral for set dressing: upward branches from a holdfast. A flat disc (the holdfast,
# pinned at its rim: what the coral grows from, not a seed sphere) has a tracked hot spot at its
# centre (`track: true`: re-anchored on its tip before every step) that raises a stalk out of it;
# every tip that has grown for 2 time units splits into two (weight 3) or three (weight 1) children
# 0.16 away on the flanks of its dome, at a random phase from the tip's own stream, two generations
# deep (later splits are pruned). Each tip's anchor is biased upwards (`tropism`: strength 1.8 plus
# a per-tip wander of 0.15 in a direction drawn from the seed and its lineage; growcli/tools/apex.py),
# felt once a tip is 1.5-3 spot radii clear of the others: children first leave their parent's dome
# sideways, then turn up and grow side by side, the antlers of a staghorn instead of a splayed bush
# (with the tropism off the same tips end 60-76 degrees off vertical on average, measured at the test
# size; 13-29 with it over seeds 1-3). A tip older than 1 that comes within 0.2 of another stops
# (`clearance`) and contact keeps branches apart. On the shell's tan(θ/2) normal the pull of 1.2 chosen
# on the old normal left seed 1's tips 33 degrees off vertical at the test size (the test asks < 30)
# and 30.7 at full size; 1.5 gave 13.5, 26.9, 28.9 for seeds 1, 2, 3 but 33.8 at full size; 1.8
# gives 13.5, 28.7, 27.8 and 25.5 at full size, all done with 0 intersecting pairs (the ramp that
# keeps siblings apart bounds how far a stronger pull turns them). (On the old normal 1.5-2 creased
# the inside of the bends: 27-64 intersecting triangle pairs at the test size.)
# `growcli run recipes/staghorn_coral.yaml --explain` lists the splits; `--seed N` grows another.
name: staghorn_coral
seed: 1
description: Upward branches from a holdfast, steered by a tropism (split tips turn up as they grow).

mesh: {shape: disc, radius: 0.6, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, pressure: 0.005}
time: {duration: 7.0, step: 0.14, frames: {every: 3.5}}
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
      tropism: {direction: [0, 0, 1], strength: 1.8, decay: 1.0, wander: 0.15}

rules:
  limits: {max_depth: 2, max_tools: 9, on_limit: prune}
  productions:
    - {match: tip, age: {min: 2.0}, weight: 3, split: {into: 2, spread: 0.16}}
    - {match: tip, age: {min: 2.0}, weight: 1, split: {into: 3, spread: 0.16}}
    - {match: tip, age: {min: 1.0}, clearance: {max: 0.2}, stop: true}

output: {formats: [ply, glb], attributes: [growth, strain, branch], preview: true}
