# docs/cookbook.md, "A game asset": the bulb as one GLB and two LODs standing on the ground, nothing else.
name: asset
seed: 1
mesh: {shape: icosphere, radius: 1.0, edge: 0.12}
material: {thickness: 0.02, bending: hinge, pressure: 0.01}
time: {duration: 3.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.7, kernel: smooth, growth: {d1: 1.6, d2: 1.6}}
output:
  formats: [glb, ply]
  lod: [0.5, 0.1]         # asset_LOD1 keeps half the faces, asset_LOD2 a tenth
  lod_names: engine       # asset_LOD1, asset_LOD2 and asset.lodgroup.glb with every level (the default)
  final_only: true        # no frames/, no checkpoint left behind
  pivot: base             # standing on z = 0, centred on its base
  meters_per_unit: 0.1    # one recipe unit is 10 cm: the GLB is 20 cm wide
