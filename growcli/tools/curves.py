"""Curves: growth along a polyline of anchored control points (paper §4.2).

Control points are anchored on the surface; the curve is the polyline through their current
positions, each segment cut into pieces of at most half an edge whose ends are projected onto the
surface (the sampled curve). ``d`` is the Euclidean distance to the sampled curve, on the vertices
whose geodesic (heat) distance to it is within ``radius`` plus two edges: the geodesic test keeps
growth from leaking onto a fold that touches the curve in space, and the Euclidean value avoids the
heat method's rounding of an open curve's ends (up to 1.4 edges too far there), which matters on
bands a few edges wide. ``u`` is that of the closest point of the sampled curve; the along direction
is interpolated in ``u`` between the control points' tangents (mean of the adjacent segment
directions); the curvature ``κ = 1/ρ`` is that in space (not its geodesic part: a circle round a
stem is a geodesic, yet a band folding out of it into a flange must lengthen by ``r_eff / ρ``) of the
circle through three consecutive control points, interpolated likewise, at the ends of an open
curve their neighbour's. ``dT`` along, ``dN`` across; with ``normalize``
``dT = max(1 + λ (dN − 1) r_eff κ, 10⁻³)``.
``intensity``, ``time_offset``, ``pace``, and ``d_tangent``/``d_normal`` when given as lists, are 1D
textures of ``u`` (:func:`sample_texture`, docs/recipes.md): anisotropy that varies along the curve.
A ``profile`` is a 1D texture of the normalised local time ``s = (t − t0(u))·pace(u)`` (paper §4.2):
the weight over a step is the mean of ``I(s)`` over the step's ``s`` interval (:func:`profile_mean`,
exact for the piecewise-linear ``I``, 0 outside ``[0, 1]``), in place of the on/off window.
``around`` places its control points on the geodesic circle of radius ``distance`` around the
apex vertex (isoline of the heat distance), at evenly spaced azimuths measured in the reference
plane from its first tangent (:func:`growcli.growth.tangent_frames`: ``+x`` for a ``+z`` normal),
about one per edge length and at least 8. ``across`` (paper §4.2: "a very short curve across an
apex", the half circle that grows a leaf blade) places them instead on the surface's normal section
through the apex in the ``heading`` direction (the plane through the apex spanned by the reference
normal and that direction): from geodesic distance ``distance`` on the far side, through the apex,
to ``distance`` on the heading side (:func:`across_vertex_points`); on a round tip of radius ``R``
with ``distance = πR/2`` it is the half circle over the apex.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from typing import Annotated

from pydantic import Field, model_serializer, model_validator

from .. import growth
from ..schema.blocks import Kernel, Length, Pace, SignedTime, UnitFloat, field_error, omit_defaults
from ..schema.sections import Selector
from ..schema.tool_parts import Around, CurveRates, Normalize, ToolBody
from ..geodesic import HeatSolver, closest_points
from ..mesh import build_topology, edge_lengths, vertex_normals
from ..selectors import apex_vertex, selector_point, vertex_point
from .base import CANDIDATES, GrowthContext, SetupContext, ToolKind
from .kernels import effective_radius, kernel_weight, mean_intensity

MIN_NORMALIZED_RATE = 1e-3  # floor of a normalised dT (a strongly shrinking, tightly curved curve)


def around_points(around: Around, closed: bool, V: np.ndarray, F: np.ndarray,
                  where: str = "around") -> tuple[np.ndarray, np.ndarray]:
    """Control points of an ``around`` curve: on the geodesic circle of radius ``distance``.

    Parameters
    ----------
    around : recipe.Around
    closed : bool
        ``arc == 360``: ``P`` points at azimuths ``heading + 360 j / P``; otherwise ``P`` points from
        ``heading − arc/2`` to ``heading + arc/2``.
    V : (n, 3) float64
    F : (m, 3) int64

    Returns
    -------
    face : (P,) int64
    bary : (P, 3) float64
    """
    apex = apex_vertex(V, around.apex)
    if around.across:
        return across_vertex_points(apex, around.distance, around.heading, around.plane, V, F, where)
    return around_vertex_points(apex, around.distance, around.arc, around.heading, around.plane, closed, V, F, where)


def across_vertex_points(apex: int, distance: float, heading: float, plane: str, V: np.ndarray, F: np.ndarray,
                         where: str = "around") -> tuple[np.ndarray, np.ndarray]:
    """Control points of a curve across an apex: on its normal section, at signed geodesic distances
    from ``−distance`` to ``+distance`` (module notes).

    The section is where the plane through the apex spanned by the reference normal (the apex normal,
    or ``+z`` for ``plane: vertical``) and the heading direction cuts the mesh's edges, within
    ``distance`` plus two edges of the apex (the heat distance), signed by the side of the heading;
    the points are interpolated along it at evenly spaced signed distances, about one per edge
    length, at least 8 (odd, so one lies on the apex), then snapped onto the surface.

    Parameters
    ----------
    apex : int
    distance : float
        Geodesic half-length.
    heading : float
        Degrees, in the reference plane from its first tangent.
    plane : ``"normal"`` or ``"vertical"``
    V : (n, 3) float64
    F : (m, 3) int64

    Returns
    -------
    face : (P,) int64
    bary : (P, 3) float64
    """
    fa, ba = vertex_point(F, apex)
    VN = vertex_normals(V, F)
    nref = VN[apex] if plane == "normal" else np.array([0.0, 0.0, 1.0])
    e1 = growth.tangent_frames(nref[None])[0]
    e2 = np.cross(nref, e1)
    e = math.cos(math.radians(heading)) * e1 + math.sin(math.radians(heading)) * e2
    m = np.cross(nref, e)
    D = HeatSolver(V, F).distance([fa], [ba])[0]
    E = build_topology(F, len(V)).E
    h = float(edge_lengths(V, E).mean())
    sd = (V - V[apex]) @ m
    near = (D[E[:, 0]] <= distance + 2 * h) | (D[E[:, 1]] <= distance + 2 * h)
    cut = near & (sd[E[:, 0]] * sd[E[:, 1]] < 0)
    a, b = E[cut, 0], E[cut, 1]
    lam = sd[a] / (sd[a] - sd[b])
    on = np.flatnonzero((np.abs(sd) <= 1e-9 * h) & (D <= distance + 2 * h))  # vertices on the plane itself
    on = on[on != apex]
    X = np.vstack([(1 - lam)[:, None] * V[a] + lam[:, None] * V[b], V[on], V[apex][None]])
    dX = np.concatenate([(1 - lam) * D[a] + lam * D[b], D[on], [0.0]])
    sigma = dX * np.sign((X - V[apex]) @ e)
    o = np.argsort(sigma, kind="stable")
    sigma, X = sigma[o], X[o]
    if len(sigma) < 3 or sigma[0] > -distance or sigma[-1] < distance:
        reach = min(-float(sigma[0]), float(sigma[-1])) if len(sigma) else 0.0
        raise ValueError(f"{where}.distance: the section across the apex reaches {reach:g} on its shorter side, "
                         f"less than the distance {distance:g} (a smaller distance, or another heading)")
    P = min(257, max(9, 2 * math.ceil(distance / h) + 1))
    targets = np.linspace(-distance, distance, P)
    Q = np.stack([np.interp(targets, sigma, X[:, j]) for j in range(3)], axis=1)
    return closest_points(V, F, Q, candidates=CANDIDATES)


def around_vertex_points(apex: int, distance: float, arc: float, heading: float, plane: str, closed: bool,
                         V: np.ndarray, F: np.ndarray, where: str = "around") -> tuple[np.ndarray, np.ndarray]:
    """:func:`around_points` around a given apex vertex (the fields of ``recipe.Around`` spelt out)."""
    fa, ba = vertex_point(F, apex)
    VN = vertex_normals(V, F)
    nref = VN[apex] if plane == "normal" else np.array([0.0, 0.0, 1.0])
    e1 = growth.tangent_frames(nref[None])[0]
    e2 = np.cross(nref, e1)
    D = HeatSolver(V, F).distance([fa], [ba])[0]
    topo = build_topology(F, len(V))
    E = topo.E
    s = distance
    cross = (D[E[:, 0]] - s) * (D[E[:, 1]] - s) < 0
    if cross.sum() < 3:
        raise ValueError(f"{where}.distance: no geodesic circle of radius {s:g} around the apex fits on the mesh "
                         f"(the furthest point is at {float(np.max(D[np.isfinite(D)])):g})")
    a, b = E[cross, 0], E[cross, 1]
    lam = (s - D[a]) / (D[b] - D[a])
    X = (1 - lam)[:, None] * V[a] + lam[:, None] * V[b]
    rel = X - V[apex]
    az = np.degrees(np.arctan2(rel @ e2, rel @ e1))
    o = np.argsort(az, kind="stable")
    az, X = az[o], X[o]
    h = float(edge_lengths(V, E).mean())
    span = np.radians(arc) * s
    P = min(256, max(8, math.ceil(span / h) + (0 if closed else 1)))
    if closed:
        targets = heading + 360.0 * np.arange(P) / P
    else:
        targets = heading + np.linspace(-arc / 2, arc / 2, P)
    # interpolate along the isoline by azimuth (cyclically), then snap onto the surface
    az_ext = np.concatenate([az - 360.0, az, az + 360.0])
    X_ext = np.concatenate([X, X, X])
    tw = (targets + 180.0) % 360.0 - 180.0
    j = np.clip(np.searchsorted(az_ext, tw), 1, len(az_ext) - 1)
    w = (tw - az_ext[j - 1]) / np.maximum(az_ext[j] - az_ext[j - 1], 1e-300)
    Q = (1 - w)[:, None] * X_ext[j - 1] + w[:, None] * X_ext[j]
    return closest_points(V, F, Q, candidates=CANDIDATES)


def polyline_curvature(P: np.ndarray, N: np.ndarray | None, closed: bool) -> np.ndarray:
    """``(p,)`` curvature at the vertices of a polyline: in space, or its geodesic part on a surface.

    The curvature vector of the circle through each point and its two neighbours (exact for points on
    a circle), with its component along the surface normal ``N`` removed when ``N`` is given; 0 at
    the ends of an open polyline and where three points are collinear.

    Parameters
    ----------
    P : (p, 3) float64
    N : (p, 3) float64 or None
        Unit surface normals at the points (geodesic curvature), or None (curvature in space).
    closed : bool
    """
    p = len(P)
    out = np.zeros(p)
    if p < 3:
        return out
    idx = np.arange(p) if closed else np.arange(1, p - 1)
    a = P[(idx - 1) % p] - P[idx]
    b = P[(idx + 1) % p] - P[idx]
    axb = np.cross(a, b)
    den = 2.0 * np.einsum("ij,ij->i", axb, axb)
    ok = den > 1e-300
    c = np.cross(np.einsum("i,ij->ij", np.einsum("ij,ij->i", a, a), b)
                 - np.einsum("i,ij->ij", np.einsum("ij,ij->i", b, b), a), axb) / np.where(ok, den, 1.0)[:, None]
    cc = np.einsum("ij,ij->i", c, c)
    k = np.where((ok & (cc > 0))[:, None], c / np.where(cc > 0, cc, 1.0)[:, None], 0.0)  # towards the centre, 1/R
    if N is not None:
        n = N[idx]
        k = k - np.einsum("ij,ij->i", k, n)[:, None] * n
    out[idx] = np.linalg.norm(k, axis=1)
    return out


def sample_texture(values, u: np.ndarray, n_points: int, closed: bool) -> np.ndarray:
    """A 1D texture along a curve at parameters ``u`` in [0, 1] (docs/recipes.md, curve).

    One value: a constant. ``n_points`` values: one per control point, at ``u = k / segments`` (a
    closed curve wraps back to the first). Any other length ``L``: samples at ``u = j / (L − 1)``.
    Linear in between.
    """
    v = np.asarray(values, dtype=np.float64)
    if len(v) == 1:
        return np.full(np.shape(u), v[0])
    if len(v) == n_points:
        if closed:
            return np.interp(u, np.arange(len(v) + 1) / len(v), np.append(v, v[0]))
        return np.interp(u, np.arange(len(v)) / (len(v) - 1), v)
    return np.interp(u, np.linspace(0.0, 1.0, len(v)), v)


def profile_mean(values, sa: np.ndarray, sb: np.ndarray) -> np.ndarray:
    """Mean over ``[sa, sb]`` of the piecewise-linear profile through ``values`` at ``s = j / (L − 1)``
    (a constant for one value), taken as 0 outside ``[0, 1]``.

    Parameters
    ----------
    values : (L,) float
    sa, sb : (q,) float64
        ``sa < sb``: the normalised local times at the start and end of a step.
    """
    v = np.asarray(values, dtype=np.float64)
    if len(v) == 1:
        v = np.array([v[0], v[0]])
    knots = np.linspace(0.0, 1.0, len(v))
    # the antiderivative at the knots, then within a segment: C_k + (s − s_k)(v_k + slope (s − s_k) / 2)
    Ck = np.concatenate([[0.0], np.cumsum(np.diff(knots) * 0.5 * (v[1:] + v[:-1]))])
    slope = np.diff(v) / np.diff(knots)

    def C(x):
        x = np.clip(x, 0.0, 1.0)
        k = np.clip(np.searchsorted(knots, x, side="right") - 1, 0, len(v) - 2)
        d = x - knots[k]
        return Ck[k] + d * (v[k] + 0.5 * slope[k] * d)

    sa, sb = np.asarray(sa, dtype=np.float64), np.asarray(sb, dtype=np.float64)
    return (C(sb) - C(sa)) / np.maximum(sb - sa, 1e-300)


def normalized_tangent_rate(d_normal, kappa, r_eff: float, factor: float) -> np.ndarray:
    """The paper's regularity normalisation ``dT = 1 + λ (dN − 1) r_eff / ρ`` with ``1/ρ = κ``.

    Floored at ``MIN_NORMALIZED_RATE`` (a shrinking ``dN < 1`` on a tight curve would make it <= 0).
    """
    return np.maximum(1.0 + factor * (np.asarray(d_normal) - 1.0) * r_eff * np.asarray(kappa), MIN_NORMALIZED_RATE)


@dataclass
class _CurveFrame:
    """Per-vertex data of a curve on the current surface (only the vertices within its radius)."""

    idx: np.ndarray  # (q,) vertices
    dist: np.ndarray  # (q,)
    u: np.ndarray  # (q,)
    tangent: np.ndarray  # (q, 3)
    kappa: np.ndarray  # (q,)


def _curve_frame(V, F, face, bary, closed: bool, radius: float, solver: HeatSolver, h: float) -> _CurveFrame:
    """Sample the curve through the anchored control points; distance, ``u``, tangent, curvature."""
    from scipy.spatial import cKDTree

    P = np.einsum("pi,pij->pj", bary, V[F[face]])
    p = len(P)
    S = p if closed else p - 1  # segments
    seg = P[(np.arange(S) + 1) % p] - P[np.arange(S)]
    L = np.linalg.norm(seg, axis=1)
    segdir = seg / np.maximum(L, 1e-300)[:, None]
    # control-point tangents: the mean of the adjacent segment directions
    Tc = np.zeros_like(P)
    Tc[np.arange(S)] += segdir
    Tc[(np.arange(S) + 1) % p] += segdir
    Tc /= np.maximum(np.linalg.norm(Tc, axis=1, keepdims=True), 1e-300)
    # The normalisation's rho is the curve's radius of curvature in space, not its geodesic one: a
    # circle round a stem (or at the folded rim of a growing cap) is a geodesic, yet the band must
    # lengthen by r_eff / rho to fold out into a flat flange (paper §4.2: a plane at lambda = 1).
    kc = polyline_curvature(P, None, closed)
    if not closed and p >= 3:  # ends: the neighbour's value
        kc[0], kc[-1] = kc[1], kc[-2]
    # samples at most half an edge apart, projected onto the surface; u runs 0 -> 1 along them
    pieces = np.maximum(1, np.ceil(2.0 * L / h)).astype(np.int64)
    k = np.repeat(np.arange(S), pieces)
    frac = (np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)) / np.repeat(pieces, pieces)
    X = (1 - frac)[:, None] * P[k] + frac[:, None] * P[(k + 1) % p]
    sf, sb = closest_points(V, F, np.vstack([X, P[-1:]]) if not closed else X, candidates=CANDIDATES)
    Xs = np.einsum("pi,pij->pj", sb, V[F[sf]])
    us = (k + frac) / S
    if not closed:
        us = np.append(us, 1.0)
    else:  # close the sampled polyline
        Xs, us = np.vstack([Xs, Xs[:1]]), np.append(us, 1.0)
    # The geodesic (heat) distance decides which sheet is near the curve, so growth cannot leak onto
    # a fold that touches it in space; inside that band the distance is the Euclidean one to the
    # sampled polyline, which the heat method's rounding of the curve's ends (about one edge) would
    # otherwise distort on narrow bands.
    d_geo = solver.distance(sf, sb, union=True)
    idx = np.flatnonzero(d_geo <= radius + 2.0 * h)
    Y = V[idx]
    _, near = cKDTree(Xs).query(Y, k=min(2, len(Xs)))
    near = np.asarray(near).reshape(len(idx), -1)
    cand = np.concatenate([near - 1, near], axis=1).clip(0, len(Xs) - 2)  # segments (j, j + 1) by start j
    A, B = Xs[cand], Xs[cand + 1]
    AB = B - A
    tau = np.clip(np.einsum("qcj,qcj->qc", Y[:, None] - A, AB) / np.maximum(np.einsum("qcj,qcj->qc", AB, AB), 1e-300),
                  0.0, 1.0)
    dist = np.linalg.norm(A + tau[..., None] * AB - Y[:, None], axis=2)
    best = np.argmin(dist, axis=1)
    rows = np.arange(len(idx))
    c, tb = cand[rows, best], tau[rows, best]
    u = (1 - tb) * us[c] + tb * us[c + 1]
    d = dist[rows, best]
    keep = d <= radius
    idx, u, d = idx[keep], u[keep], d[keep]
    kk = np.minimum((u * S).astype(np.int64), S - 1)
    ff = u * S - kk
    k1 = (kk + 1) % p
    T = (1 - ff)[:, None] * Tc[kk] + ff[:, None] * Tc[k1]
    return _CurveFrame(idx=idx, dist=d, u=u, tangent=T, kappa=(1 - ff) * kc[kk] + ff * kc[k1])


class Curve(ToolBody):
    """A curve's recipe body (``tools: - curve: {...}``)."""


    points: Annotated[list[Selector], Field(min_length=2)] | None = None
    around: Around | None = None
    closed: bool | None = None  # default: False for points, arc == 360 for around
    radius: Length
    kernel: Kernel = "gaussian"
    d_tangent: CurveRates = 1.0
    d_normal: CurveRates = 1.0
    normalize: Normalize | None = None
    intensity: Annotated[list[UnitFloat], Field(min_length=1)] | None = None
    time_offset: Annotated[list[SignedTime], Field(min_length=1)] | None = None
    pace: Annotated[list[Pace], Field(min_length=1)] | None = None
    # I(s) over the normalised local time s = (t − t0(u))·pace(u) in [0, 1] (growcli/tools/curves.py)
    profile: Annotated[list[UnitFloat], Field(min_length=1, max_length=4096)] | None = None

    @property
    def d_tangent_values(self) -> list[float]:
        """``d_tangent`` as a 1D texture (one value: a constant)."""
        return self.d_tangent if isinstance(self.d_tangent, list) else [self.d_tangent]

    @property
    def d_normal_values(self) -> list[float]:
        """``d_normal`` as a 1D texture (one value: a constant)."""
        return self.d_normal if isinstance(self.d_normal, list) else [self.d_normal]

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return omit_defaults(handler(self), self, profile=None, bend=0.0)

    @model_validator(mode="after")
    def _shape(self):
        if (self.points is None) == (self.around is None):
            raise field_error("", "a curve needs exactly one of: points, around")
        if self.profile is not None and self.pace is None:
            raise field_error("profile", "a profile is a function of s = (t − time_offset)·pace: give pace (and time_offset, "
                         "default 0)")
        if self.normalize is not None and isinstance(self.d_tangent, list):
            raise field_error("d_tangent", "normalize computes d_tangent from d_normal (remove d_tangent or normalize)")
        if self.around is not None and self.around.across:
            if self.closed:
                raise field_error("closed", "a curve across an apex is open (remove closed)")
            self.closed = False
        elif self.around is not None:
            full = self.around.arc == 360
            if self.closed is not None and self.closed != full:
                raise field_error(
                    "closed",
                    f"closed: {str(self.closed).lower()} contradicts around.arc {self.around.arc:g}"
                    " (an arc closes only at 360; remove closed)",
                )
            self.closed = full
        elif self.closed is None:
            self.closed = False
        return self


