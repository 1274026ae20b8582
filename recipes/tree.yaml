# A trunk that forks three times into a crown, for set dressing: deterministic branching planes, a
# stop, and thinner branches each generation, the controls an artist reaches for first. A tracked hot
# spot (`track: true`: re-anchored on its tip every step) grows a trunk from the top of a small seed
# sphere pinned at its bottom; after 2 time units it forks in two (children 0.15 from the apex, on
# the flanks of its dome); each child first narrows its spot (`set: radius`, so the branch is
# thinner than the trunk), grows 2 time units and forks again in the plane turned by 90 degrees
# (`divergence: 90`, decussate forks), down to the third generation, whose tips stop after 2 time
# units: eight branch tips on a three-generation crown. Nothing here is random (divergence fixes every
# phase), so seeds change only the solver's symmetry-breaking noise; the `tools` budget (8) is what
# the three forks make, and any extra fork would stop the run with exit 1 (`on_limit: stop`).
name: tree
seed: 4
description: A trunk that forks three times in alternating planes into a crown.

mesh: {shape: icosphere, radius: 0.5, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: hinge, pressure: 0.0}
time: {duration: 8.1, step: 0.15, frames: {every: 2.7}}
contact: {enabled: true, distance: 0.025}
constraints:
  - pin: {select: {apex: [0, 0, -1]}}

tools:
  - spot:
      name: bud
      at: {apex: [0, 0, 1]}
      radius: 0.4
      kernel: smooth
      growth: {d1: 5.5, d2: 5.5, angle: 0}
      track: true

rules:
  limits: {max_depth: 3, max_tools: 8, on_limit: stop}
  productions:
    - {match: bud, depth: {max: 0}, age: {min: 2.0}, split: {into: 2, spread: 0.15, divergence: 0}}
    - {match: bud, depth: {min: 1, max: 1}, age: {max: 0.5}, set: {radius: 0.32}}
    - {match: bud, depth: {min: 2}, age: {max: 0.5}, set: {radius: 0.27}}
    - {match: bud, depth: {min: 1, max: 2}, age: {min: 2.0}, split: {into: 2, spread: 0.13, divergence: 90}}
    - {match: bud, depth: {min: 3}, age: {min: 2.0}, stop: true}

output: {formats: [ply, glb], attributes: [growth, strain], preview: true}
