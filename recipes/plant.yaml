# A leafy stem for set dressing: an apex that elongates far and leaves thin blades behind it in a
# spiral (an L-system's `A -> L A` with phyllotaxis). A hot spot at the top of a small sphere (the
# seed, pinned at its bottom) grows isotropically (d1 = d2 = 5.5) and is re-anchored on its tip
# before every step (`track: true`): material passes through the growth zone and leaves it as a tube
# of about half the spot's radius (0.2), so the stem lengthens at about 0.2 x ln 5.5 = 0.34 per time
# unit and ends ~10 stem radii long. At its first check the apex draws its habit from its own random
# stream (`set: {symbol: ...}`, weights 1 : 1): `spiral` keeps that stem and leaves drooping blades,
# `upright` grows a thinner stem faster and holds narrower blades closer to it. Every 0.7-0.75 time
# units of apex growth a `leaf` production adds a blade (growcli/tools/leaves.py): a thin lanceolate
# sheet on a short petiole whose base is welded to the stem 0.015 off its surface, 0.42-0.55 below
# the apex (out of the growth zone, so that internode stays put), leaning 65 (upright: 42) degrees
# off the stem axis and arching down 30 (12) degrees, growing 1.9x per time unit for 2.2 time units;
# the apex's heading then turns by the golden angle (137.5 degrees) plus a jitter of up to 30
# degrees; each habit makes 5 to 9 blades, the number drawn per seed (`count`, an upper bound: a run
# that ends first makes fewer). So seeds differ in habit, leaf count and leaf placement (a fork, tried, made the stem swell under
# fresh welds: some frames self-intersected). Contact keeps blades and stem apart.
# `growcli run recipes/plant.yaml --explain` lists the habit and the leaves as they appear.
# bending: hinge, not the default shell (issue 21), measured at the test size (edge 0.1, step
# 0.25): on the shell with t = 0.029 (the hinge's cylindrical stiffness) the stem stays short and
# its apex opens into a funnel (stalled steps, 68 intersecting pairs in the last frame); t = 0.036
# still ends with 3 intersecting pairs and stalls. Not yet retuned.
name: plant
seed: 1
description: A stem that grows a spiral of thin petioled leaf blades behind its apex, in one of two habits.

mesh: {shape: icosphere, radius: 0.5, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: hinge, pressure: 0.0}
time: {duration: 6.0, step: 0.15, frames: {every: 1.5}}
contact: {enabled: true, distance: 0.03, stiffness: 40}
constraints:
  - pin: {select: {apex: [0, 0, -1]}}    # the seed sits in the ground

tools:
  - spot:
      name: apex
      at: {apex: [0, 0, 1]}
      radius: 0.4
      kernel: smooth
      growth: {d1: 5.5, d2: 5.5, angle: 0}
      track: true

rules:
  productions:
    # the habit, drawn once from the apex's own stream at its first check (an L-system's A -> B)
    - {match: apex, weight: 1, set: {symbol: spiral}}
    - {match: apex, weight: 1, set: {symbol: upright, growth: {d1: 6.2, d2: 6.2}, radius: 0.36}}
    # spiral: drooping lanceolate blades, 137.5 deg (the golden angle) apart
    - match: spiral
      age: {min: 0.75}
      leaf: {distance: 0.55, divergence: 137.5, jitter: 30, angle: 65, droop: 30, length: 0.3,
             width: 0.15, petiole: 0.06, gap: 0.015, growth: 1.9, duration: 2.2, count: {min: 5, max: 9}}
    # upright: narrow blades held close to a taller, thinner stem
    - match: upright
      age: {min: 0.7}
      leaf: {distance: 0.42, divergence: 137.5, jitter: 30, angle: 42, droop: 12, length: 0.34,
             width: 0.1, petiole: 0.05, gap: 0.015, growth: 1.85, duration: 2.2, count: {min: 5, max: 9}}

output: {formats: [ply, glb], attributes: [growth, strain, part, leaf_id], preview: true}
