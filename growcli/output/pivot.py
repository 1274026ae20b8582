"""Where a written mesh has its origin (``output.pivot``); the simulation keeps its own frame.

- ``origin``: as simulated (a primitive's centre, a mesh file's origin);
- ``base``: the lowest point at ``z = 0``, ``x, y`` at the centre of the base: the bounding box, in
  ``x, y``, of the vertices within :data:`BASE_BAND` of the height above the lowest one (what a
  plant stands on in a game engine or a layout tool);
- ``centroid``: the mean of the vertices at the origin.

Each written mesh (final, LOD, frame) is moved by the offset of the mesh it is written from, so a
frame sequence keeps its base (or centroid) at the origin as the shape grows; LODs share the final
mesh's offset, so they sit exactly where it does.
"""

from __future__ import annotations

import numpy as np

__all__ = ["BASE_BAND", "PIVOTS", "pivot_offset"]

PIVOTS = ("base", "centroid", "origin")
#: Share of the height above the lowest vertex that counts as the base.
BASE_BAND = 0.02


def pivot_offset(V: np.ndarray, pivot: str) -> np.ndarray:
    """The translation that puts ``V``'s pivot at the origin.

    Parameters
    ----------
    V : (n, 3) float64
        Positions in the recipe frame (Z up).
    pivot : str
        One of :data:`PIVOTS`.

    Returns
    -------
    (3,) float64
        Add it to every position.
    """
    V = np.asarray(V, dtype=np.float64)
    if pivot == "origin":
        return np.zeros(3)
    if pivot == "centroid":
        return -V.mean(axis=0)
    if pivot != "base":
        raise ValueError(f"unknown pivot {pivot!r} (expected one of {', '.join(PIVOTS)})")
    z0, z1 = float(V[:, 2].min()), float(V[:, 2].max())
    band = V[V[:, 2] <= z0 + BASE_BAND * (z1 - z0)]
    centre = 0.5 * (band[:, :2].min(axis=0) + band[:, :2].max(axis=0))
    return -np.array([centre[0], centre[1], z0])
