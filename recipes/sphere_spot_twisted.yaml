# Paper figure 2(a), third shape: a hot spot with a twisted frame. The spot grows mostly along d1
# (d1 = 2.2, d2 = 1.25), its frame a fixed world direction (`frame: [1, 0, 0]`, projected into each
# tangent plane) that turns by `twist` = 25 degrees per unit time about the normal. Growth along one
# direction elongates the knob the spot raises; as the frame turns, each new layer is elongated a
# little further round, so the knob comes out wound, its neck folded along a helix.
# (A spot in the default radial frame cannot do this: its growth is symmetric about the anchor, and a
# symmetric metric, even sheared by a twist, is that of a surface of revolution: docs/gallery.md.)
# Test: the handedness mean(n_phi n_z) over the knob flips sign with the twist, and the untwisted
# spot's is far smaller (tests/test_gallery.py).
name: sphere_spot_twisted
seed: 1
description: Anisotropic hot spot whose frame turns as it grows winds a knob into a twist (fig. 2a).

mesh: {shape: icosphere, radius: 1.0, edge: 0.06}
# Stays on the hinge bending for now: on the default shell (thickness 0.014, pressure 0.0014, the hinge's
# cylindrical stiffness) the test-size knob winds the right way, but the full-size run's neck folds through
# itself in its last two frames (1, then 66-71 intersecting pairs; with contact on, 58), where this one ends
# done with none. With the vertex-face contact (and a step that crosses folds cut and retried): at 0.014
# frame 5 still has 1 pair and 3 stalled steps; at thickness 0.016, pressure 0.0016 every frame has 0 pairs
# but frame 6 has a stalled step (done_with_warnings, 25 min wall on the loaded machine), and so does the
# test size (twist 25: handedness 0.028, one stalled step in frame 4; min angles ~28 deg, not slivers).
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: hinge, pressure: 0.001}
time: {duration: 6.0, step: 0.1, frames: {every: 1.0}}

tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}
      radius: 0.45
      kernel: smooth
      growth: {d1: 2.2, d2: 1.25, angle: 0}
      frame: [1, 0, 0]     # d1 starts along +x (projected), not along the meridians
      twist: 25            # degrees per unit time: 150 degrees over the run

output: {formats: [ply], attributes: [growth, strain], preview: true}
