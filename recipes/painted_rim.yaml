# Sparse painting (paper §4.3, issue 4): growth painted at nine points and spread by Laplace
# interpolation. A flat disc is painted with no growth at its centre and, at eight points on its
# rim, growth along the rim only (d1 = 1.35 circumferential, d2 = 1 radial; angle = azimuth + 90°
# from the painted frame, +x on a flat sheet). Interpolation spreads the tensors' frames from their
# coefficients and d1, d2 separately, so between two strokes the growth stays as anisotropic as at
# them (averaging the coefficients would fade it to 1.30 x 1.05 half-way); the rim gains length, the
# radius does not, and the edge ruffles into waves, like fig. 2(c)'s leaves.
# Test (tests/test_painting.py): the rim lengthens while the radius stays, and the disc leaves the plane.
name: painted_rim
seed: 1
description: Growth painted at nine points and spread by Laplace interpolation ruffles a disc's rim.

mesh: {shape: disc, radius: 1.0, edge: 0.035}
material: {young: 1.0, poisson: 0.3, thickness: 0.01, pressure: 0.0}
time: {duration: 2.0, step: 0.1, frames: {every: 0.5}}
solver: {perturbation: 1.0e-4, max_iterations: 3000}   # seeded noise so the flat sheet leaves its unstable
                                  # flat state; the ruffling rim settles slowly (500 ended every step on the cap)
contact: {enabled: true}          # the ruffles' waves fold against each other: without it, 15 pairs cross

tools:
  - surface:
      name: strokes
      region: {boundary: {within: 0.2}}   # the strokes' growth acts on a band along the rim
      interpolate:
        points:
          - {at: {point: [0, 0, 0]}, d1: 1.0, d2: 1.0}
          - {at: {point: [1, 0, 0]}, d1: 1.35, d2: 1.0, angle: 90}
          - {at: {point: [0.7071, 0.7071, 0]}, d1: 1.35, d2: 1.0, angle: 135}
          - {at: {point: [0, 1, 0]}, d1: 1.35, d2: 1.0, angle: 180}
          - {at: {point: [-0.7071, 0.7071, 0]}, d1: 1.35, d2: 1.0, angle: 225}
          - {at: {point: [-1, 0, 0]}, d1: 1.35, d2: 1.0, angle: 270}
          - {at: {point: [-0.7071, -0.7071, 0]}, d1: 1.35, d2: 1.0, angle: 315}
          - {at: {point: [0, -1, 0]}, d1: 1.35, d2: 1.0, angle: 0}
          - {at: {point: [0.7071, -0.7071, 0]}, d1: 1.35, d2: 1.0, angle: 45}

output: {formats: [ply], attributes: [growth, strain], preview: true}
