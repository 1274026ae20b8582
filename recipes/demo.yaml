# The shipped demo (`make demo`): a sphere whose top swells into a bulb under a hot spot.
# Every key is documented in docs/recipes.md.
name: demo
seed: 1
description: A hot spot at the top of a sphere grows a bulb.

mesh: {shape: icosphere, radius: 1.0, edge: 0.15}

material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: hinge}

time:
  duration: 2.0    # time units; a growth factor d applies d**t
  step: 0.1
  frames: {every: 0.5}

tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}    # the vertex furthest along +z
      radius: 0.6
      kernel: smooth
      growth: {d1: 1.5, d2: 1.5, angle: 0}

output:
  formats: [ply]
  attributes: [growth, age]
  preview: true
