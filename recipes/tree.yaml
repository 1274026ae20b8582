# A broadleaf tree for set dressing, grown from the ground: a trunk that stands, forks into three
# limbs, each limb into two branches, each branch into two twigs (three generations of branching,
# an L-system's A -> [A][A][A], then A -> [A][A]), and leaves at the twig tips. A flat disc (the
# ground plate, pinned at its rim; not a seed sphere) has a tracked hot spot at its centre
# (`track: true`: re-anchored on its tip every step) that raises the trunk. After 2.8 time units it
# splits into three limbs 120 degrees apart (`divergence: 0`: no random phase), the limbs after 1.9
# into two branches, the branches after 1.6 into two twigs 0.25 apart, each pair in the plane at 90 degrees to
# the last (`divergence: 90`, as a decussate fork does); every generation is thinner than the one it
# came from (`set: radius`, 0.4 -> 0.3 -> 0.26 -> 0.22: a trunk thicker than its limbs). Each tip is
# biased upwards (`tropism`: strength 1.2, times 0.55 per branch order, plus a per-tip wander of
# 0.15; growcli/tools/apex.py), so the trunk stands and the higher orders spread into a crown. A tip
# older than 1 that comes within 0.25 of another stops (`clearance`). Each twig, once 1.1 time units
# old, sets a petioled lanceolate blade 0.4 behind its tip (the `leaf` production,
# growcli/tools/leaves.py; `count: 2`, but the second would come 1.1 later, after the run's end),
# which grows 1.9x per time unit. Nothing here is random but the wander (every split's phase is
# fixed), so seeds change the wander and the solver's noise only. On the default shell bending.
# Blades feel no stem pressure (a lamina has the outside on both sides): under the stem's 0.005 they
# rolled up and the solve after their birth never settled. Measured at the test size (edge 0.085,
# tests/test_plants.py): done, 0 intersecting pairs, 12 twigs with 12 blades, every segment
# 3.57-12.7 of its radii long (the test asks > 3). Splits at 1.4 / 1.2 made limbs and branches only
# 2.3-2.8 radii long; twigs 0.13 apart came within the clearance of each other and 3 of 12 stopped
# before their blade; blades from twig age 0.9 crossed 2 steps; a run to 9.0 stalled its last step.
# Longer limbs with two blades per twig (splits at ages 2.4 / 1.9 / 1.7, blades from twig age 1.0,
# 9.0 long) stalled 8-13 steps in the last frame at both sizes (done_with_warnings), not shipped.
# The figures above are the old (sin θ/2) shell normal's. On the tan(θ/2) normal (measured at the test
# size, edge 0.085): seeds 1 and 3 end done_with_warnings, 4-7 steps stalled after the blades' birth
# (t 7.65-8.7), seed 1 with 2 steps that passed folds through each other; seed 3's segments are
# 3.03-8.1 radii, 8 blades all in the crown; 95 CPU-seconds (the old normal: ~20). Twigs of radius
# 0.26 (seed 1): still stalled, one crossing pair. `bending: hinge` is 3-8x cheaper (11-50 CPU-s) but
# not robust either: seed 1 done (limbs 2.75-2.79 radii, one blade at z 1.45 below the fork at 1.50:
# its twig hangs down), seed 3 stalled; with the tropism's decay 0.8 and limbs of radius 0.34, seeds
# 1 and 3 done (shortest segment 2.78 and 2.06 radii), seed 2 stalled with 16 crossing pairs. Not
# shipped; issue 23 stays open on this recipe.
# `growcli run recipes/tree.yaml --explain` lists which bud forked when and every leaf.
name: tree
seed: 1
description: A trunk from the ground forks into limbs, branches and twigs (three generations), with leaves at the twig tips.

mesh: {shape: disc, radius: 0.6, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, pressure: 0.005}
time: {duration: 8.7, step: 0.15, frames: {every: 4.35}}
contact: {enabled: true, distance: 0.03}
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
      tropism: {direction: [0, 0, 1], strength: 1.2, decay: 0.55, wander: 0.15}

rules:
  limits: {max_depth: 3, max_tools: 12, on_limit: prune}
  productions:
    # the trunk forks into three limbs, the limbs into two branches, the branches into two twigs
    - {match: bud, depth: {max: 0}, age: {min: 2.8}, split: {into: 3, spread: 0.18, divergence: 0}}
    - {match: bud, depth: {min: 1, max: 1}, age: {min: 1.9}, split: {into: 2, spread: 0.15, divergence: 90}}
    - {match: bud, depth: {min: 2, max: 2}, age: {min: 1.6}, split: {into: 2, spread: 0.25, divergence: 90}}
    # each generation thinner than its parent
    - {match: bud, depth: {min: 1, max: 1}, age: {max: 0.3}, set: {radius: 0.3}}
    - {match: bud, depth: {min: 2, max: 2}, age: {max: 0.3}, set: {radius: 0.26, growth: {d1: 5.5, d2: 5.5}}}
    - {match: bud, depth: {min: 3}, age: {max: 0.3}, set: {radius: 0.22, growth: {d1: 5.5, d2: 5.5}}}
    - {match: bud, age: {min: 1.0}, clearance: {max: 0.25}, stop: true}
    # leaves at the twig tips
    - match: bud
      depth: {min: 3}
      age: {min: 1.1}
      leaf: {distance: 0.4, divergence: 137.5, jitter: 20, angle: 55, droop: 20, length: 0.3, width: 0.15,
             petiole: 0.04, gap: 0.015, growth: 1.9, duration: 2.0, count: {min: 2, max: 2}}

output: {formats: [ply, glb], attributes: [growth, strain, part, leaf_id], preview: true}
