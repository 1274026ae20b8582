# Paper figure 2(b), first mushroom: a circular hot curve at a stem tip, without the regularity
# normalisation. A small sphere first grows a stem: a ring at its equator grows across (d_normal) but
# not along (d_tangent = 1), so the band lengthens the sphere into a capsule of the sphere's radius.
# Then a ring round the top grows across and, at a constant d_tangent, along: the band's two sides
# fold out into a cap. The constant 1.45 is what the normalisation (recipes/mushroom_normalized.yaml)
# gives at the start, when the ring's radius is 0.25; as the rim widens the length it needs around
# falls as 1 / radius but the constant keeps adding it, and the surplus buckles the cap into pleats.
# Test: the cap is > 1.8x wider than the stem, and far from a surface of revolution (its normals
# turn around the axis), unlike the normalised cap.
name: mushroom
seed: 1
description: A circular hot curve with a constant tangential rate at a stem tip grows a pleated mushroom cap (fig. 2b).

mesh: {shape: icosphere, radius: 0.3, edge: 0.05}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: hinge, pressure: 0.005}
time: {duration: 7.0, step: 0.2, frames: {every: 1.0}}

contact: {enabled: true}                    # the pleats fold against each other: keep them apart

solver: {max_iterations: 2000}                # pleats pressing on each other settle slowly: 500 ended on the cap

tools:
  - curve:                                   # the stem: an extruding ring at the equator
      name: stem
      around: {apex: [0, 0, 1], distance: 0.4712}   # a quarter of the great circle: the equator
      radius: 0.15
      kernel: constant
      d_normal: 2.0
      d_tangent: 1.0
      activation: {start: 0, duration: 3}
  - curve:                                   # the cap: a ring round the stem tip
      name: cap
      around: {apex: [0, 0, 1], distance: 0.3}
      radius: 0.25
      kernel: smooth
      d_normal: 2.5
      d_tangent: 1.45                        # the normalised rate at the start (rho = 0.25), kept
      activation: {start: 3, duration: 4}

output: {formats: [ply], attributes: [growth, strain], preview: true}
