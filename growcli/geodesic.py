"""Geodesic distance on the current surface, from surface points: the heat method.

Distances from tool anchors (hot spots, curves, ``near`` regions, boundary bands) are geodesic on the
current, possibly folded, surface. They come from the heat method (Crane, Weischedel & Wardetzky
2013), chosen over a graph (Dijkstra) distance because

- its error is small and nearly isotropic (a few tenths of a percent, measured below), while
  edge-graph distances overestimate by up to several percent depending on the direction (paths
  zig-zag along edges) — enough to turn a round spot into a hexagon;
- sources are arbitrary surface points ``(face, barycentric)`` and sets of points (a curve, a
  boundary) at no extra cost, and it also yields the radial direction field a spot's polar frame needs;
- its cost is two sparse factorisations per mesh, shared by every tool of a step
  (:class:`HeatSolver`), then two triangular solves per source.

Steps, with the cotan Laplacian ``L`` (positive semi-definite) and the lumped (barycentric) mass
``M`` of the current mesh, ``h`` its mean edge length:

1. heat: ``(M + t L) u = δ`` with ``t = h²``, one backward-Euler step (``δ`` puts the source's
   barycentric weights on its face's corners);
2. ``X = −∇u / |∇u|`` per face;
3. Poisson: ``L φ = −div X``, then ``d = φ − φ(source)`` (clamped at 0).

On a mesh with a boundary the heat step is the mean of its Neumann and Dirichlet solutions (Crane et
al. §3.2.3; one more factorisation): on a flat disc this cuts the error against the Euclidean
distance four to seven times for sources off the centre.
``L`` has the constants as null space: the right-hand side is projected onto its range (zero sum) and
``L + εM`` factorised, which leaves the solution's constant part at zero instead of amplifying it.
Factorisations are Cholesky (:mod:`growcli.cholesky`): both matrices are symmetric positive definite
and, on a Delaunay-like mesh, M-matrices, whose factors then have off-diagonal entries of one sign,
so the triangular solves involve no cancellation: the tiny far-field heat values keep their relative
precision, which is what the normalised gradient needs.

Accuracy and cost, measured on this machine (``tests/test_geodesic.py`` asserts bounds on them): unit
icosphere with 20,480 faces (10,242 vertices, mean edge 0.035), one vertex source, against the
great-circle distance: mean absolute error 0.0033 and max 0.0080 for distances below π/2; mean 0.0045
and max 0.014 over the whole sphere, the max at the antipode (the distance's cusp, which the heat
step rounds). The error is a slow underestimate (−0.3 % of the distance at π/2) that does not shrink
with refinement at ``t = h²``, the lattice's imprint on a heat kernel whose width is one edge; a
larger ``t_factor`` lowers it on the sphere but raises it near boundaries and cut loci, so the
paper's ``t = h²`` is kept. Building the solver (both factorisations) takes 0.12 s there, each source
0.008–0.016 s more. Flat disc of radius 1, edge 0.05, against the Euclidean distance: mean 0.0005 /
max 0.005 from the centre, mean 0.006 / max 0.015 from (0.5, 0.2).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .cholesky import factor as _factor
from .mesh import build_topology, edge_lengths, face_areas, face_normals, vertex_areas, vertex_normals

__all__ = ["HeatSolver", "radial_directions", "closest_points", "cotan_laplacian", "degenerate_faces"]


#: A face whose doubled area is below this fraction of its longest edge squared is degenerate: its
#: angles are round-off (a corner on the opposite edge, two corners at one point).
DEGENERATE_REL = 1e-12


def degenerate_faces(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``(m,) bool`` faces flat to round-off (see :data:`DEGENERATE_REL`).

    Their cotangents would be ~1/round-off, of either sign, and make the operators' matrices
    indefinite in floating point (a grown plant with one such face: a heat matrix
    diagonal of 1e290 that no factorisation takes); they enclose no area, so the operators leave them
    out: their cotangents, mass and gradient are zero.
    """
    P = V[F]
    longest = np.max([np.einsum("ij,ij->i", d, d) for d in (P[:, 1] - P[:, 0], P[:, 2] - P[:, 1], P[:, 0] - P[:, 2])],
                     axis=0)
    return 2.0 * face_areas(V, F) <= DEGENERATE_REL * longest


