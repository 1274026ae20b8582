# Issue 22: a brain-like bloom grown from its rim, after Floraform's Celosia (Nervous System): a
# differentially growing shell whose growth is set by the distance from its rim. A flat disc
# (thickness 0.003), held over its middle (the receptacle, r < 0.4, pinned) and standing on a floor
# just under it (a plane collider), grows isotropically in two bands of the distance from its rim,
# 1 - r on a disc: a broad one, 1 + 3 exp((r - 1) / 0.15) per unit time, from the start, that
# buckles the margin into five lobes; and from t = 0.5 a narrow one at the very rim,
# 1 + 2 exp((r - 1) / 0.04), that buckles the grown lobes' edges again (as `kale`'s two bands do).
# The rim gains 4x then 12x its length per unit time where the sheet behind it gains little, so it
# folds on folds. The floor keeps every fold above the receptacle: without it (a free disc, held or
# not) the lobes hang both up and down and, grown on, close under the middle and over it (measured
# at the test size held without the floor: 58 % of the middle covered from below, 22 % from above).
# A disc neither held nor on a floor, thicker (0.005-0.01) with a wider band (0.2-0.3), made a
# saddle of 2-4 lobes; an open tube grown at its top flared out flat into a seven-lobed collar.
# Contact is on; adaptive remeshing keeps the held middle at 0.16 and refines the growing annulus to 0.07 (its growth rate
# ln 4 = 1.4 at the rim is past growth_rate 0.5).
# Measured at the test size (tests/test_ruffles.py: edge 0.12, remesh 0.24 -> 0.12;
# `.venv/bin/python bench/bloom.py --run recipes/celosia.yaml DIR --set mesh.edge=0.12 --set
# remesh.edge=0.24 --set "remesh.adaptive={min_edge: 0.12, growth_rate: 0.5}"`): `done`, 0 capped
# steps, 0 intersecting pairs in both frames, 4242 faces, 6.6x the start's area, the rim 6.9x its
# start at a median 0.68 above the floor, rim bands of 5 and 13 waves (0.44 of the power); 21 059
# then 55 151 iterations. At the recipe's size (the first two frames of
# `bench/bloom.py --run recipes/celosia.yaml outputs/trials/celm` with time.duration 1.5, which are
# this recipe's run): 0 capped steps, 0 intersecting pairs in both frames, 3134 then 11 582 faces,
# 6.1x the area, rim bands of 5 and 14 waves (0.37); 24 955 then 55 317 iterations, 159 + 2564 s of
# solves with the 2 cores loaded 10-20 deep (the test size's second frame: 975 s on 4242 faces).
# Short of issue 22's celosia (>= 150k faces, >= 20x the area, <= 15 min),
# and the crest leans in over the held middle (89 % of it under a fold): not yet a bloom that stays
# open.
name: celosia
seed: 1
description: A disc held at its middle and grown from its rim, in a broad band and then a narrow strong one, folds on folds into a convoluted brain-like crest.

mesh: {shape: disc, radius: 1.0, edge: 0.08}
material: {young: 1.0, poisson: 0.3, thickness: 0.003, bending: shell, pressure: 0.0}
time: {duration: 1.0, step: 0.1, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 30000}
remesh: {edge: 0.16, adaptive: {min_edge: 0.07, growth_rate: 0.5}}

tools:
  - surface:
      name: crest
      region: {all: true}
      field:
        d1: "1 + 3 * exp((r - 1) / 0.15)"
        d2: "1 + 3 * exp((r - 1) / 0.15)"
  - surface:
      name: margin
      region: {all: true}
      time_offset: 0.5
      field:
        d1: "1 + 2 * exp((r - 1) / 0.04)"
        d2: "1 + 2 * exp((r - 1) / 0.04)"

constraints:
  - pin: {select: {sphere: {center: [0, 0, 0], radius: 0.4}}}

colliders:
  - plane: {point: [0, 0, -0.01], normal: [0, 0, 1]}

contact: {enabled: true}

output: {formats: [ply], attributes: [growth, strain], preview: true}
