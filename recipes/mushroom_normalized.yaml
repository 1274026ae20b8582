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
# Here along by the regularity normalisation (paper §4.2) dT = 1 + λ (dN − 1) r_eff / ρ: the rim
# circle lengthens in step with its radius ρ (the ring's radius of curvature in space, which grows
# with the rim), so the cap comes out smooth. λ = 0.6 rather than the paper's first-order 1: at
# dN = 2.5 per unit time the exact balance of length across and around is ln dT = (r_eff / ρ) ln dN,
# and ln 2.5 / 1.5 ≈ 0.6. The same recipe with a constant d_tangent (recipes/mushroom.yaml) pleats
# its cap.
# Test: the sheet keeps its three-cornered rim, the stem rises > 3 stem radii from it, the cap is
# > 1.8x wider than the stem and close to a surface of revolution (normals in the meridian planes),
# far closer than the constant-dT cap; no intersecting triangle pairs.
name: mushroom_normalized
seed: 1
description: A normalised circular hot curve, spawned at the tip of a stem raised from a triangle, grows a smooth mushroom cap (fig. 2b).

mesh: {shape: triangle, size: 2.0, edge: 0.05}
material: {young: 1.0, poisson: 0.3, thickness: 0.015, pressure: 0.005}
time: {duration: 7.0, step: 0.2, frames: {every: 1.0}}
constraints:
  - pin: {select: {boundary: {within: 0.05}}}   # the rim: the ground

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
              normalize: {factor: 0.6}, duration: 4}

output: {formats: [ply], attributes: [growth, strain], preview: true}
