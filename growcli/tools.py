"""Growth tools (paper §4, DESIGN §2): a recipe's ``growth``, ``tools`` and ``events`` as a growth field.

:class:`ToolSet` turns them into the per-vertex log metric ``logM : (n, 3, 3)`` the engine's
:func:`growcli.simulate.step` takes, one interval ``[t, t + dt]`` at a time. Tools acting on a vertex
add their weighted log metrics (:mod:`growcli.growth`); the recipe's global ``growth`` is included;
rigid regions then cancel all of it.

Time. Intensity curves are **integrated** over the interval, not sampled: a weight scales the log
metric, so the exact growth over ``[t, t + dt]`` of a fixed tensor is ``exp(∫ I(τ) dτ · logM)``, and
the field returned is ``logM`` times the mean of ``I`` over the interval (times the fraction of it
inside a vertex's ``[t0, t0 + 1/pace)`` window). A window that opens or closes inside a step is
therefore honoured exactly. The spot frame's twist is the one thing sampled, at the midpoint.

Kernels, of ``x = d / radius`` with ``d`` the distance to the tool (all 0 for ``x > 1``):

========== ===================================== ==========================================
kernel     ``w(x)`` for ``0 <= x <= 1``           effective radius ``r_eff = ∫₀^∞ w / w(0)``
========== ===================================== ==========================================
constant   ``1``                                  ``radius``
linear     ``1 − x``                              ``radius / 2``
smooth     ``1 − 3x² + 2x³`` (C¹, flat at both)   ``radius / 2``
gaussian   ``(g(x) − g(1)) / (1 − g(1))``,        ``≈ 0.410 · radius``
           ``g(x) = exp(−x²/2σ²)``, ``σ = r/3``
========== ===================================== ==========================================

The gaussian is shifted by its value at 3σ (1.1 %) so that it, too, reaches 0 at the radius.

Tools:

- **Spot**: anchored at a surface point; weight ``w(d / radius) · Ī``; ``(d1, d2, angle)`` in the
  geodesic polar frame, ``d1`` at ``angle + twist · t`` (degrees) from the radial direction (the
  gradient of ``d``) towards the circumferential one (``n × radial``); with ``frame`` (a world
  direction) from that direction projected into each tangent plane instead. A polar-frame spot is
  symmetric about its anchor, so it grows a surface of revolution whatever its twist (the sheared
  metric is isometric to an unsheared one); a fixed frame makes it elongate along ``d1``, and a
  twist then winds that elongation round as the spot grows.
- **Curve**: control points anchored on the surface; the curve is the polyline through their current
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
  ``intensity``, ``time_offset`` and ``pace`` are 1D textures of ``u`` (docs/recipes.md).
  ``around`` places its control points on the geodesic circle of radius ``distance`` around the
  apex vertex (isoline of the heat distance), at evenly spaced azimuths measured in the reference
  plane from its first tangent (:func:`growcli.growth.tangent_frames`: ``+x`` for a ``+z`` normal),
  about one per edge length and at least 8.
- **Surface**: the region is resolved **once**, on the initial mesh (it is painted on the material,
  paper §4.3), into a float mask field ``mask:<name>`` that remeshing carries (0/1, or soft values
  in [0, 1] for a ``mask`` image region); ``(d1, d2, angle)``
  with ``angle`` from the painted frame direction ``frame_dir``; weight ``mask · intensity · Ī``;
  a vertex grows while ``0 ≤ (t − t0)·pace < 1``. Rigid: no growth at all (every tool's growth and
  the global one are multiplied by ``1 − mask``, the largest mask of the enabled rigid tools), for the
  whole run (a time window on a rigid tool is refused). ``stiffness`` (of any surface tool) multiplies
  Young's modulus by ``1 + mask · (stiffness − 1)``: :meth:`ToolSet.stiffness`, for the
  ``stiffness`` field the engine reads. A ``texture`` (:mod:`growcli.textures`) is sampled once, on
  the initial mesh's vertex positions, into fields ``tex:<name>:<value>`` carried like the mask; its
  painted ``d1``/``d2``/``angle`` replace the constants of ``growth`` per vertex and its painted
  ``intensity`` multiplies the weight. ``interpolate`` (:mod:`growcli.painting`) spreads values
  painted at a few points over the initial mesh by harmonic interpolation into the same fields
  (each value comes from one source: the schema refuses a texture and points painting the same).
  ``field`` (:mod:`growcli.procedural`) gives values as expressions of material variables: stored
  like a texture's (``field:<name>:<value>``) when they do not depend on ``t``, else evaluated at
  each step's midpoint; a ``time_offset`` or ``pace`` expression makes the window per vertex.

``frame_dir`` is the painted tangent direction of surfaces and of the global tensor growth: on the
initial mesh :func:`growcli.growth.tangent_frames` of the vertex normals (``+x`` on a flat sheet in
``z = 0``, the axis of a cylinder around ``z``), then carried with the surface: each
:meth:`ToolSet.log_metric` re-projects it into the current tangent planes and stores it back.

Events (``split``, ``stop``, ``start``) fire once each, in time order (list order at equal times).
A split replaces a spot by ``into`` spots named ``<name>.1 …``, with the parent's parameters, placed
``spread`` away from its anchor in its tangent plane at azimuths ``φ + 2πk/N + j_k`` from
:func:`growcli.growth.tangent_frames` of the anchor's normal (``φ`` uniform
in ``[0, 2π)``, jitter ``j_k`` uniform in ``±π/(2N)``, drawn from the run's generator), each anchored at
the closest surface point.

Rules (:mod:`growcli.rules`) drive spots through :meth:`ToolSet.split_spot` (given azimuths),
:meth:`ToolSet.spawn_curve` (a leaf curve around a spot's apex, built like ``around``) and per-spot
``params`` overrides (:meth:`ToolSet.spot_spec`); every spot carries its birth time, lineage,
heading and symbol in the state, so a resumed run goes on with the same tools.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import growth, procedural
from . import recipe as rc
from .geodesic import HeatSolver, closest_points, radial_directions
from .mesh import build_topology, edge_lengths, vertex_normals
from .surface import Surface

__all__ = [
    "KERNELS",
    "ToolSet",
    "kernel_weight",
    "effective_radius",
    "activation_integral",
    "mean_intensity",
    "selector_point",
    "region_mask",
    "around_points",
    "polyline_curvature",
    "sample_texture",
    "normalized_tangent_rate",
]

KERNELS = ("gaussian", "smooth", "linear", "constant")
_G1 = math.exp(-4.5)  # the gaussian at 3σ
MIN_NORMALIZED_RATE = 1e-3  # floor of a normalised dT (a strongly shrinking, tightly curved curve)
_CANDIDATES = 16  # nearest vertices whose faces are searched for a closest point during the run
_TOL = 1e-9  # relative tolerance on event times


# --------------------------------------------------------------------------------------------
# Kernels and activation
# --------------------------------------------------------------------------------------------


def kernel_weight(kind: str, x: np.ndarray) -> np.ndarray:
    """Falloff ``w(x)`` of normalised distance ``x = d / radius`` (see the module table).

    Parameters
    ----------
    kind : {"gaussian", "smooth", "linear", "constant"}
    x : (n,) float64
        ``>= 0``; ``inf`` (unreachable) gives 0.

    Returns
    -------
    w : (n,) float64 in [0, 1], 1 at ``x = 0``, 0 for ``x > 1``.
    """
    x = np.asarray(x, dtype=np.float64)
    inside = x <= 1.0
    xc = np.where(inside, x, 1.0)
    if kind == "constant":
        w = np.ones_like(xc)
    elif kind == "linear":
        w = 1.0 - xc
    elif kind == "smooth":
        w = 1.0 - 3.0 * xc**2 + 2.0 * xc**3
    elif kind == "gaussian":
        w = (np.exp(-4.5 * xc**2) - _G1) / (1.0 - _G1)
    else:
        raise NotImplementedError(f"kernel {kind!r} not supported yet (expected one of {', '.join(KERNELS)})")
    return np.where(inside, w, 0.0)


def effective_radius(kind: str, radius: float) -> float:
    """``r_eff = ∫₀^∞ w(d) dd / w(0)`` of a kernel of the given radius (the normalisation's length)."""
    if kind == "constant":
        return float(radius)
    if kind in ("linear", "smooth"):
        return 0.5 * radius
    if kind == "gaussian":
        integral = math.sqrt(math.pi / 4.5) / 2.0 * math.erf(math.sqrt(4.5))
        return radius * (integral - _G1) / (1.0 - _G1)
    raise NotImplementedError(f"kernel {kind!r} not supported yet (expected one of {', '.join(KERNELS)})")


def activation_integral(act: rc.Window | rc.Keys, t: np.ndarray) -> np.ndarray:
    """``A(t) = ∫₀ᵗ I(τ) dτ`` of an activation curve, exactly.

    ``Window``: ``I = 1`` on ``[start, start + duration)``. ``Keys``: constant before the first and
    after the last key; between keys ``v_k + (v_{k+1} − v_k) g(s)``, ``s`` the fraction of the
    interval, ``g(s) = s`` (linear), ``3s² − 2s³`` (smooth) or ``0`` (step: hold the previous key).

    Parameters
    ----------
    act : recipe.Window or recipe.Keys
    t : float or (n,) float64 (may be ``inf`` for a window with an end)

    Returns
    -------
    A : same shape as ``t``
    """
    t = np.asarray(t, dtype=np.float64)
    if isinstance(act, rc.Window):
        end = np.inf if act.duration is None else act.duration
        with np.errstate(invalid="ignore"):
            return np.clip(t - act.start, 0.0, end)
    if not isinstance(act, rc.Keys):
        raise NotImplementedError(f"activation {type(act).__name__} not supported yet")
    kt = np.array([k[0] for k in act.keys], dtype=np.float64)
    kv = np.array([k[1] for k in act.keys], dtype=np.float64)
    mean_g, G = {
        "linear": (0.5, lambda s: 0.5 * s * s),
        "smooth": (0.5, lambda s: s**3 - 0.5 * s**4),
        "step": (0.0, lambda s: 0.0 * s),
    }[act.interpolation]
    h = np.diff(kt)
    dv = np.diff(kv)
    C = np.concatenate([[kv[0] * kt[0]], kv[0] * kt[0] + np.cumsum(h * (kv[:-1] + dv * mean_g))])
    k = np.clip(np.searchsorted(kt, t, side="right") - 1, 0, max(len(kt) - 2, 0))
    before = t < kt[0]
    after = t >= kt[-1]
    out = np.zeros_like(t)
    if len(kt) > 1:
        s = np.clip((t - kt[k]) / h[k], 0.0, 1.0)
        out = C[k] + h[k] * (kv[k] * s + dv[k] * G(s))
    with np.errstate(invalid="ignore"):
        out = np.where(before, kv[0] * t, out)
        out = np.where(after, C[-1] + kv[-1] * (t - kt[-1]), out)
    return out


def mean_intensity(act: rc.Window | rc.Keys, t: float, dt: float, start=-np.inf, end=np.inf) -> np.ndarray:
    """Mean of ``I`` over ``[t, t + dt]``, counting only the part inside ``[start, end)``.

    Parameters
    ----------
    act : recipe.Window or recipe.Keys
    t, dt : float
        The interval; ``dt > 0``.
    start, end : float or (n,) float64
        A per-vertex growth window (``t0`` and ``t0 + 1/pace``).

    Returns
    -------
    float or (n,) float64
    """
    if not dt > 0:
        raise ValueError(f"the interval must have dt > 0, got {dt}")
    lo = np.maximum(t, start)
    hi = np.minimum(t + dt, end)
    ok = hi > lo
    lo_, hi_ = np.where(ok, lo, t), np.where(ok, hi, t)
    return np.where(ok, np.maximum(activation_integral(act, hi_) - activation_integral(act, lo_), 0.0) / dt, 0.0)


# --------------------------------------------------------------------------------------------
# Selectors and regions (on the initial mesh)
# --------------------------------------------------------------------------------------------


def _vertex_point(F: np.ndarray, v: int) -> tuple[int, np.ndarray]:
    """A vertex as a surface point: its lowest-index face, one-hot barycentrics."""
    rows, cols = np.nonzero(F == v)
    if len(rows) == 0:
        raise ValueError(f"vertex {v} is in no face")
    i = int(np.argmin(rows))
    b = np.zeros(3)
    b[cols[i]] = 1.0
    return int(rows[i]), b


def _apex_vertex(V: np.ndarray, direction) -> int:
    d = np.asarray(direction, dtype=np.float64)
    return int(np.argmax(V @ (d / np.linalg.norm(d))))  # first of equals


def selector_point(sel, V: np.ndarray, F: np.ndarray, where: str = "selector") -> tuple[int, np.ndarray]:
    """Resolve a selector to a surface point ``(face, (3,) barycentrics)``.

    ``point``: the closest surface point; ``apex``: the vertex furthest along the direction (lowest
    index among equals); ``vertex``: that vertex. ``where`` (the recipe path) prefixes errors.
    """
    if isinstance(sel, rc.PointSel):
        f, b = closest_points(V, F, np.asarray(sel.point)[None])
        return int(f[0]), b[0]
    if isinstance(sel, rc.ApexSel):
        return _vertex_point(F, _apex_vertex(V, sel.apex))
    if isinstance(sel, rc.VertexSel):
        if sel.vertex >= len(V):
            raise ValueError(f"{where}.vertex: vertex {sel.vertex} does not exist (the mesh has {len(V)} vertices)")
        return _vertex_point(F, sel.vertex)
    raise NotImplementedError(f"{where}: selector {type(sel).__name__} not supported yet")


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def region_mask(region, V: np.ndarray, F: np.ndarray, where: str = "region",
                uv: np.ndarray | None = None) -> np.ndarray:
    """``(n,) bool`` vertices of a region (docs/recipes.md, "Selectors and regions"), or for a ``mask``
    region ``(n,) float64`` in [0, 1] (:func:`growcli.textures.mask_values`; ``uv`` the mesh's UVs,
    for its ``uv`` projection). Constraints select where it is ``>= 0.5``.

    ``boundary`` and ``near`` use the geodesic (heat) distance; ``sector`` angles are measured around
    the axis through the origin from the ``+x`` side (``+y`` if the axis is ``x``), counter-clockwise
    seen from the axis tip; a vertex is in if it is within ``width/2`` of one of the ``repeat``
    centres ``center + 360 k / repeat``.
    """
    n = len(V)
    if isinstance(region, rc.AllRegion):
        return np.ones(n, dtype=bool)
    if isinstance(region, rc.BoundaryRegion):
        bd = build_topology(F, n).boundary_vertices
        if not bd.any():
            raise ValueError(f"{where}.boundary: the mesh is closed (it has no boundary to measure from)")
        pts = [_vertex_point(F, int(v)) for v in np.flatnonzero(bd)]
        d = HeatSolver(V, F).distance([p[0] for p in pts], [p[1] for p in pts], union=True)
        return d <= region.boundary.within
    if isinstance(region, rc.HeightRegion):
        band = region.height
        c = V @ _unit(band.axis)
        lo = -np.inf if band.min is None else band.min
        hi = np.inf if band.max is None else band.max
        return (c >= lo) & (c <= hi)
    if isinstance(region, rc.SectorRegion):
        sec = region.sector
        a = _unit(sec.axis)
        ref = np.array([0.0, 1.0, 0.0]) if abs(a[0]) > 1 - 1e-9 else np.array([1.0, 0.0, 0.0])
        e1 = _unit(ref - (ref @ a) * a)
        e2 = np.cross(a, e1)
        phi = np.degrees(np.arctan2(V @ e2, V @ e1))
        centres = sec.center + 360.0 * np.arange(sec.repeat) / sec.repeat
        off = np.abs((phi[:, None] - centres[None, :] + 180.0) % 360.0 - 180.0)
        return off.min(axis=1) <= sec.width / 2.0
    if isinstance(region, rc.SphereRegion):
        return np.linalg.norm(V - np.asarray(region.sphere.center), axis=1) <= region.sphere.radius
    if isinstance(region, rc.BoxRegion):
        half = 0.5 * np.asarray(region.box.size)
        return np.all(np.abs(V - np.asarray(region.box.center)) <= half, axis=1)
    if isinstance(region, rc.VerticesRegion):
        ids = np.asarray(region.vertices, dtype=np.int64)
        if ids.max() >= n:
            raise ValueError(f"{where}.vertices: vertex {int(ids.max())} does not exist (the mesh has {n} vertices)")
        mask = np.zeros(n, dtype=bool)
        mask[ids] = True
        return mask
    if isinstance(region, rc.NearRegion):
        f, b = selector_point(region.near.at, V, F, f"{where}.near.at")
        return HeatSolver(V, F).distance([f], [b])[0] <= region.near.radius
    if isinstance(region, rc.MaskRegion):
        from . import textures

        return _sampled(textures.mask_values, region.mask, V, uv, f"{where}.mask")
    raise NotImplementedError(f"{where}: region {type(region).__name__} not supported yet")


# --------------------------------------------------------------------------------------------
# Curves
# --------------------------------------------------------------------------------------------


def _point_normals(V: np.ndarray, F: np.ndarray, face: np.ndarray, bary: np.ndarray,
                   VN: np.ndarray | None = None) -> np.ndarray:
    """``(p, 3)`` unit normals at surface points: barycentric blend of the vertex normals."""
    VN = vertex_normals(V, F) if VN is None else VN
    N = np.einsum("pi,pij->pj", bary, VN[F[face]])
    return N / np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-300)


