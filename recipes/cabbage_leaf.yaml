# Paper figure 2(f): a cabbage (savoy) leaf grown from an expansion texture shipped with the recipe.
# A flat, very thin disc is painted, through a planar projection of recipes/textures/cabbage_leaf.png,
# with isotropic expansion: a rim term, none inside r = 0.4, rising steeply (exponentially, length
# 0.045) to its most at the rim and cut by ten radial veins that grow much less, plus blisters
# (smoothed noise, clipped at 0) all over the lamina between the veins. The rim gains far more length
# than the interior can take, in a band only ~0.1 wide, so it ruffles into many short waves that fold
# over (a thick sheet makes fewer, longer ones), and the blisters crinkle the lamina (the veins are
# painted but do not stand out at this mesh size).
# The texture is a 128 x 128 8-bit grey image, generated with numpy + scipy + OpenImageIO:
#   texel centre (u, v) in [-1, 1]^2 (v up, row 0 at the top), r = min(|(u, v)|, 1), theta = atan2(v, u)
#   rim   = exp((r - 1) / 0.045) where r > 0.4, else 0
#   vein  = exp(-(r * dtheta / 0.035)^2), dtheta = theta minus the nearest multiple of 36 degrees
#   blist = max(b / std(b), 0) / 2.5, b = scipy.ndimage.gaussian_filter(
#             numpy.random.default_rng(3).standard_normal((128, 128)), 3, mode="wrap")
#   value = rim * (1 - 0.85 vein) + 0.3 * blist * (1 - vein) * (r < 0.97), clipped to [0, 1], to 8 bits
# Equilibrium. Each solve runs to its stop rule (no step on the cap). What makes them long is not
# creep into finer folds nor a drift: traced per iteration, the force falls steadily to its
# tolerance (first step 7043 iterations, later ones 2000-3400) while the leaf still moves, all over
# and mostly out of its plane (its cup and the waves' depth; a 0.2 degree turn of it rigid), still
# 1/3 of an edge after 100 iterations. Those bending-only motions are ~(t/L)^2 = 4e-6 softer than
# the membrane stiffness the solver's preconditioner assumes, so the count per step hardly depends
# on the growth per step (2000-3500 at steps of 0.05, 0.1, 0.25 or 0.5) or the mesh edge (the same
# at 0.08); the first step, which leaves the flat state, is the slowest, and slower the smaller it
# is (15 865 at 0.05, 7333 at 0.1, ~5000 at 0.25). So the leaf grows in the fewest steps the frames
# allow, one per frame (0.5): rim growth up to 26 % a step, 14 834 iterations in all (the old 20
# capped steps of 0.1 stopped at 10 000 and took 1.7x the CPU), every frame free of
# self-intersections. The force tolerance (1e-6 Y t h = 6e-11) is ~0.3 % of the force a fold of
# wavelength 0.2 holds at this thickness, so the stop rule is neither too strict nor scaled wrong,
# and stays.
# Solved with `lbfgs_newton` (docs/engine.md "The Newton initial Hessian"): at gallery size 35.2 CPU-s
# against `lbfgs`'s 50.7 in the same window (1.44x), 2074 iterations against 18 945, `done`, 0 pairs,
# 6621 vertices (lbfgs 6624); the test's two leaves pass on it.
# Test (tests/test_gallery.py): the rim grows ~2.3x; at least 9 rim waves (sign changes of the height
# above a fitted quadric, along the rim) at the recipe's thickness, more than at 10x the thickness.
name: cabbage_leaf
seed: 1
description: A thin disc painted with an expansion texture rising steeply to the rim crinkles like a cabbage leaf (fig. 2f).

mesh: {shape: disc, radius: 1.0, edge: 0.03}
material: {young: 1.0, poisson: 0.3, thickness: 0.002, bending: shell, pressure: 0.0}
time: {duration: 2.0, step: 0.5, frames: {every: 0.5}}
# seeded noise so the flat sheet leaves its unstable flat state; the cap is well above the most a
# step needs (7043, the first, from flat), so every solve ends at equilibrium
solver: {method: lbfgs_newton, perturbation: 1.0e-4, max_iterations: 20000}   # Newton: 1.4x less CPU at gallery size

tools:
  - surface:
      name: leaf
      region: {all: true}
      texture:
        file: textures/cabbage_leaf.png
        projection: planar          # along +z: s along x, t along y
        size: 2.0                   # one tile covers the disc's bounding square
        offset: [-1.0, -1.0]
        wrap: clamp
        channels:                   # grey: isotropic expansion, 1 (none) to 1.6 per unit time
          d1: {channel: r, range: [1.0, 1.6]}
          d2: {channel: r, range: [1.0, 1.6]}

output: {formats: [ply], attributes: [growth, strain], preview: true}
