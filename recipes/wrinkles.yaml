# Fold wavelength set by the user (paper §2: the desired wavelength of folds, λ1): a strip resting on
# an elastic bed (material.foundation, a Winkler foundation whose stiffness k = D (2π/λ)⁴ makes
# wrinkles of wavelength λ the cheapest; docs/engine.md) grows 2 % along its length between pinned
# ends and wrinkles. Its long edges are held in their plane (y) so the strip cannot buckle sideways
# instead. The wavelength follows `material.foundation.wavelength`: the `shell` bending has the plate's
# own rigidity D in every direction, so the wrinkles come out at the set wavelength 2π (D/k)^¼.
# One growth step, solved with the default solver from the flat compressed strip (perturbed by
# seeded noise).
# Test (tests/test_mechanisms.py): wavelength 0.5 and 1.0 are measured within 8 % of the set ones.
name: wrinkles
seed: 1
description: A growing strip on an elastic bed wrinkles at the wavelength the recipe sets (paper §2).

mesh: {shape: rectangle, width: 4.0, height: 0.2, edge: 0.05}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, foundation: {wavelength: 0.5}}
time: {duration: 1.0, step: 1.0, frames: {count: 1}}
growth: {d1: 1.02, d2: 1.0, angle: 0, frame: [1, 0, 0]}
remesh: {enabled: false}
solver: {max_iterations: 60000, perturbation: 0.01}

constraints:
  - pin: {select: {box: {center: [-2, 0, 0], size: [0.02, 1, 1]}}}     # the ends
  - pin: {select: {box: {center: [2, 0, 0], size: [0.02, 1, 1]}}}
  - plane: {select: {box: {center: [0, 0.1, 0], size: [5, 0.02, 1]}}, normal: [0, 1, 0]}   # long edges keep y
  - plane: {select: {box: {center: [0, -0.1, 0], size: [5, 0.02, 1]}}, normal: [0, 1, 0]}

output: {formats: [ply], attributes: [growth, strain], preview: true}