@dataclass
class LiveCurve:
    name: str
    anchors: list[int]
    enabled: bool
    spec: dict | None = None  # a curve spawned by a rule: its recipe.Curve fields (JSON), else the recipe's


class CurveKind(ToolKind):
    name = "curve"
    state_key = "curves"
    schema = Curve

    def setup(self, index: int, body: Curve, where: str, ctx: SetupContext) -> LiveCurve:
        V, F = ctx.V, ctx.F
        if body.points is not None:
            pts = [selector_point(s, V, F, f"{where}.points.{j}") for j, s in enumerate(body.points)]
            ids = ctx.add([p[0] for p in pts], [p[1] for p in pts])
        else:
            ids = ctx.add(*around_points(body.around, body.closed, V, F, f"{where}.around"))
        return LiveCurve(body.name, ids, body.enabled)

    def contribute(self, tools, live: list[LiveCurve], ctx: GrowthContext) -> None:
        surface, V, F, N, t, dt = ctx.surface, ctx.V, ctx.F, ctx.N, ctx.t, ctx.dt
        h = None
        for c in live:
            spec = tools.specs[c.name]
            if not c.enabled:
                continue
            if float(mean_intensity(spec.activation, t, dt)) == 0 and (
                    spec.profile is not None or (spec.time_offset is None and spec.pace is None)):
                continue
            if h is None:
                h = float(edge_lengths(V, surface.topo.E).mean())
            fr = _curve_frame(V, F, surface.anchor_face[c.anchors], surface.anchor_bary[c.anchors],
                              bool(spec.closed), spec.radius, ctx.heat(), h)
            if len(fr.idx) == 0:
                continue
            p = len(c.anchors)
            t0 = np.zeros(len(fr.idx))
            if spec.time_offset is not None:
                t0 = sample_texture(spec.time_offset, fr.u, p, spec.closed)
            pace = None if spec.pace is None else sample_texture(spec.pace, fr.u, p, spec.closed)
            if spec.profile is not None:  # I(s) over the normalised local time (the schema requires pace)
                act = mean_intensity(spec.activation, t, dt) * profile_mean(spec.profile, (t - t0) * pace,
                                                                            (t + dt - t0) * pace)
            else:
                act = mean_intensity(spec.activation, t, dt, t0, np.inf if pace is None else t0 + 1.0 / pace)
            w = kernel_weight(spec.kernel, fr.dist / spec.radius) * act
            if spec.intensity is not None:
                w = w * sample_texture(spec.intensity, fr.u, p, spec.closed)
            keep = w > 0
            if not keep.any():
                continue
            dN = sample_texture(spec.d_normal_values, fr.u[keep], p, spec.closed)
            if spec.normalize is not None:
                dT = normalized_tangent_rate(dN, fr.kappa[keep], effective_radius(spec.kernel, spec.radius),
                                             spec.normalize.factor)
            else:
                dT = sample_texture(spec.d_tangent_values, fr.u[keep], p, spec.closed)
            idx = fr.idx[keep]
            ctx.add(idx, growth.log_tensor(dT, dN, 0.0, fr.tangent[keep], N[idx], w[keep]), w[keep], spec.bend,
                    fr.tangent[keep])

    def state(self, c: LiveCurve) -> dict:
        return {"name": c.name, "anchors": list(c.anchors), "enabled": c.enabled,
                **({"spec": c.spec} if c.spec is not None else {})}

    def restore(self, c: dict, names: set[str]) -> LiveCurve:
        return LiveCurve(c["name"], [int(a) for a in c["anchors"]], bool(c["enabled"]), c.get("spec"))
