# A trunk that forks into a crown, for set dressing: deterministic branching planes, a height
# trigger and a stop, the controls an artist reaches for first. A hot spot grows a trunk from the
# top of a sphere; once its tip is 1.6 above the centre it forks in two, then every 0.9 time units
# each bud forks again in the plane turned by 90 degrees (`divergence: 90`, decussate forks) until
# the third generation, whose buds stop growing after 1.2: a trunk under a broccoli-like crown of
# eight lobes. Nothing here is random (divergence fixes every phase), so seeds change only the
# solver's symmetry-breaking noise; the `tools` budget (8) is what the three forks make, and any
# extra fork would stop the run with exit 1 (`on_limit: stop`).
name: tree
seed: 4
description: A trunk that forks three times in alternating planes into a crown.

mesh: {shape: icosphere, radius: 1.0, edge: 0.08}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: hinge, pressure: 0.01}
time: {duration: 6.0, step: 0.1, frames: {every: 0.5}}

tools:
  - spot:
      name: bud
      at: {apex: [0, 0, 1]}
      radius: 0.3
      kernel: smooth
      growth: {d1: 3.0, d2: 3.0, angle: 0}

rules:
  limits: {max_depth: 3, max_tools: 8, on_limit: stop}
  productions:
    - {match: bud, depth: {max: 0}, height: {min: 1.6}, split: {into: 2, spread: 0.3, divergence: 0}}
    - {match: bud, depth: {min: 1, max: 2}, age: {min: 0.9}, split: {into: 2, spread: 0.3, divergence: 90}}
    - {match: bud, depth: {min: 3}, age: {min: 1.2}, stop: true}

output: {formats: [ply, glb], attributes: [growth, strain], preview: true}
