# A procedural field (docs/recipes.md, "field"): a flat disc painted, by expressions instead of an
# image, with eight radial stripes of isotropic expansion that fade in towards the rim and are
# roughened by seeded noise. A growth front sweeps outwards: a vertex starts growing at
# t0 = 0.5 * r (its distance to the disc's axis) and grows for 1.5 time units. The stripes gain
# length that the strips between them do not, so the rim ruffles into eight lobes.
# The expressions see material coordinates (those of the initial disc), so the stripes stay painted
# on the same material as the disc deforms and is remeshed; a new seed gives other noise.
# Test (tests/test_expr.py): the run is deterministic per seed and the rim leaves the plane.
name: procedural_stripes
seed: 3
description: A disc painted with expression-defined radial stripes ruffles into eight lobes.

mesh: {shape: disc, radius: 1.0, edge: 0.07}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: shell, pressure: 0.0}
time: {duration: 1.5, step: 0.1, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 3000}   # seeded noise so the flat sheet leaves its unstable
                                  # flat state; the lobes settle slowly (500 ended 11 of 15 steps on the cap)

tools:
  - surface:
      name: stripes
      region: {all: true}
      field:
        # 1 (none) between the stripes, up to 1.3 per unit time on them near the rim
        d1: "1 + 0.3 * smoothstep(0.2, 0.8, 0.5 + 0.5 * cos(8 * theta)) * smoothstep(0.2, 0.9, r) * (1 + 0.25 * noise(3 * x, 3 * y, 0))"
        d2: "1 + 0.3 * smoothstep(0.2, 0.8, 0.5 + 0.5 * cos(8 * theta)) * smoothstep(0.2, 0.9, r) * (1 + 0.25 * noise(3 * x, 3 * y, 0))"
        time_offset: "0.5 * r"     # an outward growth front...
        pace: "1 / 1.5"            # ...each vertex grows for 1.5 time units

output: {formats: [ply], attributes: [growth, strain], preview: true}
