"""Leaf blades: thin flat sheets that rules spawn on a stem and that stay attached (docs/rules.md).

A hot curve on a tube grows a fin whose two walls stay about the band's width apart (a thick, fleshy
flap); a leaf is a lamina, much thinner than it is long and wide. A ``leaf`` production therefore
adds a **blade**: a separate open sheet of the mesh, a lanceolate outline (optionally on a narrow
petiole) triangulated at the remesh edge, whose base row is welded to the stem a hair off its
surface. The blade grows isotropically for its ``duration`` (its own growth, nothing else acts on
it; its base row does not grow, so the stalk stays narrow where it meets the stem), so it keeps its
outline while it enlarges; contact keeps it from passing through the stem or other blades.

Attachment. The blade's base row is marked by the ``tied`` field. Before each step :func:`follow`
moves that row so it sits at its stem anchor (a surface point that remeshing carries), then
:func:`seat` puts each base vertex the gap off its closest stem surface point (every blade's base
row in one query: one k-d tree of the stem per step). Inside the solve each base vertex is **tied**
to its nearest stem vertex (:func:`weld_links`, a tie energy, :mod:`growcli.mechanics.ties`): it keeps
its offset from that vertex, so a stem that swells or moves during the solve (a fork's new tips
doming under fresh blades) carries the base with it instead of passing through a base held in place.
Self-contact leaves the tied pairs alone (the weld).
Blade vertices carry ``leaf_id`` (1, 2, … per blade; 0 on the stem): remeshing keeps it exact inside
a blade, which is its own connected component.

Functions here are pure (arrays in, arrays out) except :func:`attach_blade`, which grows a
:class:`growcli.surface.Surface` in place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import growth
from ..fields import EDGE_SCALE, FRAME_DIR, LEAF, LEAF_ALONG, LEAF_MARGIN, THICKNESS, TIED
from ..mesh import build_topology, edge_lengths, rest_triangle_areas, vertex_normals
from .base import GrowthContext, SetupContext, ToolKind, point_frame

__all__ = ["LEAF", "LeafKind", "LiveLeaf", "blade_mesh", "blade_frame", "attach_blade", "follow", "seat", "weld_links",
           "blade_extents", "budget_edge", "margin_and_outline", "margin_refine", "margin_weight", "outline_profile",
           "rib_stiffness", "spawn", "step_share"]

_TIP_WIDTH = 0.15  # tip half-width as a fraction of the widest: a pointed blade without slivers
_BASE_WIDTH = 0.45  # base half-width fraction of a blade without a petiole
_PETIOLE_WIDTH = 0.12  # a petiole's half-width fraction: a stalk, narrow where it meets the stem
_MARGIN_POWER = 30.0  # margin growth weight v**30: a narrow band at the margin (a wide one cups the whole blade)
_TAPER = 2.5  # margin growth full from s = 0.13 to 0.87 (a sin(π s) taper peaks the excess mid-blade: taller waves)
_RIB_WIDTH = 0.5  # the midrib's half-width as a fraction of the blade's (a wide rib also resists twisting)
_MARGIN_FINE = 0.3  # a budgeted blade's remesh edge at its margin, over its lamina's: the band spans a few edges
_FINE_POWER = 8.0  # how the edge shrinks towards the margin, 1 − (1 − fine) v**8 (fine only in the outer fifth)
_OBOVATE_POWER = math.log(0.5) / math.log(0.7)  # an obovate outline is widest at s = 0.7
_BUDGET_TARGET = 1.15  # a budgeted blade's remesh target over its mesh edge: 4/3 of it passes √2


def margin_weight(v: np.ndarray, s: np.ndarray | None = None) -> np.ndarray:
    """``(n,)`` the share of a blade's ``margin`` growth at across-coordinate ``v`` (``leaf_margin``)
    and along-coordinate ``s`` (``leaf_along``, 0 at the base, 1 at the tip; None: no taper):
    ``v³⁰ min(1, 2.5 sin(π s))``, 1 on the margin along its middle three quarters, 0.04 at nine
    tenths of the way out from the midrib, ~0 inside, 0 at the tip and the base. The margin grows longer than the lamina inside it, which it
    stays joined to: it buckles out of the plane into short waves (a ruffle). A wide band (``v³``,
    tried) bent the whole blade into one saddle, ``v⁸`` flapped whole halves (thickness/length 0.2 on
    a lone 300-triangle blade, 0.08 at ``v¹⁴``; ``v³⁰`` once the margin is meshed finer,
    :func:`margin_refine`); and the narrow tip, whose few vertices all sit at
    ``v ≈ 1``, outgrew the lamina as a whole and curled unless the band tapers to it (0.20 without
    the ``sin(π s)``, 0.09 with it, bench/lone_blade.py); flat-topped, the same excess is spread
    along the margin instead of peaking mid-blade, in lower waves (0.063 against 0.074, docs/rules.md)."""
    w = np.clip(v, 0.0, 1.0) ** _MARGIN_POWER
    return w if s is None else w * np.minimum(1.0, _TAPER * np.sin(np.pi * np.clip(s, 0.0, 1.0)))


def margin_refine(v: np.ndarray, margin: float) -> np.ndarray:
    """``(n,)`` a budgeted blade's remesh edge multiplier at across-coordinate ``v``: 1 inside,
    ``_MARGIN_FINE`` on the margin (``1 − (1 − fine) v⁸``) of a blade whose margin grows
    (``margin > 1``), 1 everywhere on one whose margin does not (a petal). The margin's growth band
    is a few per cent of the half-width: on the lamina's edge it is one edge wide, and a ruffle
    cannot be shorter than a few edges, so the waves were the mesh's, not the band's
    (bench/lone_blade.py, docs/rules.md). Without a band there is nothing to resolve, and a finer
    margin only puts more of the blade outside self-contact's ``rings`` within its distance: a
    curling petal then repels itself (its solves crawled)."""
    v = np.clip(np.asarray(v, dtype=np.float64), 0.0, 1.0)
    if margin <= 1.0:
        return np.ones_like(v)
    return 1.0 - (1.0 - _MARGIN_FINE) * v ** _FINE_POWER


def rib_stiffness(v: np.ndarray, rib: float) -> np.ndarray:
    """``(n,)`` Young's modulus multiplier ``1 + (rib − 1) exp(−(v / 0.5)²)``: ``rib`` on the midrib,
    1 across the lamina (a rib that stiff and wide keeps the blade from cupping or twisting as its
    margin ruffles)."""
    return 1.0 + (rib - 1.0) * np.exp(-(np.asarray(v) / _RIB_WIDTH) ** 2)


def blade_mesh(length: float, width: float, edge: float, droop: float = 0.0,
               petiole: float = 0.0, across: bool = False, along: bool = False,
               outline: str = "lanceolate") -> tuple[np.ndarray, ...]:
    """A flat lanceolate blade in ``z = 0``: base at ``x = 0``, tip at ``x = petiole + length``.

    Rows across ``x`` about ``edge`` apart, each cut into segments of at most ``edge`` (so the
    narrow ends have few vertices and no slivers), neighbouring rows zipped into triangles. The
    blade's half-width follows ``w(s) = width/2 · (b(s) + (1 − b(s)) sin(π s)^0.7)``,
    ``s = (x − petiole) / length``, ``b`` running from the base fraction to the tip fraction: widest
    a little below the middle, narrowing to a blunt point and to a short base. With a ``petiole``
    the base fraction is the petiole's and a stalk that narrow, ``petiole`` long, joins it to the stem.

    Parameters
    ----------
    length, width : float
        The blade's extent along ``x`` (petiole excluded) and its widest extent along ``y``.
    edge : float
        Target edge length.
    droop : float
        Degrees the midline turns from base to tip, towards ``−z`` (a blade arching over): the
        strip is bent round a circle of curvature ``radians(droop) / (petiole + length)``, lengths kept.
    petiole : float
        Length of the stalk (0: the blade's short base sits on the stem itself).
    outline : {"lanceolate", "obovate"}
        ``obovate`` (a petal): ``sin(π s)`` becomes ``sin(π s^1.94)^0.5``, widest at ``s = 0.7``
        and rounded at the tip, from a narrow claw (:func:`outline_profile`).
    across : bool
        Also return ``v``.
    along : bool
        Also return ``s`` (after ``v`` when both).

    Returns
    -------
    V : (n, 3) float64
    F : (m, 3) int64, counter-clockwise seen from ``+z``
    base : (k,) int64
        The vertices of the base row (``x = 0``), to tie to the stem.
    v : (n,) float64, with ``across`` only
        ``|y| / w(s)``: 0 on the midrib, 1 on the margin; 0 on the petiole (it is no lamina).
    s : (n,) float64, with ``along`` only
        ``(x − petiole) / length`` clipped to ``[0, 1]``: 0 on the petiole, 1 at the tip.
    """
    total = petiole + length
    nx = max(3, math.ceil(total / edge))
    x = np.linspace(0.0, total, nx + 1)
    s = np.clip((x - petiole) / length, 0.0, 1.0)
    half = 0.5 * width * outline_profile(s, petiole > 0, outline)
    rows, pts, vs, ss, start = [], [], [], [], 0
    for xi, hi, si in zip(x, half, s):
        m = max(1, math.ceil(2.0 * hi / edge))
        y = np.linspace(-hi, hi, m + 1)
        pts.append(np.stack([np.full(m + 1, xi), y, np.zeros(m + 1)], axis=1))
        vs.append(np.abs(y) / hi if si > 0 else np.zeros(m + 1))
        ss.append(np.full(m + 1, si))
        rows.append(np.arange(start, start + m + 1))
        start += m + 1
    V = np.vstack(pts)
    tris = []
    for A, B in zip(rows[:-1], rows[1:]):
        # zip two rows: always advance along the row whose next vertex comes first across the blade
        ya, yb = V[A, 1], V[B, 1]
        i = j = 0
        while i < len(A) - 1 or j < len(B) - 1:
            if j == len(B) - 1 or (i < len(A) - 1 and ya[i] + ya[i + 1] < yb[j] + yb[j + 1]):
                tris.append((A[i], B[j], A[i + 1]))
                i += 1
            else:
                tris.append((A[i], B[j], B[j + 1]))
                j += 1
    F = np.array(tris, dtype=np.int64)
    if droop:
        k = math.radians(droop) / total
        X, Y = V[:, 0], V[:, 1]
        V = np.stack([np.sin(k * X) / k, Y, -(1.0 - np.cos(k * X)) / k], axis=1)
    out = (V, F, rows[0].astype(np.int64))
    return out + ((np.concatenate(vs),) if across else ()) + ((np.concatenate(ss),) if along else ())


def outline_profile(s: np.ndarray, petiole: bool, outline: str = "lanceolate") -> np.ndarray:
    """``(k,)`` a blade's half-width over half its ``width`` at along-coordinates ``s`` (0 base, 1 tip).

    ``lanceolate``: ``b + (1 − b) sin(π s)^0.7``, ``b`` from the base fraction (the petiole's with
    ``petiole``) to the tip's. ``obovate`` (a petal): ``b + (1 − b) sin(π s^1.94)^0.5``, ``b`` from the
    petiole's fraction to the tip's, widest at ``s = 0.5^(1/1.94) ≈ 0.7`` and round at the tip, on a
    narrow claw."""
    if outline == "obovate":
        b = _PETIOLE_WIDTH + (_TIP_WIDTH - _PETIOLE_WIDTH) * s
        return b + (1.0 - b) * np.sin(np.pi * s ** _OBOVATE_POWER) ** 0.5
    b0 = _PETIOLE_WIDTH if petiole else _BASE_WIDTH
    b = b0 + (_TIP_WIDTH - b0) * s
    return b + (1.0 - b) * np.sin(np.pi * s) ** 0.7


def budget_edge(length: float, width: float, petiole: float, triangles: int, outline: str = "lanceolate") -> float:
    """The edge at which :func:`blade_mesh` makes about ``triangles`` triangles (within a few per
    cent: the row count is rounded), found by rescaling a first guess by the square root of the
    count's ratio."""
    e = math.sqrt(0.8 * length * width / max(triangles, 1))
    for _ in range(4):
        m = len(blade_mesh(length, width, e, petiole=petiole, outline=outline)[1])
        e *= math.sqrt(m / triangles)
    return e


def margin_and_outline(V: np.ndarray, F: np.ndarray) -> tuple[float, float]:
    """``(margin, outline)`` of one blade: the length of its boundary (the margin, in 3D: a ruffled
    margin is longer than its outline) and the perimeter of its outline, the convex hull of its
    vertices projected on their best plane (the first two principal axes).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        The blade's faces, indices into ``V``.
    """
    from scipy.spatial import ConvexHull

    topo = build_topology(F, len(V))
    b = topo.E[topo.boundary_edges]
    margin = float(np.linalg.norm(V[b[:, 0]] - V[b[:, 1]], axis=1).sum())
    used = np.unique(F)
    Q = V[used] - V[used].mean(axis=0)
    _, _, Vt = np.linalg.svd(Q, full_matrices=False)
    P = Q @ Vt[:2].T
    hull = ConvexHull(P)
    return margin, float(hull.area)  # a 2D hull's "area" is its perimeter


def blade_frame(normal: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """``(3, 3)`` rows: the blade's length direction, width direction and face normal in world space.

    Parameters
    ----------
    normal : (3,) float64
        Unit outward stem normal at the leaf's anchor.
    axis : (3,) float64
        The stem's growth direction (towards its apex); only its part across ``normal`` is used.
    angle : float
        Degrees between the stem axis and the blade (90: straight out, 45: up and out).
    """
    n = np.asarray(normal, dtype=np.float64)
    a = np.asarray(axis, dtype=np.float64)
    a = a - (a @ n) * n
    na = np.linalg.norm(a)
    if na < 1e-9:  # the anchor looks along the axis (a leaf at the very tip): any tangent will do
        a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        na = np.linalg.norm(a)
    a /= na
    t = math.radians(angle)
    u = math.sin(t) * n + math.cos(t) * a
    w = np.cross(a, n)
    return np.stack([u, w, np.cross(u, w)])


def attach_blade(surface, Vb: np.ndarray, Fb: np.ndarray, base: np.ndarray, leaf_id: int,
                 rest_shape: np.ndarray | None = None) -> np.ndarray:
    """Append a blade (world positions ``Vb``, faces ``Fb`` local to it) to ``surface`` in place.

    Its rest state is the shape ``rest_shape`` (``(k, 3)``, the blade as designed, before its base row was
    seated on the stem; ``Vb`` when not given): rest lengths and rest curvature measured on it (0 for
    a flat blade, the arch of a drooping one). Not the seated shape: seating can put two base points
    on one point of a concave stem, and a rest length of 0 is no triangle. Per-vertex fields are extended
    (zeros / False; ``frame_dir`` gets the blade's length direction), ``leaf_id`` is set to
    ``leaf_id`` on it and ``tied`` on ``base``. Rest lengths of the existing edges are kept.

    Returns
    -------
    (k,) int64 the blade's vertex indices in ``surface``.
    """
    n0 = len(surface.V)
    old_b = surface.rest_form()  # on the old topology, before it is replaced
    V = np.vstack([surface.V, Vb])
    F = np.vstack([surface.F, Fb + n0])
    topo = build_topology(F, len(V))
    old = surface.topo.E
    key_old = old[:, 0].astype(np.int64) * len(V) + old[:, 1]
    key_new = topo.E[:, 0].astype(np.int64) * len(V) + topo.E[:, 1]
    shape = Vb if rest_shape is None else rest_shape
    rest = edge_lengths(np.vstack([surface.V, shape]), topo.E)
    order = np.argsort(key_old)
    pos = np.searchsorted(key_old[order], key_new)
    pos = np.minimum(pos, len(order) - 1)
    hit = key_old[order][pos] == key_new
    rest[hit] = surface.rest_len[order[pos[hit]]]
    m = len(Vb)
    fields = {}
    for k, arr in surface.fields.items():
        arr = np.asarray(arr)
        pad = np.zeros((m, *arr.shape[1:]), dtype=arr.dtype)
        if k == FRAME_DIR:
            pad[:] = Vb[-1] - Vb[0]
            pad /= max(np.linalg.norm(Vb[-1] - Vb[0]), 1e-300)
        fields[k] = np.concatenate([arr, pad])
    ids = np.zeros(len(V))
    if LEAF in fields:
        ids = fields[LEAF].astype(np.float64)
    ids[n0:] = float(leaf_id)
    fields[LEAF] = ids
    pin = fields.get(TIED, np.zeros(len(V), dtype=bool)).astype(bool)
    pin[n0 + np.asarray(base)] = True
    fields[TIED] = pin
    surface.V, surface.F, surface.rest_len = V, F, rest
    from ..surface import Surface

    blade = Surface.from_mesh(shape, Fb)
    surface.rest_H = np.concatenate([surface.rest_H, blade.rest_H])
    surface.rest_b = np.concatenate([old_b, blade.rest_form()])
    surface.fields = fields
    surface.__dict__["topo"] = topo
    return np.arange(n0, n0 + m)


def follow(V: np.ndarray, leaf_id: np.ndarray, pinned: np.ndarray, ids, targets: np.ndarray,
           E: np.ndarray | None = None, rest_len: np.ndarray | None = None) -> np.ndarray:
    """Move each blade's pinned base row so its mean lands on its target.

    Only the pinned row moves: the rest of the blade follows in the next solve, elastically and
    under contact (a rigid jump of the whole blade could carry it through a neighbour). With ``E``
    and ``rest_len`` the row is also scaled about its mean to its rest length (the base grows with
    the blade instead of being held at its birth size, which would buckle a growing blade into a cup).

    Parameters
    ----------
    V : (n, 3) float64
    leaf_id : (n,) float64
        Blade number per vertex (0: not a blade).
    pinned : (n,) bool
    ids : sequence of int
        Blade numbers, one per target.
    targets : (b, 3) float64
    E : (k, 2) int64 or None
    rest_len : (k,) float64 or None

    Returns
    -------
    (n, 3) float64 the moved positions (a copy).
    """
    out = np.array(V, dtype=np.float64, copy=True)
    lid = np.rint(leaf_id).astype(np.int64)
    for k, p in zip(ids, targets):
        mine = lid == int(k)
        base = mine & pinned
        if not base.any():
            continue
        c = V[base].mean(axis=0)
        out[base] += p - c
        if E is not None:
            inner = base[E[:, 0]] & base[E[:, 1]]
            cur = np.linalg.norm(V[E[inner, 0]] - V[E[inner, 1]], axis=1)
            if inner.any() and cur.sum() > 0:
                out[base] = p + (V[base] - c) * (rest_len[inner].sum() / cur.sum())
    return out


def seat(P: np.ndarray, V: np.ndarray, F: np.ndarray, N: np.ndarray, gap: float | np.ndarray) -> np.ndarray:
    """Base points ``P`` put ``gap`` off the stem: each moved along the (interpolated) normal ``n`` at
    its closest stem point ``Q`` until its height ``(P − Q)·n`` over it is ``gap``, so a row laid on a
    curved stem hugs it instead of touching it only in its middle.

    Only the height changes: on a smooth stem ``P − Q`` is along ``n`` and the point lands on
    ``Q + gap n``; on the stem's polyhedral mesh, points over one vertex or edge share their closest
    point, and landing them all on it (as this did) put a petiole's two base points on one point
    (plant batch seed 100872394850940335: a zero-length base edge the ties then held shut, and
    the solves crawled). Moving along ``n`` keeps their separation across it.

    Parameters
    ----------
    P : (k, 3) float64
    V : (n, 3) float64
    F : (m, 3) int64
        The stem's faces.
    N : (n, 3) float64
        Unit vertex normals.
    gap : float or (k,) float64
        One gap for all points, or one per point (the base rows of several blades in one call).

    Returns
    -------
    (k, 3) float64
    """
    from ..geodesic import closest_points

    P = np.asarray(P, dtype=np.float64)
    if not len(P) or not len(F):
        return P.copy()
    f, w = closest_points(V, F, P, candidates=min(16, len(V)))
    Q = np.einsum("pi,pij->pj", w, V[F[f]])
    n = np.einsum("pi,pij->pj", w, N[F[f]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    h = np.einsum("pj,pj->p", P - Q, n)
    return P + (np.reshape(gap, -1) - h)[:, None] * n


def weld_links(V: np.ndarray, leaf_id: np.ndarray, pinned: np.ndarray | None) -> np.ndarray:
    """``(k, 2) int64`` pairs (blade base vertex, its nearest stem vertex): the ties that hold each
    blade's base to its stem inside the solve, which self-contact exempts (so a base seated a hair
    off the stem is not pushed off it; contact still keeps the rest of the blade, from its second row
    on, off the stem).

    Parameters
    ----------
    V : (n, 3) float64
    leaf_id : (n,) float64
        Blade number per vertex (0: the stem).
    pinned : (n,) bool or None
        The blades' base rows (``tied``).
    """
    from scipy.spatial import cKDTree

    lid = np.rint(np.asarray(leaf_id)).astype(np.int64)
    stem = np.flatnonzero(lid == 0)
    if pinned is None or not len(stem):
        return np.empty((0, 2), np.int64)
    base = np.flatnonzero((lid > 0) & np.asarray(pinned, dtype=bool))
    if not len(base):
        return np.empty((0, 2), np.int64)
    _, j = cKDTree(V[stem]).query(V[base])
    return np.stack([base, stem[j]], axis=1).astype(np.int64)


def blade_extents(P: np.ndarray) -> tuple[float, float, float]:
    """``(length, width, thickness)`` of a point set: its 2–98 % ranges along its principal axes,
    longest first (a flat blade has thickness ≈ 0; a curled or crumpled one does not)."""
    Q = P - P.mean(axis=0)
    _, _, Vt = np.linalg.svd(Q, full_matrices=False)
    c = Q @ Vt.T
    r = np.percentile(c, 98, axis=0) - np.percentile(c, 2, axis=0)
    return float(r[0]), float(r[1]), float(r[2])


# ------------------------------------------------------------------------------------------------
# The live side: called by growcli.tools.ToolSet every step and by growcli.rules on a `leaf` firing


@dataclass
class LiveLeaf:
    """A blade a rule spawned (:func:`spawn`): ``id`` its ``leaf_id``, ``spot`` and ``base`` the spot
    and production that made it, ``anchor`` its stem anchor, ``gap`` its base's height off the stem,
    ``growth`` its isotropic rate from ``start`` for ``duration`` (None: no end), ``margin`` the extra
    rate at its margin (from ``margin_from`` after ``start`` on, when the lamina stops; None: both
    throughout), ``rib`` its midrib's stiffness; ``scale0`` and ``area0`` keep its triangle
    budget (the remesh target's multiplier and its rest area at birth)."""

    id: int
    name: str
    spot: str
    base: str
    anchor: int
    gap: float
    growth: float
    start: float
    duration: float | None
    enabled: bool = True
    margin: float = 1.0  # extra length factor per unit time at the margin (margin_weight)
    rib: float = 1.0  # midrib stiffness multiplier (rib_stiffness)
    scale0: float | None = None  # edge_scale at birth (a triangle budget; None: the remesh edge)
    area0: float = 0.0  # rest area at birth: the edge scale grows as its square root
    margin_from: float | None = None  # time after ``start`` from which only the margin grows (None: both throughout)


class LeafKind(ToolKind):
    """Blades: no recipe ``tools:`` entry (rules spawn them), so no events target them; they hold
    their base rows on the stem (:meth:`before_step`), grow by their own rate only (:meth:`finish`)
    and are welded to the stem for self-contact (:meth:`ties`)."""

    name = "leaf"
    state_key = "leaves"
    events = ()

    def setup(self, index: int, body: Any, where: str, ctx: SetupContext) -> LiveLeaf:
        raise ValueError(f"{where}: blades are made by a rules' leaf production, not listed as tools")

    def contribute(self, tools, live: list[LiveLeaf], ctx: GrowthContext) -> None:
        """Nothing: a blade's growth replaces the others' in :meth:`finish`."""

    def before_step(self, tools, live: list[LiveLeaf], surface) -> None:
        """Move every blade onto its stem anchor (:func:`follow`) and seat its base row the gap off
        the stem (:func:`seat`), in place."""
        if not live:
            return
        V, F = surface.V, surface.F
        VN = vertex_normals(V, F)
        blade = np.rint(surface.fields.get(LEAF, np.zeros(len(V)))) > 0
        targets = []
        for lf in live:
            P, n = point_frame(surface, lf.anchor, VN)
            targets.append(P + lf.gap * n)
        pinned = surface.fields.get(TIED, np.zeros(len(V), dtype=bool))
        lid = surface.fields[LEAF]
        stemF = F[~blade[F].any(axis=1)]
        out = follow(V, lid, pinned, [lf.id for lf in live], np.array(targets), surface.topo.E, surface.rest_len)
        # every blade's base row in one query (one k-d tree of the stem per step, not one per blade)
        gap = np.zeros(len(V))
        for lf in live:
            gap[pinned & (np.rint(lid) == lf.id)] = lf.gap
        base = np.flatnonzero(pinned & (np.rint(lid) > 0))
        out[base] = seat(out[base], V, stemF, VN, gap[base])
        surface.V = out
        budget = [lf for lf in live if lf.scale0 is not None]
        if budget and EDGE_SCALE in surface.fields:
            # a triangle budget: the blade's own edge grows with it, so it keeps its triangle count
            area = rest_triangle_areas(surface.rest_len, surface.topo.FE)
            flid = np.rint(lid[F[:, 0]]).astype(np.int64)
            scale = np.array(surface.fields[EDGE_SCALE], dtype=np.float64)
            vlid = np.rint(lid).astype(np.int64)
            v = surface.fields.get(LEAF_MARGIN)
            for lf in budget:
                a = float(area[flid == lf.id].sum())
                mine = vlid == lf.id
                if a > 0 and lf.area0 > 0:
                    fine = 1.0 if v is None else margin_refine(np.asarray(v)[mine], lf.margin)
                    scale[mine] = float(lf.scale0) * math.sqrt(a / lf.area0) * fine
            surface.fields[EDGE_SCALE] = scale

    def finish(self, tools, live: list[LiveLeaf], ctx: GrowthContext) -> None:
        """Every blade vertex grows by its blade's isotropic rate over ``[t, t + dt]`` (0 outside its
        window ``[start, start + duration)``, or when stopped) and does not bend. The base row does not
        grow: a stalk stays narrow where it meets the stem (a wide straight base row on a curved stem
        would cut into it between its seated ends)."""
        if not live:
            return
        surface, N, t, dt = ctx.surface, ctx.N, ctx.t, ctx.dt
        lid = np.rint(surface.fields.get(LEAF, np.zeros(len(N)))).astype(np.int64)
        on = lid > 0
        ctx.dK[on] = 0.0
        if not on.any():
            return
        ctx.logM[on] = 0.0
        base = np.asarray(surface.fields.get(TIED, np.zeros(len(N), dtype=bool)), dtype=bool)
        v = np.asarray(surface.fields.get(LEAF_MARGIN, np.zeros(len(N))), dtype=np.float64)
        s = surface.fields.get(LEAF_ALONG)
        for lf in live:
            mine = np.flatnonzero((lid == lf.id) & ~base)
            if not lf.enabled or not len(mine):
                continue
            end = math.inf if lf.duration is None else lf.start + lf.duration
            # with margin_from the lamina grows first and the margin after, on the grown blade: waves that
            # form on the young blade keep their number as it grows, so they end long (docs/rules.md)
            turn = lf.start if lf.margin_from is None else min(end, lf.start + lf.margin_from)
            lamina = step_share(t, dt, lf.start, end if lf.margin_from is None else turn)
            edge = step_share(t, dt, turn, end)
            if lamina > 0:
                ctx.logM[mine] = lamina * growth.uniform_log_tensor(N[mine], lf.growth)
            if edge > 0 and lf.margin != 1.0:  # log rates add: the margin grows by growth x margin
                w = margin_weight(v[mine], None if s is None else np.asarray(s)[mine])
                ctx.logM[mine] += (edge * w)[:, None, None] * growth.uniform_log_tensor(N[mine], lf.margin)

    def stiffness(self, tools, live: list[LiveLeaf], surface) -> np.ndarray | None:
        """The blades' stiffer midribs (:func:`rib_stiffness`; 1 elsewhere), None when none has one."""
        ribbed = [lf for lf in live if lf.rib != 1.0]
        if not ribbed or LEAF_MARGIN not in surface.fields:
            return None
        lid = np.rint(surface.fields[LEAF]).astype(np.int64)
        v = np.asarray(surface.fields[LEAF_MARGIN], dtype=np.float64)
        out = np.ones(len(surface.V))
        for lf in ribbed:
            mine = lid == lf.id
            out[mine] = rib_stiffness(v[mine], lf.rib)
        return out

    def ties(self, tools, live: list[LiveLeaf], surface) -> np.ndarray | None:
        """The welds of every blade's base row to the stem (:func:`weld_links`)."""
        if LEAF not in surface.fields:
            return None
        return weld_links(surface.V, surface.fields[LEAF], surface.fields.get(TIED))

    def state(self, lf: LiveLeaf) -> dict:
        return {"id": lf.id, "name": lf.name, "spot": lf.spot, "base": lf.base, "anchor": lf.anchor, "gap": lf.gap,
                "growth": lf.growth, "start": lf.start, "duration": lf.duration,
                "margin": lf.margin, "rib": lf.rib, "scale0": lf.scale0, "area0": lf.area0,
                **({} if lf.margin_from is None else {"margin_from": lf.margin_from}),
                **({} if lf.enabled else {"enabled": False})}

    def restore(self, d: dict, names: set[str]) -> LiveLeaf:
        return LiveLeaf(int(d["id"]), d["name"], d["spot"], d["base"], int(d["anchor"]), float(d["gap"]),
                        float(d["growth"]), float(d["start"]), None if d["duration"] is None else float(d["duration"]),
                        bool(d.get("enabled", True)), float(d.get("margin", 1.0)), float(d.get("rib", 1.0)),
                        None if d.get("scale0") is None else float(d["scale0"]), float(d.get("area0", 0.0)),
                        None if d.get("margin_from") is None else float(d["margin_from"]))


def step_share(t: float, dt: float, a: float, b: float) -> float:
    """The fraction of the step ``[t, t + dt]`` inside the window ``[a, b)`` (a blade's growth, a
    petal's curl)."""
    return max(0.0, min(t + dt, b) - max(t, a)) / dt


_TRIES = (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0, 120.0, -120.0, 150.0, -150.0, 180.0)


def spawn(tools, surface, spot, spec, heading: float, gap: float, clear: float, t: float, where: str) -> dict:
    """Add a blade beside ``spot``'s apex: anchored at geodesic distance ``spec.distance`` from it
    at azimuth ``heading`` (degrees, as ``around`` curves measure it), leaning ``spec.angle`` off
    the stem axis, its base row seated ``gap`` off the surface, growing from time ``t``. Mutates
    ``surface`` and ``tools.leaves``.

    A blade must not start inside what is already there (contact can only keep apart surfaces
    that are apart): where it would cross the surface, where a vertex past its base row comes
    within half of ``clear`` (the contact distance) of it, or where its base row comes within
    ``clear`` of another blade, the heading is turned by ±30°, ±60°, …
    up to 180° and the first clear one is used. With none clear the leaf is not made
    (``{"leaf": None, "reason": …}``).

    Raises
    ------
    ValueError
        The anchor circle does not fit on the mesh.
    """
    from scipy.spatial import cKDTree

    from . import apex
    from ..mechanics.contact import count_intersections
    from ..mesh import vertex_areas, vertex_normals
    from .curves import around_vertex_points

    V, F = surface.V, surface.F
    VN = vertex_normals(V, F)
    blade = np.rint(surface.fields.get(LEAF, np.zeros(len(V)))) > 0
    P0, _ = point_frame(surface, spot.anchor, VN)
    axis = apex.tip_heading(V[~blade], VN[~blade], vertex_areas(V, F)[~blade], P0, tools.spot_spec(spot).radius)
    f0, b0 = surface.anchor_face[spot.anchor], surface.anchor_bary[spot.anchor]
    top = int(F[f0, int(np.argmax(b0))])
    edge = float(tools.recipe.remesh.edge)
    from ..primitives import blade_size

    budget = getattr(spec, "triangles", None)
    n = budget + 2 if budget is not None else blade_size(spec.length, spec.width, edge, spec.petiole)
    cap = tools.recipe.limits.max_vertices
    if len(V) + n > cap:  # sized before it is built: a huge blade would fill memory first
        raise ValueError(f"a blade of {spec.length:g} x {spec.width:g} at edge {edge:g} takes up to {n:,} vertices, "
                         f"over limits.max_vertices = {cap:,} with the {len(V):,} already there")
    outline = getattr(spec, "outline", "lanceolate")
    own = edge if budget is None else budget_edge(spec.length, spec.width, spec.petiole, budget, outline)
    Vl, Fl, base, across, along = blade_mesh(spec.length, spec.width, own, spec.droop, spec.petiole,
                                             across=True, along=True, outline=outline)
    free = np.setdiff1d(np.arange(len(Vl)), base)
    stemF = F[~blade[F].any(axis=1)]
    near = cKDTree(V)
    # another blade's vertices near this base row: contact would push the two apart while both ties
    # hold them on the stem (two fork tips' blades seated in their crotch stalled the solve)
    others = cKDTree(V[blade]) if blade.any() else None
    before = int(count_intersections(V, F))
    chosen = None
    for off in _TRIES:
        faces, barys = around_vertex_points(top, spec.distance, 2.0, heading + off, "normal", False, V, F, where)
        mid = len(faces) // 2
        f, b = faces[mid], barys[mid]
        P = b @ V[F[f]]
        n = b @ VN[F[f]]
        n /= max(np.linalg.norm(n), 1e-300)
        designed = P + gap * n + Vl @ blade_frame(n, axis, spec.angle)
        Vw = designed.copy()
        Vw[base] = seat(Vw[base], V, stemF, VN, gap)
        if near.query(Vw[free])[0].min() < 0.5 * clear:
            continue
        if others is not None and others.query(Vw[base])[0].min() < clear:
            continue
        if int(count_intersections(np.vstack([V, Vw]), np.vstack([F, Fl + len(V)]))) > before:
            continue
        chosen = (off, f, b, Vw, designed)
        break
    if chosen is None:
        return {"leaf": None, "heading": heading,
                "reason": f"no clear place for a blade round the apex of {spot.name!r} (every heading crosses or "
                          f"touches the surface)"}
    off, f, b, Vw, designed = chosen
    anchor = len(surface.anchor_face)
    surface.anchor_face = np.concatenate([surface.anchor_face, [f]])
    surface.anchor_bary = np.concatenate([surface.anchor_bary, b[None]])
    leaf_id = 1 + max((lf.id for lf in tools.leaves), default=0)
    k = 1 + sum(1 for lf in tools.leaves if lf.spot == spot.name and lf.base == spec.name)
    name = f"{spot.name}.{spec.name}{k}"
    ids = attach_blade(surface, Vw, Fl, base, leaf_id, rest_shape=designed)
    fl = surface.fields
    fl[LEAF_MARGIN] = np.concatenate([fl.get(LEAF_MARGIN, np.zeros(ids[0]))[:ids[0]], across])
    fl[LEAF_ALONG] = np.concatenate([fl.get(LEAF_ALONG, np.zeros(ids[0]))[:ids[0]], along])
    scale0 = None
    if budget is not None or EDGE_SCALE in fl:
        scale = np.array(fl.get(EDGE_SCALE, np.ones(len(surface.V))), dtype=np.float64)
        # the blade's rows are ``own`` apart and cut into segments of at most ``own``: its diagonals
        # reach √2 own, which a target of ``own`` would split (4/3 of it), doubling its triangles
        scale0 = None if budget is None else _BUDGET_TARGET * own / edge
        scale[ids] = 1.0 if scale0 is None else scale0 * margin_refine(across, float(getattr(spec, "margin", 1.0)))
        fl[EDGE_SCALE] = scale
    thick = getattr(spec, "thickness", None)
    if thick is not None or THICKNESS in fl:  # the blade's own thickness, as a multiple of the material's
        tau = np.array(fl.get(THICKNESS, np.ones(len(surface.V))), dtype=np.float64)
        tau[ids] = 1.0 if thick is None else thick / float(tools.recipe.material.thickness)
        fl[THICKNESS] = tau
    area0 = float(rest_triangle_areas(surface.rest_len, surface.topo.FE)[len(F):].sum())
    tools.leaves.append(LiveLeaf(leaf_id, name, spot.name, spec.name, anchor, float(gap), float(spec.growth), float(t),
                                 spec.duration, margin=float(getattr(spec, "margin", 1.0)),
                                 rib=float(getattr(spec, "rib", 1.0)), scale0=scale0, area0=area0,
                                 margin_from=None if getattr(spec, "margin_from", None) is None else float(spec.margin_from)))
    return {"leaf": name, "vertices": int(len(ids)), "heading": (heading + off) % 360.0}
