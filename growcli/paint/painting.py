"""Sparse painted values spread over a surface by Laplace interpolation (docs/model.md §2).

A surface tool's ``interpolate`` (docs/recipes.md, "interpolate") paints values at a few points and
along curves; they are spread once, on the **initial** mesh, into per-vertex fields that remeshing
carries (the same ``tex:<tool>:<value>`` fields a texture fills, :mod:`growcli.paint.textures`). Besides
the tensor ``(d1, d2, angle)`` and ``intensity``, the painted values may be a hot surface's time
window, ``time_offset`` and ``pace``: the surface then grows at each vertex while
``0 ≤ (t − t0)·pace < 1``.

**Painted curves.** A curve paints the vertices along the polyline through its points (their
positions on the initial mesh): the polyline is sampled every quarter of a mean edge, each sample
reaches its nearest vertex, and a reached vertex takes the value at its closest point of the
polyline, interpolated linearly in arc length between the points' values (:func:`curve_vertices`);
a vertex several curves reach gets their mean. A
painted point takes precedence over a curve at its vertex.

**Harmonic interpolation.** Each painted point fixes the value of its nearest vertex (Dirichlet);
every other vertex gets the harmonic function ``L u = 0``, ``L`` the cotangent Laplacian of the
initial mesh (:func:`growcli.geodesic.cotan_laplacian`): the smoothest field (least Dirichlet energy)
through the painted values, with natural (zero-flux) conditions at the mesh boundary. It is the
limit of the implicit diffusion solve for a long time and needs no time constant. The cotan
Laplacian reproduces linear functions, so values painted along two parallel sides of a flat sheet
give the linear ramp between them. On a Delaunay mesh (the primitives, and remeshed surfaces) the
result obeys the maximum principle; values are clipped to the painted range anyway, which keeps
expansion factors positive on any mesh.

**Tensors** (paper §4.3: "tensors interpolated by coefficients, then an orthonormal frame rebuilt
and scaled by the separately interpolated eigenvalues"). A painted ``(d1, d2, angle)`` is the tangent
tensor ``T = d1 e1 e1ᵀ + d2 e2 e2ᵀ``, ``e1`` at ``angle`` from the painted frame direction
``frame_dir`` towards ``n × frame_dir``. Painted frames differ from point to point, so the coefficients
are interpolated in a common frame, the world's: the six coefficients of the 3×3 deviator
``(d1 − d2)/2 · (e1 e1ᵀ − e2 e2ᵀ)`` (the isotropic part is left out: it does not orient the frame,
and its projection onto a turned tangent plane would bias it). At each vertex the interpolated
deviator, projected into the vertex's tangent plane, gives the major axis ``φ`` (the rebuilt frame);
``d1`` and ``d2`` are interpolated separately and become the eigenvalues, ``d1`` along ``φ`` when
``d1 >= d2`` and across it otherwise (a painted tensor with ``d1 < d2`` has its major axis across
``e1``). At the painted vertices this returns the painted values.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from ..geodesic import cotan_laplacian

__all__ = ["harmonic", "painted_fields", "curve_vertices", "SCALARS"]

#: the painted scalar values (each spread on its own; the tensor's three are spread together)
SCALARS = ("intensity", "time_offset", "pace")


def curve_vertices(V: np.ndarray, P: np.ndarray, values: np.ndarray, closed: bool,
                   spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """The vertices a painted curve reaches and the values it paints there (module notes).

    Parameters
    ----------
    V : (n, 3) float64
    P : (p, 3) float64
        The curve's points, ``p >= 2``.
    values : (p, k) float64
        Values at the points.
    closed : bool
        The polyline returns from the last point to the first.
    spacing : float
        Largest distance between samples.

    Returns
    -------
    vertices : (q,) int64, distinct, sorted
    painted : (q, k) float64
    """
    from scipy.spatial import cKDTree

    P = np.asarray(P, dtype=np.float64)
    vals = np.asarray(values, dtype=np.float64).reshape(len(P), -1)
    if closed:
        P, vals = np.vstack([P, P[:1]]), np.vstack([vals, vals[:1]])
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    ss = np.linspace(0.0, s[-1], max(2, int(np.ceil(s[-1] / spacing)) + 1))
    X = np.stack([np.interp(ss, s, P[:, j]) for j in range(3)], axis=1)
    _, near = cKDTree(V).query(X)
    verts = np.unique(near)
    # each reached vertex takes the value at its closest point of the polyline (arc length)
    A, AB = P[:-1], np.diff(P, axis=0)
    at = np.empty(len(verts))
    rows = max(1, 1_000_000 // len(A))  # vertices x segments held at once: bounded, whatever the curve
    for i in range(0, len(verts), rows):
        Y = V[verts[i:i + rows]]
        tau = np.clip(np.einsum("qsj,sj->qs", Y[:, None] - A[None], AB) / np.maximum(seg * seg, 1e-300), 0.0, 1.0)
        dist = np.linalg.norm(A[None] + tau[..., None] * AB[None] - Y[:, None], axis=2)
        best = np.argmin(dist, axis=1)
        at[i:i + rows] = s[best] + tau[np.arange(len(Y)), best] * seg[best]
    out = np.stack([np.interp(at, s, vals[:, j]) for j in range(vals.shape[1])], axis=1)
    return verts.astype(np.int64), out


def harmonic(L: sp.spmatrix, fixed: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Harmonic interpolation: ``u[fixed] = values`` and ``(L u)[free] = 0``.

    Parameters
    ----------
    L : (n, n) sparse, symmetric positive semi-definite
        A Laplacian (e.g. the cotan Laplacian).
    fixed : (p,) int
        Distinct vertices with given values.
    values : (p,) or (p, k) float64

    Returns
    -------
    u : (n,) or (n, k) float64

    Raises
    ------
    ValueError
        A connected piece of the mesh holds no fixed vertex (its values would be undetermined).
    """
    L = sp.csr_matrix(L)
    n = L.shape[0]
    fixed = np.asarray(fixed, dtype=np.int64)
    vals = np.asarray(values, dtype=np.float64)
    flat = vals.ndim == 1
    vals = vals.reshape(len(fixed), -1)
    _, comp = connected_components(L != 0, directed=False)  # pieces the solve couples
    lonely = np.setdiff1d(np.unique(comp), comp[fixed])
    if len(lonely):
        count = int(np.isin(comp, lonely).sum())
        raise ValueError(f"{count} vertices lie on a piece of the mesh that holds no painted point")
    is_fixed = np.zeros(n, dtype=bool)
    is_fixed[fixed] = True
    free = np.flatnonzero(~is_fixed)
    u = np.empty((n, vals.shape[1]))
    u[fixed] = vals
    if len(free):
        Lf = L[free]
        rhs = -(Lf[:, fixed] @ vals)
        u[free] = spla.splu(sp.csc_matrix(Lf[:, free])).solve(np.ascontiguousarray(rhs))
    return u[:, 0] if flat else u


