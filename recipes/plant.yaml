# A stem whose apex alternates leaves and continues (an L-system's `A -> L A`). An anisotropic hot
# spot at the top of a small sphere elongates a stem (d1 along the stem, d2 around it). Every time
# the apex has grown for 1 time unit it spawns a leaf: a hot curve on a 150-degree arc around the
# apex, 0.3 below it, growing along and across the curve for 2 time units, so the band bulges into a
# leaf; the apex's heading then turns by 180 degrees, so the next leaf grows on the other side, and
# its age restarts. `growcli run recipes/plant.yaml --explain` lists the leaves as they appear.
name: plant
seed: 2
description: A stem that grows alternate leaves from hot curves at its apex.

mesh: {shape: icosphere, radius: 0.6, edge: 0.06}
material: {young: 1.0, poisson: 0.3, thickness: 0.015, bending: hinge, pressure: 0.01}
time: {duration: 6.0, step: 0.1, frames: {every: 0.5}}

tools:
  - spot:
      name: apex
      at: {apex: [0, 0, 1]}
      radius: 0.35
      kernel: smooth
      growth: {d1: 2.2, d2: 1.4, angle: 0}

rules:
  limits: {max_depth: 0, max_tools: 1}    # the apex never splits
  productions:
    - match: apex
      age: {min: 1.0}
      spawn: {name: leaf, distance: 0.3, arc: 150, heading: 0, divergence: 180, radius: 0.1,
              d_tangent: 1.8, d_normal: 2.5, duration: 2.0}

output: {formats: [ply, glb], attributes: [growth, strain], preview: true}
