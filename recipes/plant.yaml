# A forking plant for set dressing, grown from the ground: a flat disc (the soil, pinned at its rim;
# no seed sphere) has a tracked hot spot at its centre (`track: true`, re-anchored on its tip before
# every step) that raises a stem out of it, steered up (`tropism`, strength 1.2, a per-tip wander of
# 0.15). The stem is staghorn_coral's (radius 0.36, growth 6.5): a narrower, faster tip (0.28, 8) made
# a spike whose two children, 0.14 apart, never separated; the fused tips crumpled under the contact
# of the blades seated in their crotch and the solve stalled (no frame at the test size). At t = 1.8
# the apex forks (a `split`, depth 0 only): into two tips or three (weights 1 : 1), 0.2 apart on
# its dome, which first grow apart and then turn up. On the fork's tips (`depth: {min: 1}`: a leaf
# production eligible on the trunk at the fork's step won the draw a quarter of the time and consumed
# the split, a plant that never forked) every 0.45 time units of a tip's growth a `leaf` production
# adds a blade (growcli/tools/leaves.py) 0.4 below the apex, 137.5 degrees round from the last (plus
# up to +-30 of jitter), 80 degrees off the stem: a flat lanceolate sheet on a petiole 0.1 long (on a
# 0.05 one the first blades, nearer the stem, folded about their midrib: thickness/length 0.16-0.34),
# 0.001 thick (a twentieth of the stem's wall), budgeted at 400 triangles at every size (`triangles`;
# its margin is meshed 0.3x finer, so about twice that). Its lamina grows 3.26x per time unit for one
# time unit, then only its margin (`margin_from: 1.0`), 1.75x per time unit for half a unit (a narrow
# band at the edge, tapering to the tip and the base, outgrows the lamina, which ruffles it: formed on
# the grown blade, the waves are short), round a midrib 30x stiffer (`rib`); grown by the run's end
# when born by t = 3.9. Each tip makes 4 to 6 blades
# (`count`, drawn per tip from its own stream), so seeds differ in branch count (2 or 3 tips), leaf
# count and placement. A blade's base row is tied to its stem inside the solve
# (growcli/mechanics/ties.py): a fork's stem that swells under a fresh blade carries the base with it.
# Contact keeps blades and stems apart; its distance, 0.02, is under `rings` (6) blade edges: at 0.03
# a 500-triangle blade (edges 0.01) repelled itself and its first solve did not end in 3 CPU-minutes
# (bench/lone_blade.py; 4 CPU-s for all ten steps at 0.02). Its stiffness, 100: at 40 one seed of
# eight (7791649179067541069, at the test size) passed a blade's ruffle through itself (22 pairs).
# At t = 4.2 each tip ends in a flower (`flower`, growcli/tools/petals.py): 5-7 obovate petals round
# its apex, blades tied to it as the leaves are, 0.004 thick (at the leaves' 0.001 a petal's bending is
# under the solver's tolerance and it hardly curls), each curling out and back (`curl`).
# `growcli run recipes/plant.yaml --explain` lists the fork, the leaves and the flowers as they appear.
# Measured: see docs/gallery.md (plant) for what a run of this recipe gave and at what size.
name: plant
seed: 6419484414453993920
description: A plant from the ground that forks into two or three stems with ruffled, ribbed leaf blades.

mesh: {shape: disc, radius: 0.6, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, pressure: 0.005}
time: {duration: 5.4, step: 0.15, frames: {every: 2.7}}
contact: {enabled: true, distance: 0.02, stiffness: 100, rings: 6}
constraints:
  - pin: {select: {boundary: {within: 0.05}}}    # the ground

tools:
  - spot:
      name: apex
      at: {point: [0, 0, 0]}
      radius: 0.36
      kernel: smooth
      growth: {d1: 6.5, d2: 6.5, angle: 0}
      track: true
      tropism: {direction: [0, 0, 1], strength: 1.2, decay: 1.0, wander: 0.15}

rules:
  limits: {max_depth: 1, max_tools: 4, on_limit: prune}
  productions:
    # the fork: two tips or three, once (depth 0 only; its children are depth 1)
    - {match: apex, time: {min: 1.8}, depth: {max: 0}, weight: 1, split: {into: 2, spread: 0.2}}
    - {match: apex, time: {min: 1.8}, depth: {max: 0}, weight: 1, split: {into: 3, spread: 0.2}}
    # ruffled, ribbed blades, 137.5 deg (the golden angle) apart, 4-6 per tip
    - match: apex
      age: {min: 0.45}
      depth: {min: 1}
      leaf: {distance: 0.4, divergence: 137.5, jitter: 30, angle: 80, length: 0.25, width: 0.12,
             petiole: 0.1, gap: 0.015, growth: 3.26, duration: 1.5, margin_from: 1.0, count: {min: 4, max: 6},
             triangles: 400, margin: 1.75, rib: 30, thickness: 0.001}
    # late in the run each tip ends in a flower (docs/rules.md "Flowers"): 5-7 obovate petals round the
    # apex, each curling out and back (`curl`, drawn per flower with the count and length); weight 1000 so
    # a leaf falling due at the same check almost never wins the draw (a lost flower does not come back)
    - match: apex
      time: {min: 4.2}
      depth: {min: 1}
      weight: 1000
      flower: {petals: {min: 5, max: 7}, distance: 0.1, angle: 50, length: {min: 0.1, max: 0.14}, width: 0.08,
               gap: 0.015, growth: 1.8, duration: 1.2, curl: {min: 12, max: 18}, triangles: 100, thickness: 0.004}

output: {formats: [ply, glb], attributes: [growth, strain, part, leaf_id, branch], preview: true}
