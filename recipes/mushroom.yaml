# The initial shape is a triangle, as in the paper: a flat equilateral sheet of side 2 whose rim is
# pinned (the ground the mushroom grows from: its three corners stay where they started). A hot
# spot at its centre grows isotropically (d1 = d2 = 5.5, a smooth kernel of radius 0.5) for 3 time
# units: the disc it grows cannot stay flat inside the pinned rim and buckles up (the pressure
# pushes along the normal, +z), and from then on material passes through the growth zone and
# leaves it as a tube of about half its radius, which stops growing: a
# stem 0.3 in radius whose cap widens 1.7 (5.7 radii) above the sheet, over a flared foot. The spot
# is not tracked: a symmetric tip keeps its material anchor on the apex (the top stays within 0.03
# of the axis), whereas a tracked spot (re-anchored on the vertex furthest along the mean normal)
# amplifies any lean: its stem leaned about 30 degrees off the vertical on this sheet.
# At t = 3 a rule on the spot (`time: {min: 3}`) spawns the cap's hot curve: a closed ring
# (`arc: 360`) laid at that time at geodesic distance 0.3 round the vertex at the spot's anchor, the
# stem's tip as it is then (a ring `around` in the tools would sit on the initial flat sheet, which
# has no tip). The ring grows across (d_normal = 2.5) and along for 4 time units: the band's two
# sides fold out into a cap.
# Here along at a constant d_tangent = 1.4, a little under the 1.45 the normalisation
# (recipes/mushroom_normalized.yaml) gives at the start, when the ring's radius is 0.25; as the rim
# widens the length it needs around falls as 1 / radius but the constant keeps adding it, and the
# surplus buckles the cap into pleats. (At 1.45 the pleats fold so tightly at the test size,
# mesh.edge = 0.08, that creases pass through themselves within contact's ring exemption: 91
# intersecting triangle pairs in the last frame at thickness 0.01, 48 at 0.015, 21 at 1.42; at 1.4
# none, and the thicker sheet keeps the pleats deeper than 0.01 does, RMS twist 0.30 against 0.26.)
# Test: the sheet keeps its three-cornered rim, the stem rises > 3 stem radii from it, the cap is
# > 1.8x wider than the stem, and far from a surface of revolution (its normals turn around the
# axis), unlike the normalised cap; no intersecting triangle pairs.
name: mushroom
seed: 2
description: A circular hot curve with a constant tangential rate, spawned at the tip of a stem raised from a triangle, grows a pleated mushroom cap (fig. 2b).

mesh: {shape: triangle, size: 2.0, edge: 0.05}
# Bending: the default shell, at the hinge's thickness 0.015 (not 1.44x: mushroom_normalized, its twin
# whose cap the test compares with this one's, has been on the shell at 0.015, and the two share their
# stem). On the shell's earlier mid-edge normal, whose crease cost saturated as a fold closed, the
# pleats folded through each other (23 pairs at t = 7, test size) or, with the vertex-face contact,
# pressed together in frame 7 for 45 min unfinished; with the tan(θ/2) normal (a closing fold costs
# without bound: docs/model.md, "Bending") the test size (mesh.edge 0.08) ends done in 11 s CPU:
# 0 capped, 0 cut, 0 intersecting pairs in every frame, stem 0.30, cap 2.30x the stem, RMS twist
# 0.29, neck 1.70, top 0.26 off the axis.
material: {young: 1.0, poisson: 0.3, thickness: 0.015, pressure: 0.005}
time: {duration: 7.0, step: 0.2, frames: {every: 1.0}}
constraints:
  - pin: {select: {boundary: {within: 0.05}}}   # the rim: the ground

contact: {enabled: true}                    # the pleats fold against each other: keep them apart

solver: {max_iterations: 2000}                # pleats pressing on each other settle slowly

tools:
  - spot:                                    # the stem: raised out of the sheet
      name: stem
      at: {point: [0, 0, 0]}
      radius: 0.5
      kernel: smooth
      growth: {d1: 5.5, d2: 5.5, angle: 0}
      activation: {start: 0, duration: 3}

rules:
  productions:
    - match: stem                            # the cap: a ring round the stem's tip, laid at t = 3
      time: {min: 3}
      spawn: {name: cap, distance: 0.3, arc: 360, radius: 0.25, kernel: smooth, d_normal: 2.5,
              d_tangent: 1.4, duration: 4}  # about the normalised rate at the start (rho = 0.25), kept

output: {formats: [ply], attributes: [growth, strain], preview: true}
