# The shipped demo (`make demo`): a hot spot at the top of a slightly pressurised sphere grows a bulb.
# Every key is documented in docs/recipes.md.
name: demo
seed: 1
description: A hot spot at the top of a sphere grows a bulb.

mesh: {shape: icosphere, radius: 1.0, edge: 0.1}

material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: shell, pressure: 0.01}

time:
  duration: 3.0    # time units; a growth factor d applies d**t
  step: 0.1
  frames: {every: 0.5}

tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}    # the vertex furthest along +z
      radius: 0.7
      kernel: smooth
      growth: {d1: 1.6, d2: 1.6, angle: 0}

output:
  formats: [ply, glb]
  attributes: [growth, age, strain]
  preview: true
