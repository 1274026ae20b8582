"""Apex tracking: a spot that stays on the tip of the branch it grows (docs/rules.md, "Apexes").

A spot is anchored at a material point. A symmetric spot on a symmetric tip keeps that point on
the tip, but a branch among others, a bent stalk or a child placed beside its parent's apex grows
lopsided, and its material anchor slides down one flank: the growth zone then widens the flank
instead of lengthening the branch, which ends as a stub. A ``track: true`` spot is re-anchored
before every step to the tip itself: the vertex within half its radius of the anchor that stands
furthest along the local heading, the area-weighted mean normal of the surface within a quarter of
its radius (the branch axis at a tip; small enough that two children of a split, which share their
parent's dome at first, keep apart instead of both climbing to its top). Only vertices facing that heading qualify, so a fold of another sheet
that comes within the radius cannot capture the spot. The tip it lands on is a vertex of the
current (remeshed) mesh, so the remesher cannot leave it behind.
"""

from __future__ import annotations

import numpy as np

__all__ = ["tip_heading", "tip_vertex"]


def tip_heading(V: np.ndarray, VN: np.ndarray, area: np.ndarray, P: np.ndarray, radius: float) -> np.ndarray:
    """``(3,)`` unit mean normal of the vertices within ``radius`` of ``P`` (area-weighted).

    Parameters
    ----------
    V, VN : (n, 3) float64
        Positions and unit vertex normals.
    area : (n,) float64
        Vertex areas.
    P : (3,) float64
    radius : float
    """
    near = np.linalg.norm(V - P, axis=1) <= radius
    if not near.any():
        near = np.zeros(len(V), dtype=bool)
        near[int(np.argmin(np.linalg.norm(V - P, axis=1)))] = True
    h = (area[near, None] * VN[near]).sum(axis=0)
    norm = np.linalg.norm(h)
    return h / norm if norm > 0 else VN[near][0]


def tip_vertex(V: np.ndarray, VN: np.ndarray, area: np.ndarray, P: np.ndarray, radius: float,
               exclude: np.ndarray | None = None) -> int:
    """The vertex a tracked spot at ``P`` moves to: within ``radius / 2`` of ``P``, facing the
    heading (:func:`tip_heading`), furthest along it.

    Parameters
    ----------
    V, VN : (n, 3) float64
    area : (n,) float64
    P : (3,) float64
    radius : float
        The spot's radius.
    exclude : (n,) bool or None
        Vertices that cannot hold the spot (another component, such as a leaf blade).
    """
    ok = np.ones(len(V), dtype=bool) if exclude is None else ~exclude
    Vs, VNs = V[ok], VN[ok]
    ids = np.flatnonzero(ok)
    # the heading from a quarter of the radius: siblings that share a dome keep their own flanks
    h = tip_heading(Vs, VNs, area[ok], P, 0.25 * radius)
    cand = (np.linalg.norm(Vs - P, axis=1) <= 0.5 * radius) & (VNs @ h > 0.0)
    if not cand.any():
        return int(ids[np.argmin(np.linalg.norm(Vs - P, axis=1))])
    j = np.flatnonzero(cand)
    return int(ids[j[np.argmax((Vs[j] - P) @ h)]])
