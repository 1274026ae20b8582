# A broadleaf tree for set dressing, grown from the ground: a trunk that stands, forks into three
# limbs, each limb into two branches, each branch into two twigs (three generations of branching,
# an L-system's A -> [A][A][A], then A -> [A][A]), and leaves at the twig tips. A flat disc (the
# ground plate, pinned at its rim; not a seed sphere) has a tracked hot spot at its centre
# (`track: true`: re-anchored on its tip every step) that raises the trunk. After 2.8 time units it
# splits into three limbs 120 degrees apart (`divergence: 0`: no random phase), the limbs after 1.9
# into two branches, the branches after 1.9 into two twigs 0.25 apart, each pair in the plane at 90
# degrees to the last (`divergence: 90`, as a decussate fork does); every generation is thinner than
# the one it came from (`set: radius`, 0.4 -> 0.3 -> 0.26 -> 0.22: a trunk thicker than its limbs)
# and grows faster (d 6 -> 7: a tube lengthens by about (R/2) ln d per time unit, so its length over
# its radius goes as ln d). Each tip is biased upwards (`tropism`: strength 1.2, times 0.65 per
# branch order, plus a per-tip wander of 0.15; growcli/tools/apex.py), so the trunk stands and the
# higher orders spread into a crown. A tip older than 1 that comes within 0.25 of another stops
# (`clearance`). Each twig, once 1.1 time units old, sets a petioled lanceolate blade (the `leaf`
# production, growcli/tools/leaves.py) 0.4 behind its tip or, on a twig shorter than 0.8, half way
# along it (docs/rules.md: a blade sits on its own twig, never below its fork), which grows 1.9x per
# time unit (`count: 2`, but the second would come after the run's end). Nothing here is random but
# the wander (every split's phase is fixed), so seeds change the wander only. On the default shell
# bending; blades feel no stem pressure (a lamina has the outside on both sides).
# The remesh is adaptive (finer where the tubes curve, down to 0.05): on a uniform mesh at the test
# size (edge 0.085) a twig's tip pinched an edge to 1e-5 (rest length 0.037) under a valence-3 apex
# vertex that the remesh may not collapse, and the shell's bending of those near-flat triangles
# (area 4e-9) has no usable derivative there (its finite difference 1e4x its gradient): every line
# search stalled on those two vertices, with or without blades (seeds 1 and 3 done_with_warnings).
# With the adaptive remesh seeds 1 and 3 end done, 0 intersecting pairs, 12 blades on 12 twigs.
# Known gap (tests/test_plants.py, SHORT_SEGMENTS): the shortest segment is 2.3-2.9 of its radii at
# the test size (the test asks > 3): 2.83 on seed 1, 2.36 on seed 3. Full size: done, 0 pairs in
# both frames, 12 tips with 12 blades, 6485 vertices, segments 2.27-6.19 radii, 54 CPU-s. Tried at the test size with the adaptive remesh:
# the previous splits (branches at 1.6) and d 5.5 gave 2.28 / 2.43 (seeds 1 / 3) and a twig without
# a blade; d 7 with the branches at 1.6 gave 2.40 / 2.43 and a blade hung below the trunk's fork.
# Without the adaptive remesh, on the hinge, or with the tropism's decay at 0.8 (last session's
# trials): stalled steps or a segment of 2.06-2.79 radii.
# `growcli run recipes/tree.yaml --explain` lists which bud forked when and every leaf.
name: tree
seed: 1
description: A trunk from the ground forks into limbs, branches and twigs (three generations), with leaves at the twig tips.

mesh: {shape: disc, radius: 0.6, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, pressure: 0.005}
time: {duration: 8.7, step: 0.15, frames: {every: 4.35}}
contact: {enabled: true, distance: 0.03}
# finer where the tubes curve (twig tips): a coarse tip pinched an edge to nothing and the shell stalled on it
remesh: {adaptive: {min_edge: 0.05, turning: 30}}
constraints:
  - pin: {select: {boundary: {within: 0.05}}}   # the ground plate's rim

tools:
  - spot:
      name: bud
      at: {point: [0, 0, 0]}
      radius: 0.4
      kernel: smooth
      growth: {d1: 6.0, d2: 6.0, angle: 0}
      track: true
      tropism: {direction: [0, 0, 1], strength: 1.2, decay: 0.65, wander: 0.15}

rules:
  limits: {max_depth: 3, max_tools: 12, on_limit: prune}
  productions:
    # the trunk forks into three limbs, the limbs into two branches, the branches into two twigs
    - {match: bud, depth: {max: 0}, age: {min: 2.8}, split: {into: 3, spread: 0.18, divergence: 0}}
    - {match: bud, depth: {min: 1, max: 1}, age: {min: 1.9}, split: {into: 2, spread: 0.15, divergence: 90}}
    - {match: bud, depth: {min: 2, max: 2}, age: {min: 1.9}, split: {into: 2, spread: 0.25, divergence: 90}}
    # each generation thinner than its parent
    - {match: bud, depth: {min: 1, max: 1}, age: {max: 0.3}, set: {radius: 0.3, growth: {d1: 7.0, d2: 7.0}}}
    - {match: bud, depth: {min: 2, max: 2}, age: {max: 0.3}, set: {radius: 0.26, growth: {d1: 7.0, d2: 7.0}}}
    - {match: bud, depth: {min: 3}, age: {max: 0.3}, set: {radius: 0.22, growth: {d1: 7.0, d2: 7.0}}}
    - {match: bud, age: {min: 1.0}, clearance: {max: 0.25}, stop: true}
    # leaves at the twig tips
    - match: bud
      depth: {min: 3}
      age: {min: 1.1}
      leaf: {distance: 0.4, divergence: 137.5, jitter: 20, angle: 55, droop: 20, length: 0.3, width: 0.15,
             petiole: 0.04, gap: 0.015, growth: 1.9, duration: 2.0, count: {min: 2, max: 2}}

output: {formats: [ply, glb], attributes: [growth, strain, part, leaf_id], preview: true}
