# Paper figure 2(c), left: a pumpkin. Rigid lines -- eight thin meridian sectors, painted on the
# sphere with `repeat` -- neither grow nor stretch easily (rigid, 20x stiffer), while the whole
# sphere grows uniformly. The meridians keep their length, the surface between them gains area, and
# the inner pressure pushes each gore out into a lobe between two ribs.
# Test: the radius sampled around the equator has as many maxima (lobes) as painted lines.
name: pumpkin
seed: 1
description: Rigid meridian lines on a uniformly growing sphere make a lobed pumpkin (fig. 2c).

mesh: {shape: icosphere, radius: 1.0, edge: 0.06}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: shell, pressure: 0.02}
time: {duration: 2.0, step: 0.1, frames: {every: 0.5}}

growth: {uniform: 1.25}            # everywhere, except where a rigid tool cancels it

tools:
  - surface:
      name: ribs
      region: {sector: {axis: [0, 0, 1], center: 0, width: 7, repeat: 8}}   # 8 meridian lines
      rigid: true
      stiffness: 20

output: {formats: [ply], attributes: [growth, strain], preview: true}
