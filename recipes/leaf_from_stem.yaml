# Paper figure 2(b), leaves: a hot curve at a stem tip grows a blade (partial). The small sphere
# first grows a stem (as the mushrooms did before they started from a triangle): a ring at its
# equator grows across only and extrudes it into a capsule of the sphere's radius. The leaf's hot curve is an arc
# of the meridian in the x-z plane, from 15° off the apex down the +x side (six control points on
# the sphere, 12° apart); its two lowest points lie inside the stem ring's band, so the extrusion
# stretches the curve's lower end down the stem before the blade starts (paper §4.2: a curve that
# the surface enlarges before it is activated). From t = 3 the curve grows across (d_normal 3.5)
# and, normalised as the mushroom cap, along: like the cap's ring the band folds out into a flange,
# here a quarter-annulus in the curve's plane on one side of the tip: a blade, up and out to +x.
# λ = 0.6, a little above the exact balance ln 3.5 / 2.5 = 0.5 (0.45 grows a blade a fifth shorter;
# 0.75 a wider, thicker one that folds back over the tip). The intensity fades to 0.2 at both ends
# so the blade's sides close.
# Partial: the two faces of the fold stay about the band's width apart (0.3 ≈ the stem radius), so
# this is a thick, fleshy blade, not a thin lamina. The paper's half circle through the apex (its
# ends on both sides) grows a T-shaped crest whose ends hang down (docs/gallery.md).
# Pressure 0: 0.001 thickens the blade by a fifth, 0.005 by 40 %.
# Thickness 0.029 on the shell's first normal (0.02 on the old hinge form, 3x too stiff in cylindrical
# bending: 0.02 x 3^(1/3)); at half that the blade came out creased with a spike at its top end.
# On the shell's tan(θ/2) mid-edge normal (docs/model.md, "Bending"; test size, edge 0.06) 0.029
# grew the blade 0.37x as thick as long; 0.027 grows it 0.27x (3.4 stem radii long, 0.92 thick: stem radii),
# every step on its tolerance. 0.026 came out 0.35x (the blade twisted about its length); 0.025 and
# 0.024 (0.27x, 0.26x) each stalled a step at t = 9-10, as did normalize factor 0.55 (0.31x).
# Edge 0.06 (the test size), not 0.05: at 0.05 each of 0.026, 0.027 and 0.0275 stalled one step
# (t = 6-9) and ended done_with_warnings, while 0.028, which ends done there, grows the blade 0.41x
# as thick as long at 0.06 (0.0275: 0.31x); at 0.06 with 0.027 every step ends on its energy stop
# (time.step 0.05 there stalled one at t = 7).
# Step 0.1 on the shell: at 0.2 the full-size run (edge 0.05) grew that spike at t = 7-9 (slivers
# under 1 degree, stalled steps, 9-14 intersecting pairs at t = 0.025, 0.029 and 0.035 alike);
# at 0.1 every step ends on its energy stop with no intersections. The curve starts
# 15° off the apex: started on it, the blade's top edge curled into a loop at some headings.
# Test: the blade lies in the curve's plane, on the +x side, > 2.5x the stem radius long, and
# < 0.35x as thick as long and < 1.25 stem radii thick.
name: leaf_from_stem
seed: 1
description: A normalised hot curve down one side of a stem tip grows a blade (fig. 2b, leaves).

mesh: {shape: icosphere, radius: 0.3, edge: 0.06}
material: {young: 1.0, poisson: 0.3, thickness: 0.027, pressure: 0.0}
time: {duration: 10.0, step: 0.1, frames: {every: 1.0}}

tools:
  - curve:                                   # the stem: an extruding ring at the equator
      name: stem
      around: {apex: [0, 0, 1], distance: 0.4712}   # a quarter of the great circle: the equator
      radius: 0.15
      kernel: constant
      d_normal: 2.0
      d_tangent: 1.0
      activation: {start: 0, duration: 3}
  - curve:                                   # the blade: a meridian arc, 15° to 75° from the apex
      name: blade
      points:
        - {point: [0.0776, 0.0, 0.2898]}
        - {point: [0.1362, 0.0, 0.2673]}
        - {point: [0.1888, 0.0, 0.2331]}
        - {point: [0.2331, 0.0, 0.1888]}
        - {point: [0.2673, 0.0, 0.1362]}
        - {point: [0.2898, 0.0, 0.0776]}
      radius: 0.12
      kernel: smooth
      d_normal: 3.5
      normalize: {factor: 0.6}
      intensity: [0.2, 1, 1, 1, 1, 0.2]       # one value per control point
      activation: {start: 3, duration: 7}

output: {formats: [ply], attributes: [growth, strain], preview: true}