def painted_fields(V: np.ndarray, F: np.ndarray, N: np.ndarray, frame: np.ndarray, vertices: np.ndarray,
                   values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-vertex painted values spread from the painted vertices (module notes).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    N : (n, 3) float64
        Unit vertex normals.
    frame : (n, 3) float64
        The painted frame direction per vertex (unit, tangent).
    vertices : (p,) int
        Distinct painted vertices.
    values : dict
        ``(p,)`` arrays: ``d1``, ``d2``, ``angle`` (degrees; the three together) and/or any of
        :data:`SCALARS`.

    Returns
    -------
    dict of str to (n,) float64
        The same keys; ``angle`` in degrees in ``[0, 180)``.
    """
    vertices = np.asarray(vertices, dtype=np.int64)
    cols: list[np.ndarray] = []
    names: list[str] = []
    tensor = "d1" in values
    if tensor:
        d1, d2 = np.asarray(values["d1"], float), np.asarray(values["d2"], float)
        ang = np.radians(np.asarray(values["angle"], float))
        f, n = frame[vertices], N[vertices]
        e1 = np.cos(ang)[:, None] * f + np.sin(ang)[:, None] * np.cross(n, f)
        e2 = np.cross(n, e1)
        D = 0.5 * (d1 - d2)[:, None, None] * (np.einsum("pi,pj->pij", e1, e1) - np.einsum("pi,pj->pij", e2, e2))
        iu = np.triu_indices(3)
        cols += [D[:, i, j] for i, j in zip(*iu)] + [d1, d2]
        names += [f"D{i}{j}" for i, j in zip(*iu)] + ["d1", "d2"]
    for k in SCALARS:
        if k in values:
            cols.append(np.asarray(values[k], float))
            names.append(k)
    painted = np.stack(cols, axis=1)
    u = harmonic(cotan_laplacian(V, F), vertices, painted)
    # the maximum principle's bounds (exact on Delaunay meshes): keeps d1, d2 > 0 everywhere
    u = np.clip(u, painted.min(axis=0), painted.max(axis=0))
    got = dict(zip(names, u.T))
    out = {}
    if tensor:
        Dv = np.zeros((len(V), 3, 3))
        for i, j in zip(*np.triu_indices(3)):
            Dv[:, i, j] = Dv[:, j, i] = got[f"D{i}{j}"]
        g = np.cross(N, frame)
        a = np.einsum("ni,nij,nj->n", frame, Dv, frame)
        b = np.einsum("ni,nij,nj->n", frame, Dv, g)
        c = np.einsum("ni,nij,nj->n", g, Dv, g)
        phi = 0.5 * np.arctan2(2.0 * b, a - c)  # major axis of the projected deviator
        d1v, d2v = got["d1"], got["d2"]
        phi = np.where(d1v >= d2v, phi, phi + 0.5 * np.pi)
        out.update(d1=d1v, d2=d2v, angle=np.mod(np.degrees(phi), 180.0))
    out.update({k: got[k] for k in SCALARS if k in got})
    return out