def _cotangents(V: np.ndarray, F: np.ndarray, flat: np.ndarray | None = None) -> np.ndarray:
    """``(m, 3)`` cotangent of the angle at each corner of each face (0 on the degenerate faces,
    ``flat``: :func:`degenerate_faces` when not given)."""
    P = V[F]  # (m, 3, 3)
    out = np.empty((len(F), 3))
    for i in range(3):
        a = P[:, (i + 1) % 3] - P[:, i]
        b = P[:, (i + 2) % 3] - P[:, i]
        cross = np.linalg.norm(np.cross(a, b), axis=1)
        out[:, i] = np.einsum("ij,ij->i", a, b) / np.maximum(cross, 1e-300)
    out[degenerate_faces(V, F) if flat is None else flat] = 0.0
    return out


def cotan_laplacian(V: np.ndarray, F: np.ndarray, cot: np.ndarray | None = None) -> sp.csr_matrix:
    """``(n, n)`` positive semi-definite cotan Laplacian of the current geometry.

    ``(L u)_i = ½ Σ_j (cot α_ij + cot β_ij)(u_i − u_j)``: the weight of an edge is half the sum of
    the cotangents of the angles opposite it (signed, as in the smooth Dirichlet energy).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    cot : (m, 3) float64, optional
        The corners' cotangents, when the caller has them.
    """
    n = len(V)
    cot = _cotangents(V, F) if cot is None else cot
    # corner i is opposite the edge (F[:, i+1], F[:, i+2])
    rows = np.concatenate([F[:, (i + 1) % 3] for i in range(3)])
    cols = np.concatenate([F[:, (i + 2) % 3] for i in range(3)])
    w = 0.5 * np.concatenate([cot[:, i] for i in range(3)])
    W = sp.coo_matrix((np.concatenate([w, w]), (np.concatenate([rows, cols]), np.concatenate([cols, rows]))),
                      shape=(n, n)).tocsr()
    return (sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsr()


def _scatter(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """``(n, s)`` sums of the rows of ``values : (r, s)`` by ``index : (r,)`` (``np.add.at``, faster)."""
    return np.stack([np.bincount(index, values[:, j], n) for j in range(values.shape[1])], axis=1)


def _face_gradients(V: np.ndarray, F: np.ndarray, N: np.ndarray, A: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``(m, 3, s)`` per-face gradient of the piecewise-linear functions ``u : (n, s)``."""
    out = np.zeros((len(F), 3, u.shape[1]))
    for i in range(3):
        e = V[F[:, (i + 2) % 3]] - V[F[:, (i + 1) % 3]]  # edge opposite corner i, counter-clockwise
        g = np.cross(N, e) / (2.0 * A[:, None])
        out += g[:, :, None] * u[F[:, i]][:, None, :]
    return out


class HeatSolver:
    """Heat-method geodesic distances on one mesh: factorises once, then any number of sources.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    t_factor : float
        Heat time ``t = t_factor · h²``, ``h`` the mean edge length (1 is the paper's choice; larger
        values smooth the distance).

    Notes
    -----
    Vertices no face references get distance ``inf``.
    """

    def __init__(self, V: np.ndarray, F: np.ndarray, t_factor: float = 1.0):
        self.V = np.ascontiguousarray(V, dtype=np.float64)
        self.F = np.ascontiguousarray(F, dtype=np.int64)
        n = len(self.V)
        topo = build_topology(self.F, n)
        h = float(edge_lengths(self.V, topo.E).mean())
        self.t = t_factor * h * h
        self._flat = degenerate_faces(self.V, self.F)
        self._cot = _cotangents(self.V, self.F, self._flat)
        self.L = cotan_laplacian(self.V, self.F, self._cot)
        self.mass = vertex_areas(self.V, self.F[~self._flat])
        self.used = self.mass > 0
        # unreferenced vertices would make both systems singular: give them a unit diagonal
        pad = sp.diags(np.where(self.used, 0.0, 1.0))
        M = sp.diags(self.mass)
        heat = (M + self.t * self.L + pad).tocsr()
        self._heat = _factor(heat)
        # On a mesh with a boundary, the mean of the Neumann and Dirichlet heat solutions (Crane et
        # al. §3.2.3): either alone bends the isolines near the boundary.
        self.boundary = topo.boundary_vertices
        self._heat_dirichlet = None
        if self.boundary.any():
            keep = sp.diags((~self.boundary).astype(np.float64))
            self._heat_dirichlet = _factor(keep @ heat @ keep + sp.diags(self.boundary.astype(np.float64)))
        self._eps = 1e-8 / max(float(self.mass[self.used].mean()), 1e-300) if self.used.any() else 1.0
        self._poisson = _factor(self.L + self._eps * M + pad)
        self._N = face_normals(self.V, self.F)
        self._A = np.maximum(face_areas(self.V, self.F), 1e-300)
        order = np.argsort(self.F.ravel(), kind="stable")
        self._vf = order // 3  # vertex -> incident faces, CSR
        self._vf_ptr = np.concatenate([[0], np.cumsum(np.bincount(self.F.ravel(), minlength=n))])

    def _divergence(self, X: np.ndarray) -> np.ndarray:
        """``(n, s)`` integrated divergence of face vector fields ``X : (m, 3, s)``."""
        V, F, cot = self.V, self.F, self._cot
        out = np.zeros((len(V), X.shape[2]))
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3
            ej = V[F[:, j]] - V[F[:, i]]  # opposite corner k
            ek = V[F[:, k]] - V[F[:, i]]  # opposite corner j
            c = 0.5 * (cot[:, k, None] * np.einsum("fd,fds->fs", ej, X)
                       + cot[:, j, None] * np.einsum("fd,fds->fs", ek, X))
            out += _scatter(F[:, i], c, len(V))
        return out

    def _offsets(self, f: np.ndarray, b: np.ndarray, phi: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``(c,)`` the constant to subtract from each column of ``phi : (n, c)``.

        The heat step smooths the distance's cone tip, which lowers ``φ`` around the source by an
        almost constant amount; matching ``φ`` to the chord length on the vertices around each
        source (where chord and geodesic agree to ``O(h³κ²)``) removes that offset, which is several
        times larger than the rest of the error for a source inside a face.
        """
        V, F = self.V, self.F
        P = np.einsum("si,sij->sj", b, V[F[f]])
        corners = F[f]  # (s, 3)
        starts, counts = self._vf_ptr[corners.ravel()], np.diff(self._vf_ptr)[corners.ravel()]
        owner = np.repeat(np.repeat(np.arange(len(f)), 3), counts)
        offs = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        ring_faces = self._vf[np.repeat(starts, counts) + offs]
        verts = F[ring_faces]  # (r, 3): every vertex of the faces around the source's corners
        owner = np.repeat(owner, 3)
        verts = verts.ravel()
        key = np.unique(cols[owner] * np.int64(len(V)) + verts)  # (column, vertex) pairs
        col, v = key // len(V), key % len(V)
        if len(f) == phi.shape[1]:  # one source per column
            chord = np.linalg.norm(V[v] - P[col], axis=1)
        else:  # a set of sources in one column: the chord to the nearest of them
            from scipy.spatial import cKDTree

            chord = cKDTree(P).query(V[v])[0]
        diff = phi[v, col] - chord
        return np.bincount(col, diff, phi.shape[1]) / np.bincount(col, minlength=phi.shape[1])

    def distance(self, source_faces: np.ndarray, source_bary: np.ndarray, union: bool = False) -> np.ndarray:
        """Geodesic distance from surface points.

        Parameters
        ----------
        source_faces : (s,) int
        source_bary : (s, 3) float64
            Barycentric coordinates of each source in its face.
        union : bool
            ``False``: one distance field per source. ``True``: the distance to the set of all
            sources (e.g. a densely sampled curve, or a boundary).

        Returns
        -------
        dist : (s, n) float64, or (n,) with ``union=True``
        """
        f = np.asarray(source_faces, dtype=np.int64).reshape(-1)
        b = np.asarray(source_bary, dtype=np.float64).reshape(-1, 3)
        s, n = len(f), len(self.V)
        if s == 0:
            raise ValueError("distance needs at least one source point")
        cols = np.zeros(s, dtype=np.int64) if union else np.arange(s)
        delta = np.zeros((n, 1 if union else s))
        np.add.at(delta, (self.F[f].ravel(), np.repeat(cols, 3)), b.ravel())
        u = self._heat.solve(delta)
        if self._heat_dirichlet is not None:
            u = 0.5 * (u + self._heat_dirichlet.solve(delta * (~self.boundary)[:, None]))
        g = _face_gradients(self.V, self.F, self._N, self._A, u)
        norm = np.linalg.norm(g, axis=1, keepdims=True)
        X = -g / np.where(norm > 0, norm, 1.0)
        X[self._flat] = 0.0
        rhs = -self._divergence(X)
        # project onto the range of L (the constants are its null space)
        rhs -= self.mass[:, None] * (rhs.sum(axis=0) / self.mass.sum())[None, :]
        rhs[~self.used] = 0.0
        phi = self._poisson.solve(rhs)
        d = (phi - self._offsets(f, b, phi, cols)[None, :]).T
        d = d[0] if union else d
        d = np.maximum(d, 0.0)
        d[..., ~self.used] = np.inf
        return d


def radial_directions(V: np.ndarray, F: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Unit radial tangent direction per vertex: the gradient of ``dist``, in the tangent plane.

    The area-weighted mean of the face gradients at each vertex, projected into the vertex's tangent
    plane and normalised; for a distance from a point it points away from the point (the radial
    axis of the geodesic polar frame).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    dist : (n,) float64
        Finite on every vertex a face references.

    Returns
    -------
    R : (n, 3) float64
        Unit vectors; zero where the face gradients cancel. At the source itself and on a cut locus
        the direction is not meaningful.
    """
    N = face_normals(V, F)
    A = face_areas(V, F)
    d = np.where(np.isfinite(dist), dist, 0.0)[:, None]
    g = _face_gradients(V, F, N, np.maximum(A, 1e-300), d)[:, :, 0] * A[:, None]
    G = sum(_scatter(F[:, i], g, len(V)) for i in range(3))
    VN = vertex_normals(V, F)
    G -= np.einsum("ij,ij->i", G, VN)[:, None] * VN
    norm = np.linalg.norm(G, axis=1, keepdims=True)
    scale = np.bincount(F.ravel(), np.repeat(A, 3), len(V))[:, None]  # the gradients' own weight
    ok = norm > 1e-9 * np.maximum(scale, 1e-300)
    return np.where(ok, G / np.where(ok, norm, 1.0), 0.0)


def _closest_on_triangles(P: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``(q, 3)`` barycentrics of the closest point of triangle ``(a, b, c)[i]`` to ``P[i]``.

    Vectorised Ericson (Real-Time Collision Detection §5.1.5): the Voronoi region of the query decides
    between a corner, an edge and the interior.
    """
    ab, ac, ap = b - a, c - a, P - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = P - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = P - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    s = va + vb + vc
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.stack([va, vb, vc], 1) / np.where(s > 0, s, 1.0)[:, None]  # interior
        out[s <= 0] = (1.0, 0.0, 0.0)  # degenerate triangle: its first corner
        # regions, from the last to the first assigned so the earlier tests take precedence
        m = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0) & ((d4 - d3) + (d5 - d6) > 0)
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        out[m] = np.stack([np.zeros(m.sum()), 1 - w[m], w[m]], 1)
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0) & (d2 - d6 > 0)
        w = d2 / (d2 - d6)
        out[m] = np.stack([1 - w[m], np.zeros(m.sum()), w[m]], 1)
        m = (d6 >= 0) & (d5 <= d6)
        out[m] = (0.0, 0.0, 1.0)
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0) & (d1 - d3 > 0)
        w = d1 / (d1 - d3)
        out[m] = np.stack([1 - w[m], w[m], np.zeros(m.sum())], 1)
        m = (d3 >= 0) & (d4 <= d3)
        out[m] = (0.0, 1.0, 0.0)
        m = (d1 <= 0) & (d2 <= 0)
        out[m] = (1.0, 0.0, 0.0)
    return out


def closest_points(V: np.ndarray, F: np.ndarray, P: np.ndarray, candidates: int | None = None,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Closest surface point to each query point, as ``(face, barycentric)``.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    P : (q, 3) float64
        Query points.
    candidates : int, optional
        ``None``: exact, every face is tested (``O(q m)``; for a few queries). An integer ``k``: only
        the faces around the ``k`` nearest vertices (a k-d tree) are tested — exact for points near
        a mesh whose edges are of similar lengths, which is what a remeshed growing surface is.

    Returns
    -------
    face : (q,) int64
    bary : (q, 3) float64
        Ties go to the lowest face index.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    P = np.asarray(P, dtype=np.float64).reshape(-1, 3)
    q, m = len(P), len(F)
    face = np.zeros(q, dtype=np.int64)
    bary = np.zeros((q, 3))
    if candidates is None:
        T = V[F]
        chunk = max(1, 1_000_000 // max(m, 1))
        for s in range(0, q, chunk):
            Q = P[s:s + chunk]
            B = _closest_on_triangles(np.repeat(Q, m, axis=0), *(np.tile(T[:, i], (len(Q), 1)) for i in range(3)))
            B = B.reshape(len(Q), m, 3)
            X = np.einsum("qti,tij->qtj", B, T)
            best = np.argmin(np.einsum("qtj,qtj->qt", X - Q[:, None], X - Q[:, None]), axis=1)  # first minimum
            face[s:s + chunk] = best
            bary[s:s + chunk] = B[np.arange(len(Q)), best]
    else:
        from scipy.spatial import cKDTree

        # only vertices of F: a vertex with no face in F (a blade beside the stem's faces) would
        # take a candidate's place and leave a query with no face at all
        used = np.flatnonzero(np.bincount(F.ravel(), minlength=len(V)))
        k = min(int(candidates), len(used))
        _, near = cKDTree(V[used]).query(P, k=k)
        near = used[np.asarray(near).reshape(q, k)]
        order = np.argsort(F.ravel(), kind="stable")  # vertex -> incident faces (CSR)
        ptr = np.concatenate([[0], np.cumsum(np.bincount(F.ravel(), minlength=len(V)))])
        starts, counts = ptr[near.ravel()], np.diff(ptr)[near.ravel()]
        owner = np.repeat(np.repeat(np.arange(q), k), counts)
        offs = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        faces = order[np.repeat(starts, counts) + offs] // 3
        pairs = np.unique(owner * np.int64(m) + faces)  # dedupe, sorted by (query, face)
        qq, ff = pairs // m, pairs % m
        T = V[F[ff]]
        B = _closest_on_triangles(P[qq], T[:, 0], T[:, 1], T[:, 2])
        X = np.einsum("ti,tij->tj", B, T)
        d = np.einsum("ij,ij->i", X - P[qq], X - P[qq])
        o = np.lexsort((ff, d, qq))  # per query, the first minimum (then lowest face)
        first = o[np.r_[True, qq[o][1:] != qq[o][:-1]]]
        face[qq[first]] = ff[first]
        bary[qq[first]] = B[first]
    bary = np.maximum(bary, 0.0)
    bary /= bary.sum(axis=1, keepdims=True)
    return face, bary
