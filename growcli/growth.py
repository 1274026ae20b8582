"""Growth of the reference state: expansion tensors in log space, edge growth, plasticity.

A growth field is a per-vertex *log metric* ``logM : (n, 3, 3)``, a symmetric tensor in ambient
coordinates acting in the vertex's tangent plane. A tool with ``(d1, d2, angle)`` and weight ``w``
contributes ``w · (2 log d1 · a aᵀ + 2 log d2 · b bᵀ)`` (``a`` at ``angle`` from the tool's frame
direction, ``b = n × a``); tools at one vertex add. Over ``Δt`` the metric is ``exp(Δt · logM)``: this
is the paper's ``G^(t_j − t_i)`` and stays SPD under any blend. Growth never moves vertices.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .mesh import Topology, vertex_normals


def tangent_frames(N: np.ndarray) -> np.ndarray:
    """``(n, 3)`` a deterministic unit tangent per unit normal ``N : (n, 3)`` (a reference direction)."""
    # Project the world axis least aligned with the normal: never degenerate.
    axis = np.eye(3)[np.argmin(np.abs(N), axis=1)]
    T = axis - np.einsum("ij,ij->i", axis, N)[:, None] * N
    return T / np.linalg.norm(T, axis=1, keepdims=True)


def axis_frames(N: np.ndarray, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
    """``(n, 3)`` unit tangents along ``axis`` projected into each tangent plane of ``N : (n, 3)``.

    The field is as smooth as the normals: on a surface of revolution about ``axis`` it follows the
    meridians exactly. Where ``axis`` is nearly normal to the surface its projection vanishes; the
    projection of a second, fixed axis (the world axis least aligned with ``axis``), weighted
    ``1e-3``, then turns the direction smoothly, so a flat sheet facing ``axis`` gets that second
    axis everywhere. A closed surface must keep singular points (a sphere has two, near the poles of
    ``axis``), never a seam.
    """
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    b = np.eye(3)[np.argmin(np.abs(a))]
    b = b - (b @ a) * a
    b /= np.linalg.norm(b)
    u = a[None] - (N @ a)[:, None] * N
    u += 1e-3 * (b[None] - (N @ b)[:, None] * N)
    norm = np.linalg.norm(u, axis=1, keepdims=True)
    return np.where(norm > 1e-12, u / np.where(norm > 1e-12, norm, 1.0), tangent_frames(N))


def log_tensor(d1, d2, angle, direction: np.ndarray, N: np.ndarray, weight=1.0) -> np.ndarray:
    """Ambient log metric of an expansion ``(d1, d2, angle)`` per vertex.

    Parameters
    ----------
    d1, d2 : float or (n,) float64
        Length expansion factors per unit time (> 0) along the two principal directions.
    angle : float or (n,) float64
        Radians from ``direction`` to the first principal direction, about the normal.
    direction : (n, 3) float64
        The tool's local frame direction (tangent; re-projected here).
    N : (n, 3) float64
        Unit normals.
    weight : float or (n,) float64
        Kernel falloff times intensity; scales the log metric.

    Returns
    -------
    logM : (n, 3, 3) float64
    """
    d1 = np.asarray(d1, dtype=np.float64)
    d2 = np.asarray(d2, dtype=np.float64)
    if np.any(d1 <= 0) or np.any(d2 <= 0):
        raise ValueError("expansion factors d1, d2 must be > 0")
    return _principal_tensor(2.0 * np.log(d1), 2.0 * np.log(d2), angle, direction, N, weight)


def bend_tensor(along, across, angle, direction: np.ndarray, N: np.ndarray, weight=1.0) -> np.ndarray:
    """Ambient rate of the rest second fundamental form of a tool's ``bend: {along, across}``.

    The rates of normal curvature along the first principal direction of the tool's growth frame
    (``direction`` turned by ``angle`` about the normal, as :func:`log_tensor`'s ``d1``) and across it.

    Parameters
    ----------
    along, across : float or (n,) float64
        Curvature rates (1/length per unit time), the sign of ``H̄``'s (:func:`grow`).
    angle : float or (n,) float64
    direction, N : (n, 3) float64
    weight : float or (n,) float64

    Returns
    -------
    K : (n, 3, 3) float64
    """
    return _principal_tensor(np.asarray(along, dtype=np.float64), np.asarray(across, dtype=np.float64), angle,
                             direction, N, weight)


def _principal_tensor(k1, k2, angle, direction, N, weight):
    """``weight (k1 a aᵀ + k2 b bᵀ)``, ``a`` the tangent ``direction`` turned by ``angle``, ``b = N x a``."""
    u = direction - np.einsum("ij,ij->i", direction, N)[:, None] * N
    norm = np.linalg.norm(u, axis=1, keepdims=True)
    # Where the frame direction is normal (or zero) any tangent will do; isotropic growth ignores it.
    u = np.where(norm > 1e-12, u / np.where(norm > 1e-12, norm, 1.0), tangent_frames(N))
    w = np.cross(N, u)
    c = np.cos(angle)[..., None] if np.ndim(angle) else np.cos(angle)
    s = np.sin(angle)[..., None] if np.ndim(angle) else np.sin(angle)
    a = c * u + s * w
    b = np.cross(N, a)
    weight = np.asarray(weight, dtype=np.float64)
    k1 = (k1 * weight)[..., None, None]
    k2 = (k2 * weight)[..., None, None]
    return k1 * a[:, :, None] * a[:, None, :] + k2 * b[:, :, None] * b[:, None, :]


def mean_bend_rate(dK: np.ndarray, N: np.ndarray) -> np.ndarray:
    """``(n,)`` the rate of ``H̄`` of a bend rate tensor ``dK : (n, 3, 3)``: half its tangent trace
    (``N : (n, 3)`` unit normals), what the ``hinge`` and ``mean_curvature`` forms take of it."""
    return 0.5 * (np.trace(dK, axis1=1, axis2=2) - np.einsum("ni,nij,nj->n", N, dK, N))


def uniform_log_tensor(N: np.ndarray, rate: float) -> np.ndarray:
    """``(n, 3, 3)`` isotropic growth by ``rate`` (length factor per unit time) everywhere."""
    P = np.eye(3)[None] - N[:, :, None] * N[:, None, :]
    return 2.0 * np.log(rate) * P


def metric_exp(logM: np.ndarray, dt: float) -> np.ndarray:
    """``(n, 3, 3)`` ``exp(dt · logM)`` of symmetric tensors (scaling and squaring of a Taylor
    series: within ~1e-15 of the eigendecomposition, which took 36 of the 62 ms of a 12k-vertex
    growth step as a batched LAPACK call)."""
    return _exp_kernel(np.ascontiguousarray(logM, dtype=np.float64), float(dt))


@nb.njit(cache=True)
def _exp_kernel(logM, dt):
    n = logM.shape[0]
    out = np.empty((n, 3, 3))
    X = np.empty((3, 3))
    T = np.empty((3, 3))
    R = np.empty((3, 3))
    for v in range(n):
        norm = 0.0
        for i in range(3):
            row = 0.0
            for j in range(3):
                row += abs(dt * logM[v, i, j])
            norm = max(norm, row)
        squarings = 0
        scale = 1.0
        while norm * scale > 0.5:  # ||X|| <= 0.5: the degree-16 remainder is below 1e-20
            scale *= 0.5
            squarings += 1
        for i in range(3):
            for j in range(3):
                X[i, j] = dt * logM[v, i, j] * scale
        # Horner: R = I + X (I + X/2 (I + ... (I + X/16)))
        for i in range(3):
            for j in range(3):
                R[i, j] = 1.0 if i == j else 0.0
        for k in range(16, 0, -1):
            for i in range(3):
                for j in range(3):
                    T[i, j] = (X[i, 0] * R[0, j] + X[i, 1] * R[1, j] + X[i, 2] * R[2, j]) / k
            for i in range(3):
                for j in range(3):
                    R[i, j] = T[i, j] + (1.0 if i == j else 0.0)
        for _ in range(squarings):
            for i in range(3):
                for j in range(3):
                    T[i, j] = R[i, 0] * R[0, j] + R[i, 1] * R[1, j] + R[i, 2] * R[2, j]
            R[:, :] = T
        for i in range(3):
            for j in range(3):
                out[v, i, j] = 0.5 * (R[i, j] + R[j, i])  # exactly symmetric, as the tensor is
    return out


def edge_growth(V: np.ndarray, E: np.ndarray, logM: np.ndarray, dt: float,
                N: np.ndarray) -> np.ndarray:
    """Length factor of each edge over ``dt``: the mean of its tips' expansions (paper §3.1).

    Each tip measures the expansion along the edge direction projected into its own tangent plane.

    Parameters
    ----------
    V : (n, 3) float64
    E : (k, 2) int64
    logM : (n, 3, 3) float64
    dt : float
    N : (n, 3) float64
        Unit vertex normals.

    Returns
    -------
    g : (k,) float64
    """
    M = metric_exp(logM, dt)
    return _edge_growth_kernel(np.ascontiguousarray(V, dtype=np.float64), np.ascontiguousarray(E, dtype=np.int64),
                               np.ascontiguousarray(M), np.ascontiguousarray(N, dtype=np.float64))


# One compiled pass over the edges instead of a dozen (k, 3) temporaries and two einsums. Each sum
# is taken in the order numpy's einsum takes it on (k, 3) rows (``(x0 + x2) + x1`` for the row dot
# product, its SIMD pairing; row-major for the quadratic form), so the result is bit-identical to
# the numpy form: a solve from a chaotic state (a free sheet under pressure) then takes the same path.
@nb.njit(cache=True)
def _edge_growth_kernel(V, E, M, N):
    k = E.shape[0]
    g = np.zeros(k)
    d = np.empty(3)
    lt = np.empty(3)
    for e in range(k):
        for c in range(3):
            d[c] = V[E[e, 1], c] - V[E[e, 0], c]
        for tip in range(2):
            v = E[e, tip]
            dn = (d[0] * N[v, 0] + d[2] * N[v, 2]) + d[1] * N[v, 1]
            for c in range(3):
                lt[c] = d[c] - dn * N[v, c]
            norm = np.sqrt(lt[0] * lt[0] + lt[1] * lt[1] + lt[2] * lt[2])
            q = 0.0
            if norm > 0:
                for c in range(3):
                    lt[c] = lt[c] / norm
                for i in range(3):
                    for j in range(3):
                        q += lt[i] * M[v, i, j] * lt[j]
            else:
                # no direction to measure (the tips at one point, or the edge along the normal): the
                # mean over tangent directions, (tr M − nᵀMn) / 2; a factor of 0 would set the rest
                # length to 0, which no triangle has
                for i in range(3):
                    q += 0.5 * M[v, i, i]
                    for j in range(3):
                        q -= 0.5 * N[v, i] * M[v, i, j] * N[v, j]
            g[e] += 0.5 * np.sqrt(q)
    return g


def grow(V: np.ndarray, F: np.ndarray, E: np.ndarray, rest_len: np.ndarray, rest_H: np.ndarray,
         logM: np.ndarray, dt: float, dH: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Apply one growth step to the reference state.

    Rest lengths grow by :func:`edge_growth`; rest mean curvature scales by the inverse of the local
    isotropic length factor ``exp(dt · tr(logM) / 4)``, so uniform growth keeps the rest shape
    (a sphere grown by ``s`` wants radius ``s R``), and then changes by ``dt · dH``: growth that
    differs through the thickness (the tools' ``bend``). ``H̄`` has the sign of the bending
    energy's ``H`` (:mod:`growcli.mechanics.bending`): ``H̄ > 0`` is convex on the normal side, as a
    sphere with outward normals (``H = 1/R``: ``H = (κ1 + κ2) / 2``), so a positive rate curls a
    surface away from its normal.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    E : (k, 2) int64
    rest_len : (k,) float64
    rest_H : (n,) float64
    logM : (n, 3, 3) float64
        Log metric per unit time.
    dt : float
    dH : (n,) float64, optional
        Rate of the rest mean curvature (1/length per unit time); None: 0.

    Returns
    -------
    rest_len : (k,) float64
    rest_H : (n,) float64
    """
    N = vertex_normals(V, F)
    g = edge_growth(V, E, logM, dt, N)
    scale = np.exp(dt * np.trace(logM, axis1=1, axis2=2) / 4.0)
    H = rest_H / scale
    return rest_len * g, H if dH is None else H + dt * dH


def grow_rest_form(V: np.ndarray, topo: Topology, rest_b: np.ndarray, rest_len: np.ndarray, grown_len: np.ndarray,
                   logM: np.ndarray, dt: float, dK: np.ndarray | None = None) -> np.ndarray:
    """The rest second fundamental form after one growth step (:mod:`growcli.mechanics.shell`).

    ``q̄_i = b̄(ē_i, ē_i)`` keeps the normal curvature ``q̄_i / l̄_i²`` along each edge over the
    isotropic length factor ``s`` of :func:`grow` (the face's mean: ``H̄ / s``, so uniform growth keeps
    the rest shape), then adds ``dt · l̄_i² · ½ (ê_iᵀ K_p ê_i + ê_iᵀ K_q ê_i)``: the edge's normal
    curvature grows by the mean of the rates at its tips ``p, q`` along its current direction
    ``ê_i`` (as an edge's length grows by the mean expansion at its tips).

    Parameters
    ----------
    V : (n, 3) float64
    topo : Topology
    rest_b : (m, 3) float64
    rest_len, grown_len : (k,) float64
        Rest lengths before and after the step's growth.
    logM : (n, 3, 3) float64
    dt : float
    dK : (n, 3, 3) float64, optional
        Rate of the rest second fundamental form per vertex (the tools' ``bend``: ``bend · I`` for
        an isotropic one, :func:`bend_tensor` for ``{along, across}``); None: 0.

    Returns
    -------
    rest_b : (m, 3) float64
    """
    E, FE = topo.E, topo.FE
    face_s = np.exp(dt * np.trace(logM, axis1=1, axis2=2) / 4.0)[topo.F].mean(axis=1)
    ratio = np.divide(grown_len, rest_len, out=np.ones_like(grown_len), where=rest_len > 0)
    q = rest_b * ratio[FE] ** 2 / face_s[:, None]
    if dK is None:
        return q
    d = V[E[:, 1]] - V[E[:, 0]]
    d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    r = 0.5 * (np.einsum("ei,eij,ej->e", d, dK[E[:, 0]], d) + np.einsum("ei,eij,ej->e", d, dK[E[:, 1]], d))
    return q + dt * grown_len[FE] ** 2 * r[FE]


def plasticity(rest_len: np.ndarray, length: np.ndarray, threshold: float, rate: float) -> np.ndarray:
    """Relax rest lengths that stray more than ``threshold`` from the current ones (paper §3.1).

    If ``L̄ < (1−a)·L`` or ``L̄ > (1+a)·L``: ``L̄ ← (1−k)·L̄ + k·(1∓a)·L``.

    Parameters
    ----------
    rest_len, length : (k,) float64
    threshold : float
        ``a`` >= 0.
    rate : float
        ``k`` in [0, 1].
    """
    lo = (1.0 - threshold) * length
    hi = (1.0 + threshold) * length
    out = rest_len.copy()
    below = rest_len < lo
    above = rest_len > hi
    out[below] = (1.0 - rate) * rest_len[below] + rate * lo[below]
    out[above] = (1.0 - rate) * rest_len[above] + rate * hi[above]
    return out


def curvature_plasticity(rest_H: np.ndarray, H: np.ndarray, rate: float) -> np.ndarray:
    """``H̄ ← (1−k) H̄ + k H``: lets bent regions keep their bend (the same idea on curvature); the
    same on the rest second fundamental form, ``q̄ ← (1−k) q̄ + k q`` (any shape of arrays)."""
    return (1.0 - rate) * rest_H + rate * H


def perturb(V: np.ndarray, N: np.ndarray, amplitude: float, rng: np.random.Generator) -> np.ndarray:
    """Tiny seeded displacement along the normals, so a flat sheet under compression can buckle.

    Parameters
    ----------
    V, N : (n, 3) float64
    amplitude : float
        Standard deviation of the displacement (length units).
    rng : numpy.random.Generator
        The run's seeded generator: same seed, same perturbation.
    """
    return V + (amplitude * rng.standard_normal(len(V)))[:, None] * N