def around_points(around: rc.Around, closed: bool, V: np.ndarray, F: np.ndarray,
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
    apex = _apex_vertex(V, around.apex)
    return around_vertex_points(apex, around.distance, around.arc, around.heading, around.plane, closed, V, F, where)


def around_vertex_points(apex: int, distance: float, arc: float, heading: float, plane: str, closed: bool,
                         V: np.ndarray, F: np.ndarray, where: str = "around") -> tuple[np.ndarray, np.ndarray]:
    """:func:`around_points` around a given apex vertex (the fields of ``recipe.Around`` spelt out)."""
    fa, ba = _vertex_point(F, apex)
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
    return closest_points(V, F, Q, candidates=_CANDIDATES)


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
    sf, sb = closest_points(V, F, np.vstack([X, P[-1:]]) if not closed else X, candidates=_CANDIDATES)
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


# --------------------------------------------------------------------------------------------
# The tool set
# --------------------------------------------------------------------------------------------


@dataclass
class _LiveSpot:
    name: str
    root: str  # the recipe spot whose parameters it has (itself, or the ancestor it split from)
    anchor: int
    enabled: bool
    # For the rules (growcli/rules.py): when it was created (its age is t - born), its lineage
    # (recipe tool index, then the child index of every split from that root; depth = len - 1), the
    # heading (degrees) its next split or leaf is turned by, its symbol (None: root), per-spot
    # overrides of the root's spot parameters, and the rule engine's own per-spot state.
    born: float = 0.0
    lineage: tuple[int, ...] = ()
    heading: float = 0.0
    symbol: str | None = None
    params: dict = field(default_factory=dict)
    rule_state: dict = field(default_factory=dict)

    @property
    def depth(self) -> int:
        return max(len(self.lineage) - 1, 0)


@dataclass
class _LiveCurve:
    name: str
    anchors: list[int]
    enabled: bool
    spec: dict | None = None  # a curve spawned by a rule: its recipe.Curve fields (JSON), else the recipe's


@dataclass
class _LiveSurface:
    name: str
    enabled: bool

    @property
    def field(self) -> str:
        return f"mask:{self.name}"


def _texture_fields(body: rc.Surface, V: np.ndarray, uv: np.ndarray | None, where: str) -> dict[str, np.ndarray]:
    """The ``tex:<name>:<value>`` fields of a surface tool's texture, sampled on the initial mesh."""
    from . import textures

    values = _sampled(textures.vertex_values, body.texture, V, uv, where)
    if any(np.any(values[k] <= 0) for k in ("d1", "d2") if k in values):
        raise ValueError(f"{where}.channels: a painted expansion factor is <= 0 (expected a range > 0)")
    return {textures.field_name(body.name, k): v for k, v in values.items()}


def _sampled(fn, spec: rc.ImageProjection, V: np.ndarray, uv: np.ndarray | None, where: str):
    """``fn(spec, V, uv)`` (a :mod:`growcli.textures` sampler), its errors prefixed with ``where``."""
    from . import textures

    problem = textures.uv_problem(uv) if spec.projection == "uv" else None
    if problem:
        raise ValueError(f"{where}.projection: {problem}")
    try:
        return fn(spec, V, uv)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from e


def _interpolated_fields(body: rc.Surface, V: np.ndarray, F: np.ndarray, fields: dict, where: str) -> dict:
    """The ``tex:<name>:<value>`` fields of a surface tool's ``interpolate`` (:mod:`growcli.painting`),
    spread on the initial mesh from the nearest vertex of each painted point."""
    from . import painting, textures

    pts = body.interpolate.points
    seen: dict[int, int] = {}
    vertices = []
    for j, p in enumerate(pts):
        f, b = selector_point(p.at, V, F, f"{where}.points.{j}.at")
        v = int(F[f, int(np.argmax(b))])
        if v in seen:
            raise ValueError(f"{where}.points.{j}.at: lands on vertex {v}, like points.{seen[v]} (paint points at "
                             "least an edge apart)")
        seen[v] = j
        vertices.append(v)
    values = {k: np.array([getattr(p, k) for p in pts], dtype=np.float64) for k in body.interpolate.painted()}
    N = vertex_normals(V, F)
    try:
        out = painting.painted_fields(V, F, N, fields["frame_dir"], np.array(vertices), values)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from e
    return {textures.field_name(body.name, k): v for k, v in out.items()}


def _not_supported(where: str, what: str):
    raise NotImplementedError(f"{where}: {what} not supported yet")


class ToolSet:
    """The growth tools of a recipe, their anchors and their event-driven state.

    Build with :meth:`from_recipe` (on the initial surface), or :meth:`restore` from :meth:`state`.
    Per-vertex data (masks, the painted frame) lives in ``Surface.fields`` and anchors in
    ``Surface.anchor_face/anchor_bary``, so remeshing carries them; the ToolSet itself holds only
    indices, names and flags.
    """

    STATE_VERSION = 1

    def __init__(self, recipe: rc.Recipe, spots: list[_LiveSpot], curves: list[_LiveCurve],
                 surfaces: list[_LiveSurface], fired: set[int], last: tuple[float, float] | None):
        self.recipe = recipe
        self._specs = {rc.tool_body(t).name: rc.tool_body(t) for t in recipe.tools}
        self._paths = {rc.tool_body(t).name: f"tools.{i}.{rc.tool_kind(t)}" for i, t in enumerate(recipe.tools)}
        self.spots = spots
        self.curves = curves
        self.surfaces = surfaces
        self._spot_specs: dict[str, rc.Spot] = {}  # cache of spot_spec
        self.fired = set(fired)
        self.last = last
        self._check_supported()
        for c in curves:  # leaves spawned by rules (validated as recipe curves; no recipe path)
            if c.spec is not None:
                self._specs[c.name] = rc.Curve.model_validate(c.spec)
        # events in firing order: time, then list order
        self._events = sorted(range(len(recipe.events)), key=lambda i: (recipe.events[i].at, i))

    # ---- construction ----------------------------------------------------------------------

    def _check_supported(self) -> None:
        for name, spec in self._specs.items():
            where = self._paths[name]
            if getattr(spec, "kernel", "gaussian") not in KERNELS:
                _not_supported(f"{where}.kernel", f"kernel {spec.kernel!r} is")
            if isinstance(spec, rc.Surface) and spec.rigid:
                # rigidity (growth suppression and stiffness) is a material property for the whole run
                if not (isinstance(spec.activation, rc.Window) and spec.activation.start == 0
                        and spec.activation.duration is None):
                    _not_supported(f"{where}.activation", "an activation curve on a rigid surface is")
                if spec.time_offset != 0 or spec.pace is not None:
                    _not_supported(f"{where}.time_offset", "a time window (time_offset, pace) on a rigid surface is")
                if spec.intensity != 1:
                    _not_supported(f"{where}.intensity", "a partial intensity on a rigid surface is")

    @classmethod
    def from_recipe(cls, recipe: rc.Recipe, surface: Surface) -> tuple["ToolSet", Surface]:
        """Resolve every tool on the **initial** surface.

        Spot and curve anchors are appended to ``surface.anchor_face/anchor_bary`` (after any already
        there); surface regions become ``mask:<name>`` fields; ``frame_dir`` is added when a surface
        tool or a tensor ``growth`` needs a painted direction.

        Returns
        -------
        ToolSet, Surface
            The new surface shares ``V``, ``F`` and the reference state with ``surface``.

        Raises
        ------
        ValueError
            A selector or region that does not fit the mesh (vertex out of range, boundary band on a
            closed mesh, ``around`` circle larger than the surface), message prefixed with the field path.
        NotImplementedError
            A recipe field this module does not implement, with its path.
        """
        V, F = surface.V, surface.F
        faces = [np.asarray(surface.anchor_face, dtype=np.int64)]
        barys = [np.asarray(surface.anchor_bary, dtype=np.float64).reshape(-1, 3)]
        count = len(faces[0])
        fields = dict(surface.fields)
        spots, curves, surfaces = [], [], []

        def add(f, b) -> list[int]:
            nonlocal count
            f = np.atleast_1d(np.asarray(f, dtype=np.int64))
            b = np.asarray(b, dtype=np.float64).reshape(-1, 3)
            faces.append(f)
            barys.append(b)
            ids = list(range(count, count + len(f)))
            count += len(f)
            return ids

        need_frame = isinstance(recipe.growth, rc.TensorGrowth)
        for i, entry in enumerate(recipe.tools):
            kind, body = rc.tool_kind(entry), rc.tool_body(entry)
            where = f"tools.{i}.{kind}"
            if kind == "spot":
                f, b = selector_point(body.at, V, F, f"{where}.at")
                spots.append(_LiveSpot(body.name, body.name, add(f, b)[0], body.enabled, lineage=(i,)))
            elif kind == "curve":
                if body.points is not None:
                    pts = [selector_point(s, V, F, f"{where}.points.{j}") for j, s in enumerate(body.points)]
                    ids = add([p[0] for p in pts], [p[1] for p in pts])
                else:
                    ids = add(*around_points(body.around, body.closed, V, F, f"{where}.around"))
                curves.append(_LiveCurve(body.name, ids, body.enabled))
            elif kind == "surface":
                live = _LiveSurface(body.name, body.enabled)
                fields[live.field] = region_mask(body.region, V, F, f"{where}.region",
                                                 fields.get("uv")).astype(np.float64)
                if body.texture is not None:
                    fields.update(_texture_fields(body, V, fields.get("uv"), f"{where}.texture"))
                if body.interpolate is not None:
                    if "frame_dir" not in fields:  # the painted frame the interpolated angles refer to
                        fields["frame_dir"] = growth.tangent_frames(vertex_normals(V, F))
                    fields.update(_interpolated_fields(body, V, F, fields, f"{where}.interpolate"))
                if body.field is not None:  # expressions: stored values or material variables
                    fields.update(procedural.setup(body, recipe, V, F, fields, fields[live.field], where))
                surfaces.append(live)
                need_frame = True
            else:
                _not_supported(where, f"tool kind {kind!r} is")
        if need_frame and "frame_dir" not in fields:
            fields["frame_dir"] = growth.tangent_frames(vertex_normals(V, F))
        out = surface.with_(fields=fields, anchor_face=np.concatenate(faces), anchor_bary=np.concatenate(barys))
        return cls(recipe, spots, curves, surfaces, set(), None), out

    # ---- state -----------------------------------------------------------------------------

    def state(self) -> dict:
        """JSON-able state: live tools (split children included), flags, fired events, last interval."""
        return {
            "version": self.STATE_VERSION,
            "spots": [{"name": s.name, "root": s.root, "anchor": s.anchor, "enabled": s.enabled, "born": s.born,
                       "lineage": list(s.lineage), "heading": s.heading, "symbol": s.symbol, "params": s.params,
                       "rule_state": s.rule_state} for s in self.spots],
            "curves": [{"name": c.name, "anchors": list(c.anchors), "enabled": c.enabled,
                        **({"spec": c.spec} if c.spec is not None else {})} for c in self.curves],
            "surfaces": [{"name": s.name, "enabled": s.enabled} for s in self.surfaces],
            "fired": sorted(self.fired),
            "last": None if self.last is None else [float(self.last[0]), float(self.last[1])],
        }

    @classmethod
    def restore(cls, recipe: rc.Recipe, state: dict) -> "ToolSet":
        """The ToolSet :meth:`state` described, for the same recipe (the surface comes from the checkpoint)."""
        if state.get("version") != cls.STATE_VERSION:
            raise ValueError(f"tool state version {state.get('version')!r} (expected {cls.STATE_VERSION})")
        names = {rc.tool_body(t).name for t in recipe.tools}
        for s in state["spots"]:
            if s["root"] not in names:
                raise ValueError(f"tool state refers to spot {s['root']!r}, which the recipe does not define")
        # the rule fields are absent from states written before rules existed
        spots = [_LiveSpot(s["name"], s["root"], int(s["anchor"]), bool(s["enabled"]), float(s.get("born", 0.0)),
                           tuple(int(k) for k in s.get("lineage", ())), float(s.get("heading", 0.0)),
                           s.get("symbol"), dict(s.get("params", {})), dict(s.get("rule_state", {})))
                 for s in state["spots"]]
        curves = [_LiveCurve(c["name"], [int(a) for a in c["anchors"]], bool(c["enabled"]), c.get("spec"))
                  for c in state["curves"]]
        surfaces = [_LiveSurface(s["name"], bool(s["enabled"])) for s in state["surfaces"]]
        last = None if state["last"] is None else (float(state["last"][0]), float(state["last"][1]))
        return cls(recipe, spots, curves, surfaces, {int(i) for i in state["fired"]}, last)

    # ---- growth field ----------------------------------------------------------------------

    def log_metric(self, surface: Surface, t: float, dt: float) -> np.ndarray:
        """The growth field for ``[t, t + dt]``: ``(n, 3, 3)`` log metric per unit time.

        Intensities are averaged exactly over the interval (module notes). Also re-projects
        ``surface.fields["frame_dir"]`` into the current tangent planes (the carried painted frame)
        and remembers the interval for :meth:`fields`.
        """
        logM, frame = self._compute(surface, t, dt)
        if frame is not None:
            surface.fields["frame_dir"] = frame
        self.last = (float(t), float(dt))
        return logM

    def _compute(self, surface: Surface, t: float, dt: float) -> tuple[np.ndarray, np.ndarray | None]:
        V, F = surface.V, surface.F
        n = len(V)
        N = vertex_normals(V, F)
        logM = np.zeros((n, 3, 3))
        frame = None
        if "frame_dir" in surface.fields:
            fd = np.asarray(surface.fields["frame_dir"], dtype=np.float64)
            fd = fd - np.einsum("ij,ij->i", fd, N)[:, None] * N
            norm = np.linalg.norm(fd, axis=1, keepdims=True)
            # a direction that fell onto the normal (the surface turned by 90° in one step) restarts
            frame = np.where(norm > 1e-6, fd / np.where(norm > 1e-6, norm, 1.0), growth.tangent_frames(N))
        g = self.recipe.growth
        if frame is None and (self.surfaces or isinstance(g, rc.TensorGrowth)):
            frame = growth.tangent_frames(N)  # a surface built without from_recipe's frame_dir
        if isinstance(g, rc.UniformGrowth):
            logM += growth.uniform_log_tensor(N, g.uniform)
        elif isinstance(g, rc.TensorGrowth):
            logM += growth.log_tensor(g.d1, g.d2, np.radians(g.angle), frame, N)
        elif g is not None:
            _not_supported("growth", f"growth {type(g).__name__} is")

        solver: HeatSolver | None = None

        def heat() -> HeatSolver:
            nonlocal solver
            if solver is None:
                solver = HeatSolver(V, F)
            return solver

        t_mid = t + 0.5 * dt
        # spots: one heat factorisation for all of them, one solve per spot
        active = []
        for s in self.spots:
            spec = self.spot_spec(s)
            a = float(mean_intensity(spec.activation, t, dt)) if s.enabled else 0.0
            if a > 0:
                active.append((s, spec, a))
        if active:
            anchors = np.array([s.anchor for s, _, _ in active])
            D = heat().distance(surface.anchor_face[anchors], surface.anchor_bary[anchors])
            for (s, spec, a), d in zip(active, D):
                w = kernel_weight(spec.kernel, d / spec.radius) * a
                idx = np.flatnonzero(w > 0)
                if len(idx) == 0:
                    continue
                # an isotropic tensor ignores its frame: skip the gradient
                if spec.growth.d1 == spec.growth.d2:
                    R = np.zeros_like(V)
                elif spec.frame is None:
                    R = radial_directions(V, F, d)
                else:  # log_tensor projects it into each tangent plane
                    R = np.broadcast_to(_unit(spec.frame), V.shape)
                ang = np.radians(spec.growth.angle + spec.twist * t_mid)
                logM[idx] += growth.log_tensor(spec.growth.d1, spec.growth.d2, ang, R[idx], N[idx], w[idx])
        # curves
        h = None
        for c in self.curves:
            spec = self._specs[c.name]
            if not c.enabled:
                continue
            if spec.time_offset is None and spec.pace is None and float(mean_intensity(spec.activation, t, dt)) == 0:
                continue
            if h is None:
                h = float(edge_lengths(V, surface.topo.E).mean())
            fr = _curve_frame(V, F, surface.anchor_face[c.anchors], surface.anchor_bary[c.anchors],
                              bool(spec.closed), spec.radius, heat(), h)
            if len(fr.idx) == 0:
                continue
            p = len(c.anchors)
            t0 = np.zeros(len(fr.idx))
            if spec.time_offset is not None:
                t0 = sample_texture(spec.time_offset, fr.u, p, spec.closed)
            end = np.full(len(fr.idx), np.inf)
            if spec.pace is not None:
                end = t0 + 1.0 / sample_texture(spec.pace, fr.u, p, spec.closed)
            w = kernel_weight(spec.kernel, fr.dist / spec.radius) * mean_intensity(spec.activation, t, dt, t0, end)
            if spec.intensity is not None:
                w = w * sample_texture(spec.intensity, fr.u, p, spec.closed)
            keep = w > 0
            if not keep.any():
                continue
            if spec.normalize is not None:
                dT = normalized_tangent_rate(spec.d_normal, fr.kappa[keep], effective_radius(spec.kernel, spec.radius),
                                             spec.normalize.factor)
            else:
                dT = spec.d_tangent
            idx = fr.idx[keep]
            logM[idx] += growth.log_tensor(dT, spec.d_normal, 0.0, fr.tangent[keep], N[idx], w[keep])
        # surfaces
        rigid = np.zeros(n)
        for s in self.surfaces:
            spec = self._specs[s.name]
            if not s.enabled:
                continue
            mask = np.asarray(surface.fields[s.field], dtype=np.float64)
            if spec.rigid:
                rigid = np.maximum(rigid, mask)
                continue
            end = np.inf if spec.pace is None else spec.time_offset + 1.0 / spec.pace
            a = float(mean_intensity(spec.activation, t, dt, spec.time_offset, end)) * spec.intensity
            computed = {}
            if spec.field is not None:  # expressions (growcli/procedural.py), at the step's midpoint
                computed = procedural.values(spec, self.recipe.seed, surface.fields, mask, t + 0.5 * dt,
                                             self._paths[s.name])
                if "time_offset" in computed or "pace" in computed:  # a per-vertex window: `a` is (n,)
                    t0, pace = computed.pop("time_offset", spec.time_offset), computed.pop("pace", spec.pace)
                    end = np.inf if pace is None else t0 + 1.0 / pace
                    a = mean_intensity(spec.activation, t, dt, t0, end) * spec.intensity
            if spec.texture is None and spec.interpolate is None and spec.field is None:
                idx = np.flatnonzero(mask * a > 0)
                if len(idx):
                    gg = spec.growth
                    logM[idx] += growth.log_tensor(gg.d1, gg.d2, np.radians(gg.angle), frame[idx], N[idx],
                                                   mask[idx] * a)
                continue
            # painted values (a texture's channels, interpolated points) replace the constants
            gg = spec.growth or rc.TensorGrowth(d1=1.0, d2=1.0)
            tex = {k: surface.fields.get(f"tex:{s.name}:{k}") for k in ("d1", "d2", "angle", "intensity")}
            tex.update(computed)
            w = mask * a
            if tex["intensity"] is not None:
                w = w * np.asarray(tex["intensity"], dtype=np.float64)
            idx = np.flatnonzero(w > 0)
            if len(idx):
                def value(k: str, const: float):
                    return const if tex[k] is None else np.asarray(tex[k], dtype=np.float64)[idx]

                d1, d2 = value("d1", gg.d1), value("d2", gg.d2)
                ang = np.radians(value("angle", gg.angle))
                logM[idx] += growth.log_tensor(d1, d2, ang, frame[idx], N[idx], w[idx])
        if rigid.any():
            logM *= (1.0 - rigid)[:, None, None]
        return logM, frame

    def fields(self, surface: Surface) -> dict[str, np.ndarray]:
        """Per-vertex output attributes on ``surface``.

        ``growth``: mean linear growth rate ``exp(tr(logM) / 4) − 1`` per unit time (``√(d1 d2) − 1``
        for one tool at full weight) of the last interval given to :meth:`log_metric` (zeros before).
        """
        if self.last is None:
            return {"growth": np.zeros(len(surface.V))}
        logM, _ = self._compute(surface, *self.last)
        return {"growth": np.exp(np.trace(logM, axis1=1, axis2=2) / 4.0) - 1.0}

    def stiffness(self, surface: Surface) -> np.ndarray | None:
        """``(n,)`` stiffness multiplier, ``Π (1 + mask · (stiffness − 1))`` over enabled surface
        tools; ``None`` when every multiplier is 1."""
        out = None
        for s in self.surfaces:
            spec = self._specs[s.name]
            if not s.enabled or spec.stiffness == 1.0:
                continue
            m = 1.0 + np.asarray(surface.fields[s.field], dtype=np.float64) * (spec.stiffness - 1.0)
            out = m if out is None else out * m
        return out

    # ---- events ----------------------------------------------------------------------------

    def _find(self, name: str):
        for group in (self.spots, self.curves, self.surfaces):
            for item in group:
                if item.name == name:
                    return item
        raise ValueError(f"no tool named {name!r} exists now")

    def apply_events(self, surface: Surface, t0: float, t1: float, rng: np.random.Generator) -> list[dict]:
        """Fire the events due by ``t1`` (``at <= t1``, up to rounding) not fired yet, in time order.

        For a loop that calls it once per step with ``(t, t + dt]`` this fires exactly the events
        with ``t0 < at <= t1`` (and those at 0 on the first call). Splits append their children's
        anchors to ``surface.anchor_face/anchor_bary`` **in place** and draw from ``rng``.

        Returns
        -------
        list of dict
            One JSON-able record per event: ``{"t", "event", "tool", ...}`` (splits add
            ``children``, ``anchors`` and ``points``).
        """
        records = []
        tol = _TOL * max(1.0, abs(t1))
        for i in self._events:
            ev = self.recipe.events[i]
            if i in self.fired or ev.at > t1 + tol:
                continue
            self.fired.add(i)
            action = rc.event_action(ev)
            body = getattr(ev, action)
            item = self._find(body.tool)
            rec = {"t": float(ev.at), "event": action, "tool": body.tool}
            if action in ("stop", "start"):
                item.enabled = action == "start"
            elif action == "split":
                if not isinstance(item, _LiveSpot):
                    raise ValueError(f"events.{i}.split.tool: only spots split, and {body.tool!r} is not one")
                rec.update(self._split(surface, item, body.into, body.spread, rng, float(ev.at)))
            records.append(rec)
        return records

    def _split(self, surface: Surface, spot: _LiveSpot, into: int, spread: float, rng: np.random.Generator,
               t: float = 0.0) -> dict:
        phase = rng.uniform(0.0, 2.0 * np.pi)
        jitter = rng.uniform(-0.5, 0.5, into) * (np.pi / into)
        phi = phase + 2.0 * np.pi * np.arange(into) / into + jitter
        return self.split_spot(surface, spot, phi, spread, t)

    def split_spot(self, surface: Surface, spot: _LiveSpot, phi: np.ndarray, spread: float, t: float,
                   heading: float | None = None) -> dict:
        """Replace ``spot`` by one child per azimuth ``phi`` (radians from the anchor's
        :func:`growcli.growth.tangent_frames` direction), ``spread`` away from its anchor.

        Children are named ``<name>.1 …``, keep the parent's symbol, parameters and enabled flag,
        extend its lineage by their index, are born at ``t`` and take ``heading`` (degrees; default
        the parent's). Appends their anchors to ``surface`` in place; returns the split's record.
        """
        V, F = surface.V, surface.F
        into = len(phi)
        f0, b0 = surface.anchor_face[spot.anchor], surface.anchor_bary[spot.anchor]
        P = b0 @ V[F[f0]]
        n = _point_normals(V, F, np.array([f0]), b0[None])[0]
        e1 = growth.tangent_frames(n[None])[0]
        e2 = np.cross(n, e1)
        Q = P + spread * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
        faces, barys = closest_points(V, F, Q, candidates=_CANDIDATES)
        first = len(surface.anchor_face)
        surface.anchor_face = np.concatenate([surface.anchor_face, faces])
        surface.anchor_bary = np.concatenate([surface.anchor_bary, barys])
        children = [_LiveSpot(f"{spot.name}.{k + 1}", spot.root, first + k, spot.enabled, float(t),
                              (*spot.lineage, k), spot.heading if heading is None else float(heading), spot.symbol,
                              dict(spot.params)) for k in range(into)]
        at = self.spots.index(spot)
        self.spots[at:at + 1] = children
        pts = np.einsum("pi,pij->pj", barys, V[F[faces]])
        return {"children": [c.name for c in children], "anchors": [c.anchor for c in children],
                "points": pts.tolist()}

    # ---- rules (growcli/rules.py) ------------------------------------------------------------

    def spot_spec(self, spot: _LiveSpot) -> rc.Spot:
        """The spot parameters ``spot`` grows with: its root's, with ``spot.params`` overriding
        (``growth``, ``radius``, ``twist``: what a rule's ``set`` changes)."""
        if not spot.params:
            return self._specs[spot.root]
        key = f"{spot.root}|{sorted(spot.params.items())!r}"
        spec = self._spot_specs.get(key)
        if spec is None:
            base = self._specs[spot.root].model_dump()
            spec = self._spot_specs[key] = rc.Spot.model_validate({**base, **spot.params})
        return spec

    def spot_point(self, surface: Surface, spot: _LiveSpot) -> tuple[np.ndarray, np.ndarray]:
        """``(position (3,), unit normal (3,))`` of a spot's anchor on ``surface``."""
        f, b = surface.anchor_face[spot.anchor], surface.anchor_bary[spot.anchor]
        P = b @ surface.V[surface.F[f]]
        return P, _point_normals(surface.V, surface.F, np.array([f]), b[None])[0]

    def spawn_curve(self, surface: Surface, spot: _LiveSpot, spec: dict, distance: float, arc: float,
                    heading: float, plane: str, where: str = "spawn") -> dict:
        """Add a hot curve around the apex vertex nearest ``spot``'s anchor, as :func:`around_points`
        builds one (geodesic circle of radius ``distance``, ``arc`` degrees centred on ``heading``).

        ``spec`` holds the curve's growth fields (``recipe.Curve`` minus ``name``, ``points``,
        ``around``, ``closed``); the curve is named ``<spot>.<spec name><k>`` and its spec is kept in
        the state. Appends its anchors to ``surface`` in place; returns the record.

        Raises
        ------
        ValueError
            The circle does not fit on the mesh.
        """
        V, F = surface.V, surface.F
        f0, b0 = surface.anchor_face[spot.anchor], surface.anchor_bary[spot.anchor]
        apex = int(F[f0, int(np.argmax(b0))])
        closed = arc >= 360.0
        faces, barys = around_vertex_points(apex, distance, arc, heading, plane, closed, V, F, where)
        base = spec.get("name", "curve")
        taken = {c.name for c in self.curves}
        k = 1
        while f"{spot.name}.{base}{k}" in taken:
            k += 1
        name = f"{spot.name}.{base}{k}"
        nrm = vertex_normals(V, F)[apex]
        full = {**spec, "name": name, "closed": closed,
                "around": {"apex": [float(x) for x in nrm], "distance": float(distance), "arc": float(arc),
                           "heading": float(heading), "plane": plane}}
        self._specs[name] = rc.Curve.model_validate(full)
        first = len(surface.anchor_face)
        surface.anchor_face = np.concatenate([surface.anchor_face, faces])
        surface.anchor_bary = np.concatenate([surface.anchor_bary, barys])
        curve = _LiveCurve(name, list(range(first, first + len(faces))), True, self._specs[name].model_dump(mode="json"))
        self.curves.append(curve)
        return {"curve": name, "anchors": len(faces)}
