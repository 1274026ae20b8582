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
# Bending: the default shell at thickness 0.0144 and pressure 0.00144, 1.44x the hinge's 0.01 / 0.001:
# the shell of 1.44 t has the hinge's cylindrical stiffness (1.44³ ≈ 3, the hinge's excess), and the
# pressure keeps its ratio to the membrane stiffness Y t. On the shell's earlier mid-edge normal, whose
# crease cost saturated as a fold closed, the full-size neck folded through itself in its last two
# frames (66-71 intersecting pairs) or, with contact or a thicker sheet, stalled; with the tan(θ/2)
# normal (docs/model.md, "Bending") the test size (mesh.edge 0.08, duration 4) ends done with 0
# capped, 0 cut, 0 pairs in every frame, for twist 25, -25 and 0: handedness 0.0395, -0.0399, 0.0038.
material: {young: 1.0, poisson: 0.3, thickness: 0.0144, pressure: 0.00144}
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
