# Paper figure 2(c), middle: a leaf grown only at its edge. A flat disc gets isotropic growth in a
# band along its boundary (a hot surface on the region within 0.15 of the boundary): the rim gains
# circumference the flat interior cannot accommodate, so the edge ruffles into waves (a saddle-like,
# "lettuce" rim; Klein, Efrati & Sharon 2007). Thinner sheets (lower bending stiffness) make more,
# shorter waves: the several wave frequencies of the leaves in fig. 2(c).
# Test: several waves along the rim (sign changes of z), and more of them when the thickness falls
# (0.04 -> 0.02 -> 0.01).
# Bending: the default shell (issue 21). Before its tan(θ/2) mid-edge normal (docs/model.md,
# "Bending") no shell variant passed the thickness test at 0.02/0.01/0.005 (6/6/3 or 4/6/3 waves, test size).
# With it, a resolution study (waves as the test counts them, then the dominant angular mode of the
# rim's height; all done, 0 capped, 0 pairs in every frame): mesh.edge 0.075 (the test size): 4/6/6
# waves at thickness 0.02/0.01/0.005 (modes 4/6/2: the thinnest sheet ripples on a large saddle);
# edge 0.05: 8/7/7 (modes 8/7/2); edge 0.035 (the gallery size): 6/6/12 (modes 6/6/12). So a coarse
# mesh misses the 0.005 sheet's state (12 waves, ~0.65 long round the rim: it settles on a saddle
# instead). The test samples thicknesses a factor 2 apart from 0.04 to the recipe's 0.01, whose
# waves (wavelength ~ t^1/2: 1.4x more waves per halving) the test mesh holds: at edge 0.075,
# 3/4/6 waves at 0.04/0.02/0.01 (rim 1.65/1.58/1.57 x the disc's circumference, done, 0 capped,
# 0 pairs in every frame).
# Contact is on: without it the 0.02 sheet's waves pass through each other (63 pairs at the test size).
# Uniform, not adaptive (docs/recipes.md, remesh.adaptive, with the measurements): the wave count
# depends on the mesh the leaf grows on (7/6/12/9 waves at uniform 0.05/0.035/0.025/0.02), and every
# adaptive mesh tried grows other, deeper waves; on a held grown state a sizing field keeps the
# waves within 10 % on 1.9-2.8x fewer vertices than the uniform 0.03 that resolves it, not 3x.
name: rim_leaf
seed: 1
description: A disc grown only at its edge ruffles into waves (fig. 2c).

mesh: {shape: disc, radius: 1.0, edge: 0.035}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, bending: shell, pressure: 0.0}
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
