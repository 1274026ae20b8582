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

Tropism (a spot's ``tropism``, as L-Py's tropism and Sapling's ``attraction``): the vertex chosen is
the one furthest along the heading plus a bias (:func:`tropism_bias`), ``strength · decay^order``
times the tropism's direction plus ``wander`` times the tip's own random direction. So the anchor
sits on the side of the tip dome that faces the bias, the zone grows that side more, and the branch
turns towards it as it grows (a bias of 1 looks 45° off the heading for the tip vertex). A tip near
another feels less of it (:func:`tropism_ramp`): the children of a split share their parent's dome,
and a full bias would make them all climb to its top and merge; so they first grow apart, and turn
only once they are a few radii apart (:data:`RAMP`), which they then stay (parallel upward branches). The wander
direction is fixed per tip, drawn from the run's seed and the tip's lineage (a stream of its own:
the rules' streams are not touched), so it needs no state and a resumed run draws it again alike.
"""

from __future__ import annotations

import numpy as np

from ..streams import stream

__all__ = ["tip_heading", "tip_vertex", "tropism_bias", "tropism_ramp", "wander_direction"]

#: Distances to the nearest other tip, in spot radii, over which a tip's tropism rises from 0 to
#: its full value: siblings that lean together closer than this pinch their fork shut.
RAMP = (1.5, 3.0)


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


def wander_direction(seed: int, lineage: tuple[int, ...]) -> np.ndarray:
    """``(3,)`` a tip's own random unit direction: uniform on the sphere, from the run's ``wander``
    stream of the tip's lineage (growcli/streams.py)."""
    rng = stream(seed, "wander", *lineage)
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def tropism_bias(direction, strength: float, decay: float, wander: float, order: int, seed: int,
                 lineage: tuple[int, ...]) -> np.ndarray:
    """``(3,)`` the bias a tracked tip adds to its heading: ``strength · decay^order`` times the unit
    ``direction`` plus ``wander`` times :func:`wander_direction`.

    Parameters
    ----------
    direction : (3,) float
        Towards what the tip turns (``[0, 0, 1]``: up, gravitropism; a light: phototropism).
    strength, decay, wander : float
        The bias at order 0, its factor per branch order, the random part's size.
    order : int
        The tip's branch order (splits since its recipe spot).
    seed : int
    lineage : tuple of int
    """
    d = np.asarray(direction, dtype=np.float64)
    out = strength * decay ** order * d / np.linalg.norm(d)
    if wander:
        out = out + wander * wander_direction(seed, lineage)
    return out


def tropism_ramp(P: np.ndarray, others: np.ndarray, radius: float) -> float:
    """The share of its tropism a tip at ``P`` feels: 0 within :data:`RAMP` ``[0]`` spot radii of
    the nearest other tip, rising linearly to 1 at ``RAMP[1]`` radii (1 with no other tip).

    Parameters
    ----------
    P : (3,) float64
    others : (k, 3) float64
        The other tracked tips' anchors.
    radius : float
    """
    if not len(others):
        return 1.0
    d = float(np.linalg.norm(np.asarray(others) - np.asarray(P), axis=1).min())
    return float(np.clip((d / radius - RAMP[0]) / (RAMP[1] - RAMP[0]), 0.0, 1.0))


def tip_vertex(V: np.ndarray, VN: np.ndarray, area: np.ndarray, P: np.ndarray, radius: float,
               exclude: np.ndarray | None = None, bias: np.ndarray | None = None) -> int:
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
    bias : (3,) float64 or None
        Added to the heading to rank the candidates (:func:`tropism_bias`); which vertices are
        candidates (those facing the heading) does not change.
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
    rank = h if bias is None else h + bias
    return int(ids[j[np.argmax((Vs[j] - P) @ rank)]])
