"""Per-vertex values painted on a hot surface: image textures, Laplace-interpolated points and
procedural expressions (docs/recipes.md, "surface")."""
