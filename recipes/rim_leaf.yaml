# Paper figure 2(c), middle: a leaf grown only at its edge. A flat disc gets isotropic growth in a
# band along its boundary (a hot surface on the region within 0.15 of the boundary): the rim gains
# circumference the flat interior cannot accommodate, so the edge ruffles into waves (a saddle-like,
# "lettuce" rim; Klein, Efrati & Sharon 2007). Thinner sheets (lower bending stiffness) make more,
# shorter waves: the several wave frequencies of the leaves in fig. 2(c).
# Test: several waves along the rim (sign changes of z), and more of them when the thickness falls.
# Bending: still hinge (issue 21): no shell variant tried passes the thickness test (shell, test size
# mesh.edge = 0.075: 6/6/3 waves at thickness 0.02/0.01/0.005 and 21/17/0 crossing pairs; with contact,
# d1 = d2 = 1.18: 4/4/5; with contact, time.step = 0.05: 6/4/6, the thin sheet rippling on a large saddle
# whose few z crossings the count sees; even with contact the 0.01 sheet crosses itself in some frame).
# With the vertex-face contact (a vertex no longer slips through a face between its corners) the shell's
# sheets stay clean (0 pairs in every frame at 0.02/0.01/0.005) but the waves go 4/6/3, with
# solver.perturbation 1e-4 or 1e-3 alike: the 0.005 sheet ripples finely on a large saddle, and the
# count of z crossings round the rim sees the saddle.
# With the shell's tan(θ/2) mid-edge normal (docs/model.md, "Bending"), a resolution study (waves as
# the test counts them, then the dominant angular mode of the rim's height; all done, 0 capped, 0
# pairs in every frame): mesh.edge 0.075 (the test size): 4/6/6 waves at thickness 0.02/0.01/0.005
# (modes 4/6/2: the thinnest sheet ripples on a large saddle); edge 0.05: 8/7/7 (modes 8/7/2). The
# count is not converged in the mesh (the thick sheet's doubles from 0.075 to 0.05) and its order
# flips; edge 0.035 (the gallery size): 6/6/12 (modes 6/6/12). So the coarser meshes miss the
# thinnest sheet's state (12 waves, ~0.65 long round the rim; at 0.075 and 0.05 it settles on a
# saddle instead), but even then the 0.02 and 0.01 sheets tie at 6 waves (theory, wavelength ~
# t^1/2, asks ~8.5 at 0.01): the next measurement is 0.025 and more thicknesses between 0.02 and
# 0.005, and until it says what the test should sample at which size this stays on hinge.
# Contact is on: without it the 0.02 sheet's waves pass through each other (63 pairs at the test size).
name: rim_leaf
seed: 1
description: A disc grown only at its edge ruffles into waves (fig. 2c).

mesh: {shape: disc, radius: 1.0, edge: 0.035}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: hinge, pressure: 0.0}
time: {duration: 2.0, step: 0.1, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 3000}   # seeded noise so the flat sheet leaves its unstable flat state; the
                                                       # buckled rim needs up to ~2000 iterations a step to settle (500 ended on the cap)

tools:
  - surface:
      name: rim
      region: {boundary: {within: 0.15}}
      growth: {d1: 1.25, d2: 1.25, angle: 0}

contact: {enabled: true}   # the waves of the thicker sheets would otherwise pass through each other

output: {formats: [ply], attributes: [growth, strain], preview: true}
