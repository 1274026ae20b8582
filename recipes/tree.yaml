# A young tree for set dressing: a trunk that stands, sheds branches in a spiral and thins as it
# goes, branches that shed side shoots, side shoots that shed twigs (monopodial growth, an L-system's
# A -> A [B]). A tracked hot spot (`track: true`: re-anchored on its tip every step) grows a trunk
# from the top of a small seed sphere pinned at its bottom. From t = 2.3, every 0.9 time units of
# trunk growth a lateral production (`split` with `keep: true`, `into: 1`) adds a branch bud 0.17
# from the apex, on the flank of its dome (so the branch leaves the trunk at about 50 degrees), each
# 137.5 degrees (the golden angle) round from the last: four branches in a spiral. The trunk's spot
# narrows as branches accumulate below it (`descendants`: a taper), and each generation grows
# thinner and slower than the one it came from (`set: radius, growth`: apical dominance keeps the
# trunk the leader). Each branch sheds one side shoot after 1.2 time units, on alternate sides
# (`divergence: 180`), and the first side shoots one twig: three generations of branching. Nothing
# here is random (divergence fixes every phase), so seeds change only the solver's symmetry-breaking
# noise. `growcli run recipes/tree.yaml --explain` lists which bud sprouted when.
# bending: hinge, not the default shell (issue 21), measured at the test size (edge 0.085): on the
# shell with t = 0.029 (the hinge's cylindrical stiffness) the trunk above the branches thins into a
# crumpled strand with a flattened tip (last frame stalled, a sliver of 0.8 degrees); t = 0.035
# also self-intersected (193 pairs); pressure 0.002 kept the strand; pressure 0.008 ends done with
# 0 intersections but the trunk leans far off vertical and wrinkles; half the step (0.075, t = 0.029)
# stalled on slivers from t = 2.7 and ended with 43 intersecting pairs. Not yet retuned.
name: tree
seed: 1
description: A trunk that stands and sheds branches in a 137.5-degree spiral, each shedding thinner twigs.

mesh: {shape: icosphere, radius: 0.5, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: hinge, pressure: 0.0}
time: {duration: 8.1, step: 0.15, frames: {every: 2.7}}
contact: {enabled: true, distance: 0.035}
constraints:
  - pin: {select: {apex: [0, 0, -1]}}

tools:
  - spot:
      name: bud
      at: {apex: [0, 0, 1]}
      radius: 0.42
      kernel: smooth
      growth: {d1: 5.5, d2: 5.5, angle: 0}
      track: true

rules:
  limits: {max_depth: 3, max_tools: 12, on_limit: prune}
  productions:
    # the trunk: four laterals 0.9 time units apart once it stands, each 137.5 deg round from the last
    - {match: bud, depth: {max: 0}, age: {min: 0.9}, time: {min: 2.3, max: 5.2}, split: {into: 1, keep: true, spread: 0.17, divergence: 137.5}}
    # taper: the trunk's spot narrows as branches accumulate below it
    - {match: bud, depth: {max: 0}, descendants: {min: 3}, set: {radius: 0.36}}
    - {match: bud, depth: {max: 0}, descendants: {min: 6}, set: {radius: 0.33}}
    # branches: thinner and slower than the trunk (apical dominance), each sheds one side shoot
    - {match: bud, depth: {min: 1, max: 1}, age: {max: 0.5}, time: {max: 4.0}, set: {radius: 0.3, growth: {d1: 4.5, d2: 4.5}}}
    # the upper branches, with less time left, keep the trunk's rate
    - {match: bud, depth: {min: 1, max: 1}, age: {max: 0.5}, time: {min: 4.01}, set: {radius: 0.3}}
    - {match: bud, depth: {min: 2, max: 2}, age: {max: 0.5}, set: {radius: 0.27, growth: {d1: 4.4, d2: 4.4}}}
    - {match: bud, depth: {min: 3}, age: {max: 0.5}, set: {radius: 0.25, growth: {d1: 3.5, d2: 3.5}}}
    - {match: bud, depth: {min: 1, max: 1}, age: {min: 1.2}, descendants: {max: 0}, split: {into: 1, keep: true, spread: 0.15, divergence: 180}}
    - {match: bud, depth: {min: 2, max: 2}, age: {min: 1.2}, time: {max: 5.4}, descendants: {max: 0}, split: {into: 1, keep: true, spread: 0.12, divergence: 180}}

output: {formats: [ply, glb], attributes: [growth, strain], preview: true}
