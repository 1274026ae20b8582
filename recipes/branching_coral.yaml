# Paper figure 2(g): a coral grown by random apex splitting. One hot spot at the top of a lightly
# pressurised sphere grows a stalk; every tip that has grown for 1 time unit splits, into two
# (weight 3) or three (weight 1) children placed `spread` away around it at a random phase drawn
# from the tip's own random stream, and the membrane and bending mechanics push the young branches
# apart. The depth budget ends the branching: splits that would make a fourth generation are
# pruned (and recorded as such). `growcli run recipes/branching_coral.yaml --explain` prints which
# tip split when, into what; `--seed N` grows another coral of the same family.
name: branching_coral
seed: 3
description: Random apex splitting grows a coral from a sphere (fig. 2g).

mesh: {shape: icosphere, radius: 1.0, edge: 0.08}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, bending: hinge, pressure: 0.01}
time: {duration: 5.0, step: 0.1, frames: {every: 0.5}}

tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}
      radius: 0.3
      kernel: smooth
      growth: {d1: 3.0, d2: 3.0, angle: 0}

rules:
  limits: {max_depth: 3, max_tools: 16, on_limit: prune}
  productions:
    - {match: tip, age: {min: 1.0}, weight: 3, split: {into: 2, spread: 0.3}}
    - {match: tip, age: {min: 1.0}, weight: 1, split: {into: 3, spread: 0.3}}

output: {formats: [ply, glb], attributes: [growth, strain], preview: true}
