# a weight on a sheet that nothing holds (no pin, no collider): it would fall for ever.
# expect: 6:29 material.gravity | nothing holds the body against its weight
name: t
mesh: {shape: disc, radius: 1.0, edge: 0.3}
time: {duration: 1.0, step: 0.1}
material: {thickness: 0.01, gravity: {weight: 1.0e-4}}
constraints:
  - plane: {select: {vertex: 0}, normal: [1, 0, 0]}   # across x only: the weight pulls along -z
