"""Self-contact of a growing surface and a triangle-triangle intersection counter.

:class:`SelfContact` repels a vertex from every triangle closer than ``d0`` in space whose corners
are all more than ``rings`` edges from it on the mesh, so folds do not pass through each other but
neighbours on the same sheet never push each other. Candidate pairs come from a dense uniform grid
of the vertices (a counting sort) that each triangle's box scans, over the whole surface, built with
a skin so the list stays valid while vertices move a little; :meth:`SelfContact.energy` is a single
allocation-light loop over that list.

:func:`count_intersections` counts pairs of triangles that share no vertex and intersect, using a
uniform AABB grid and the Guigue-Devillers orientation-predicate test (closed triangles: touching
counts).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..mesh import build_topology, vertex_adjacency
from .term import EnergyTerm

__all__ = ["ContactTerm", "SelfContact", "count_intersections", "intersecting_face_pairs", "triangles_intersect"]

# A corner closer to the other triangle's plane than this fraction of the pair's extent is on it
# (round-off of the plane test is ~1e-16 of it; a real gap this small is no gap at any mesh size).
COPLANAR_REL = 1e-12
# Grid resolution cap per axis; keeps int64 cell keys far from overflow (2**60 cells at most).
_MAX_CELLS_PER_AXIS = 1 << 20
# Self-contact's dense vertex grid holds at most this many cells per vertex (plus a few thousand).
DENSE_CELLS = 16


def _check_faces(F, n_vertices: int) -> np.ndarray:
    F = np.asarray(F)
    if F.ndim != 2 or F.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3), got {F.shape}")
    if F.size and not np.issubdtype(F.dtype, np.integer):
        raise ValueError(f"faces must be integers, got dtype {F.dtype}")
    F = np.ascontiguousarray(F, dtype=np.int64)
    if F.size and (F.min() < 0 or F.max() >= n_vertices):
        raise ValueError(f"face indices must lie in [0, {n_vertices}), got [{F.min()}, {F.max()}]")
    return F


def _check_vertices(V, n: int | None = None) -> np.ndarray:
    V = np.ascontiguousarray(V, dtype=np.float64)
    if V.ndim != 2 or V.shape[1] != 3:
        raise ValueError(f"vertices must have shape (n, 3), got {V.shape}")
    if n is not None and len(V) != n:
        raise ValueError(f"expected {n} vertices, got {len(V)}")
    if not np.all(np.isfinite(V)):
        raise ValueError("vertices must be finite")
    return V


def _grid(lo: np.ndarray, hi: np.ndarray, cell: float) -> tuple[float, np.ndarray]:
    """Cell size (enlarged if needed to respect the per-axis cap) and grid dimensions ``(3,) int64``."""
    span = float((hi - lo).max())
    cell = max(cell, span / (_MAX_CELLS_PER_AXIS - 1))
    dims = (np.floor((hi - lo) / cell).astype(np.int64) + 1).clip(1, _MAX_CELLS_PER_AXIS)
    return cell, dims


# --------------------------------------------------------------------------------------------------
# Self-contact
# --------------------------------------------------------------------------------------------------


@njit(cache=True)
def _closest_bary(p, a, b, c):
    """Barycentric weights ``(wa, wb, wc)`` of the point of triangle ``abc`` closest to ``p``
    (Ericson, Real-Time Collision Detection, 5.1.5: the Voronoi region of ``p``)."""
    abx, aby, abz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    acx, acy, acz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    apx, apy, apz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return 1.0, 0.0, 0.0
    bpx, bpy, bpz = p[0] - b[0], p[1] - b[1], p[2] - b[2]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return 0.0, 1.0, 0.0
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        t = d1 / (d1 - d3)
        return 1.0 - t, t, 0.0
    cpx, cpy, cpz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return 0.0, 0.0, 1.0
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        t = d2 / (d2 - d6)
        return 1.0 - t, 0.0, t
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return 0.0, 1.0 - t, t
    den = va + vb + vc
    if den <= 0.0:  # degenerate (zero-area) triangle outside every edge region: its first corner
        return 1.0, 0.0, 0.0
    v = vb / den
    w = vc / den
    return 1.0 - v - w, v, w


@njit(cache=True)
def _point_face_gap(V, F, i, f):
    """Vector ``p - q`` from the closest point ``q`` of face ``f`` to vertex ``i`` (three scalars:
    no allocation in the pair loops), and ``q``'s weights."""
    a, b, c = F[f, 0], F[f, 1], F[f, 2]
    wa, wb, wc = _closest_bary(V[i], V[a], V[b], V[c])
    ex = V[i, 0] - (wa * V[a, 0] + wb * V[b, 0] + wc * V[c, 0])
    ey = V[i, 1] - (wa * V[a, 1] + wb * V[b, 1] + wc * V[c, 1])
    ez = V[i, 2] - (wa * V[a, 2] + wb * V[b, 2] + wc * V[c, 2])
    return ex, ey, ez, wa, wb, wc


@njit(cache=True)
def _extent(V, F, active):
    """``(lo, hi, size)``: the box of the ``active`` vertices and the mean over faces of a face box's
    longest side (the grid's cell size), in one pass."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for j in range(active.shape[0]):
        for k in range(3):
            x = V[active[j], k]
            lo[k] = min(lo[k], x)
            hi[k] = max(hi[k], x)
    size = 0.0
    for f in range(F.shape[0]):
        s = 0.0
        for k in range(3):
            a, b, c = V[F[f, 0], k], V[F[f, 1], k], V[F[f, 2], k]
            s = max(s, max(a, b, c) - min(a, b, c))
        size += s
    return lo, hi, size / max(F.shape[0], 1)


@njit(cache=True)
def _vertex_cells(V, active, lo, cell, dims):
    """The ``active`` vertices by cell of a dense grid (counting sort): cell ``c`` holds
    ``order[start[c]:start[c + 1]]``, cells numbered ``x + nx (y + ny z)``."""
    nx, ny = dims[0], dims[1]
    ncell = dims[0] * dims[1] * dims[2]
    start = np.zeros(ncell + 1, np.int64)
    key = np.empty(active.shape[0], np.int64)
    for j in range(active.shape[0]):
        i = active[j]
        cx = min(np.int64(np.floor((V[i, 0] - lo[0]) / cell)), dims[0] - 1)
        cy = min(np.int64(np.floor((V[i, 1] - lo[1]) / cell)), dims[1] - 1)
        cz = min(np.int64(np.floor((V[i, 2] - lo[2]) / cell)), dims[2] - 1)
        key[j] = cx + nx * (cy + ny * cz)
        start[key[j] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    order = np.empty(active.shape[0], np.int64)
    fill = start[:-1].copy()
    for j in range(active.shape[0]):
        order[fill[key[j]]] = active[j]
        fill[key[j]] += 1
    return order, start


@njit(cache=True)
def _close_pairs(V, F, order, start, lo, cell, dims, r, ring_ptr, ring_idx):
    """Pairs ``(i, f)`` of a vertex and a face closer than ``r``, no corner of ``f`` within the
    k-ring of ``i``.

    ``order``/``start`` are :func:`_vertex_cells`' dense grid; each face scans the cells its box,
    grown by ``r``, overlaps (a row of cells along x is one contiguous run of ``order``). The k-rings
    are symmetric, so the vertices near ``f`` on the mesh are those stamped from its corners' rows.
    """
    r2 = r * r
    nx, ny = dims[0], dims[1]
    cap = max(64, len(order))
    out = np.empty((cap, 2), np.int64)
    cnt = 0
    stamp = np.full(V.shape[0], -1, np.int64)
    c0 = np.empty(3, np.int64)
    c1 = np.empty(3, np.int64)
    blo = np.empty(3)
    bhi = np.empty(3)
    for f in range(F.shape[0]):
        for k in range(3):
            blo[k] = min(V[F[f, 0], k], V[F[f, 1], k], V[F[f, 2], k]) - r
            bhi[k] = max(V[F[f, 0], k], V[F[f, 1], k], V[F[f, 2], k]) + r
            c0[k] = max(np.int64(np.floor((blo[k] - lo[k]) / cell)), 0)
            c1[k] = min(np.int64(np.floor((bhi[k] - lo[k]) / cell)), dims[k] - 1)
        for u in range(3):
            w = F[f, u]
            for jj in range(ring_ptr[w], ring_ptr[w + 1]):
                stamp[ring_idx[jj]] = f
        for z in range(c0[2], c1[2] + 1):
            for y in range(c0[1], c1[1] + 1):
                row = nx * (y + ny * z)
                for ii in range(start[row + c0[0]], start[row + c1[0] + 1]):
                    i = order[ii]
                    if (V[i, 0] < blo[0] or V[i, 0] > bhi[0] or V[i, 1] < blo[1] or V[i, 1] > bhi[1]
                            or V[i, 2] < blo[2] or V[i, 2] > bhi[2]):
                        continue  # outside the grown box: farther than r
                    if stamp[i] == f:
                        continue  # a corner of f is within the k-ring of i
                    ex, ey, ez, _, _, _ = _point_face_gap(V, F, i, f)
                    if ex * ex + ey * ey + ez * ez >= r2:
                        continue
                    if cnt == cap:
                        cap *= 2
                        grown = np.empty((cap, 2), np.int64)
                        grown[:cnt] = out[:cnt]
                        out = grown
                    out[cnt, 0] = i
                    out[cnt, 1] = f
                    cnt += 1
    return out[:cnt].copy()


@njit(cache=True)
def _pair_energy(V, F, pairs, d0, k, G):
    """``0.5 k sum (d0 - d)^2`` over vertex-face pairs at distance ``d < d0``; adds the gradient
    into ``G``. The distance to the closest point is C1 and its gradient moves the closest point's
    corners by its weights (the weights are optimal, so their own change does not count)."""
    E = 0.0
    for p in range(pairs.shape[0]):
        i = pairs[p, 0]
        f = pairs[p, 1]
        ex, ey, ez, wa, wb, wc = _point_face_gap(V, F, i, f)
        dd = ex * ex + ey * ey + ez * ez
        if dd >= d0 * d0:
            continue
        d = np.sqrt(dd)
        gap = d0 - d
        E += 0.5 * k * gap * gap
        if d > 0.0:  # the vertex on the face: no defined direction, no force
            s = -k * gap / d
            for c in range(3):
                g = s * (ex if c == 0 else (ey if c == 1 else ez))
                G[i, c] += g
                G[F[f, 0], c] -= wa * g
                G[F[f, 1], c] -= wb * g
                G[F[f, 2], c] -= wc * g
    return E


@njit(cache=True)
def _moved_beyond(V, Vref, limit):
    """Whether some vertex moved more than ``limit`` from ``Vref``."""
    l2 = limit * limit
    for i in range(V.shape[0]):
        ex = V[i, 0] - Vref[i, 0]
        ey = V[i, 1] - Vref[i, 1]
        ez = V[i, 2] - Vref[i, 2]
        if ex * ex + ey * ey + ez * ez > l2:
            return True
    return False


class SelfContact:
    """Vertex-face repulsion between parts of a surface that are far apart along it.

    Energy ``E = 0.5 * stiffness * sum_{(i,f)} (d0 - dist(x_i, f))**2`` over pairs of a vertex and a
    triangle closer than ``d0`` with no corner of ``f`` within ``rings`` edges of ``i`` (C1 in ``V``).
    The distance is to the closest point of the triangle, so a vertex cannot slip through a face
    between its corners, as it could between vertices repelling only each other (the centre of a
    triangle of edge ``h`` is ``h / sqrt 3`` from its corners, more than the default ``d0 = h / 2``).

    Parameters
    ----------
    F : (m, 3) int
        Faces (manifold, consistently oriented: the topology comes from :func:`build_topology`).
    n_vertices : int
        Number of vertices; vertices referenced by no face take no part in contact.
    d0 : float
        Contact distance, > 0; comparable to the edge length (the default is half of it).
    stiffness : float
        Repulsion stiffness (energy / length**2), >= 0.
    rings : int
        Pairs within this many edges of each other never interact, >= 0. It must cover the
        neighbours closer than ``d0`` on a flat sheet: ``rings >= d0 / (shortest edge)`` is safe.
    skin : float
        The candidate list holds pairs closer than ``d0 * (1 + skin)``, >= 0. It stays exact while no
        vertex moves more than ``skin * d0 / 2`` from where it was at the last :meth:`update`;
        :meth:`energy` rebuilds it itself beyond that. Only the cost depends on it (the energy sums
        the pairs nearer than ``d0``, whatever the list holds beyond them): 1 halved the rebuilds of
        a Newton kale against 0.5, for a list whose radius stays within 3 rings of the edge.
    links : (k, 2) int or None
        Welds ``(i, j)`` between sheets that are separate in ``F`` but joined in the model (a leaf
        blade's base vertex ``i`` and its nearest stem vertex ``j``): ``i`` never interacts with
        ``j`` or ``j``'s neighbours. Only those pairs: the rest of the blade still meets the stem.
    """

    def __init__(self, F, n_vertices: int, d0: float, stiffness: float, rings: int = 3,
                 skin: float = 1.0, links=None):
        n = int(n_vertices)
        if n != n_vertices or n < 1:
            raise ValueError(f"n_vertices must be a positive integer, got {n_vertices!r}")
        F = _check_faces(F, n)
        d0 = float(d0)
        if not np.isfinite(d0) or d0 <= 0.0:
            raise ValueError(f"d0 must be a finite number > 0, got {d0!r}")
        k = float(stiffness)
        if not np.isfinite(k) or k < 0.0:
            raise ValueError(f"stiffness must be a finite number >= 0, got {stiffness!r}")
        if int(rings) != rings or rings < 0:
            raise ValueError(f"rings must be an integer >= 0, got {rings!r}")
        skin = float(skin)
        if not np.isfinite(skin) or skin < 0.0:
            raise ValueError(f"skin must be a finite number >= 0, got {skin!r}")
        self.n_vertices = n
        self.d0 = d0
        self.stiffness = k
        self.rings = int(rings)
        self.skin = skin
        self._active = np.unique(F)
        self._F = F
        links = np.empty((0, 2), np.int64) if links is None else np.asarray(links, dtype=np.int64).reshape(-1, 2)
        if links.size and (links.min() < 0 or links.max() >= n):
            raise ValueError(f"links must index vertices in [0, {n}), got [{links.min()}, {links.max()}]")
        self._ring_ptr, self._ring_idx = self._k_rings(F, n, self.rings, links)
        self._pairs = np.empty((0, 2), np.int64)
        self._Vref: np.ndarray | None = None

    @staticmethod
    def _k_rings(F: np.ndarray, n: int, rings: int, links: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """CSR rows (sorted) of the vertices within ``rings`` edges of each vertex, plus for each
        link ``(i, j)`` the closed 1-ring of ``j`` in row ``i`` (and ``i`` in theirs)."""
        import scipy.sparse as sp

        step = vertex_adjacency(build_topology(F, n).E, n) + sp.identity(n, format="csr")
        R = sp.identity(n, format="csr")
        for _ in range(rings):
            R = R @ step
            R.data[:] = 1.0  # keep the pattern only; path counts would grow without bound
        if len(links):
            L = sp.csr_matrix((np.ones(len(links)), (links[:, 0], links[:, 1])), shape=(n, n)) @ step
            R = R + L + L.T
            R.data[:] = 1.0
        R = sp.csr_matrix(R)
        R.sort_indices()
        return R.indptr.astype(np.int64), R.indices.astype(np.int64)

    @property
    def pairs(self) -> np.ndarray:
        """``(p, 2) int64`` candidate pairs ``(vertex, face)`` from the last rebuild, sorted."""
        return self._pairs

    def update(self, V: np.ndarray) -> None:
        """Rebuild the candidate pairs: all far-apart vertex-face pairs closer than ``d0 * (1 + skin)``.

        Parameters
        ----------
        V : (n, 3) float64
        """
        V = _check_vertices(V, self.n_vertices)
        r = self.d0 * (1.0 + self.skin)
        if len(self._active) == 0:
            self._pairs = np.empty((0, 2), np.int64)
            self._Vref = V.copy()
            return
        # cells about a triangle wide: each triangle's grown box then spans ~3 cells per axis; no
        # more cells than DENSE_CELLS per vertex (a wider cell costs scans, never pairs)
        lo, hi, size = _extent(V, self._F, self._active)
        cell, dims = _grid(lo, hi, max(r, size))
        while int(np.prod(dims)) > DENSE_CELLS * len(self._active) + 4096:
            cell, dims = _grid(lo, hi, 1.25 * cell)
        order, start = _vertex_cells(V, self._active, lo, cell, dims)
        pairs = _close_pairs(V, self._F, order, start, lo, cell, dims, r, self._ring_ptr, self._ring_idx)
        self._pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
        self._Vref = V.copy()

    def energy(self, V: np.ndarray) -> tuple[float, np.ndarray]:
        """Contact energy and its exact gradient.

        Rebuilds the candidate list first if some vertex moved more than ``skin * d0 / 2`` since the
        last :meth:`update`, so the result is always the exact energy of ``V``.

        Parameters
        ----------
        V : (n, 3) float64

        Returns
        -------
        E : float
        G : (n, 3) float64
        """
        V = _check_vertices(V, self.n_vertices)
        if self._Vref is None or _moved_beyond(V, self._Vref, 0.5 * self.skin * self.d0):
            self.update(V)
        G = np.zeros_like(V)
        E = _pair_energy(V, self._F, self._pairs, self.d0, self.stiffness, G)
        return float(E), G


# --------------------------------------------------------------------------------------------------
# Triangle-triangle intersection (Guigue & Devillers 2003, closed triangles)
# --------------------------------------------------------------------------------------------------


@njit(cache=True)
def _orient3(a, b, c, d):
    """``((a - c) x (b - c)) . (d - c)``: sign of ``d`` against the plane of ``a, b, c``."""
    ux = a[0] - c[0]
    uy = a[1] - c[1]
    uz = a[2] - c[2]
    vx = b[0] - c[0]
    vy = b[1] - c[1]
    vz = b[2] - c[2]
    return ((uy * vz - uz * vy) * (d[0] - c[0]) + (uz * vx - ux * vz) * (d[1] - c[1])
            + (ux * vy - uy * vx) * (d[2] - c[2]))


@njit(cache=True)
def _check_min_max(p1, q1, r1, p2, q2, r2):
    # Canonical form: p1 (resp. p2) alone on its side of the other plane; the two intervals on the
    # planes' common line overlap iff these two orientation tests pass.
    if _orient3(p2, p1, q1, q2) > 0.0:
        return False
    if _orient3(p2, r1, p1, r2) > 0.0:
        return False
    return True


@njit(cache=True)
def _orient2(ax, ay, bx, by, cx, cy):
    return (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)


@njit(cache=True)
def _segments_meet_2d(ax, ay, bx, by, cx, cy, dx, dy):
    """Closed segments ``ab`` and ``cd`` share a point."""
    o1 = _orient2(ax, ay, bx, by, cx, cy)
    o2 = _orient2(ax, ay, bx, by, dx, dy)
    o3 = _orient2(cx, cy, dx, dy, ax, ay)
    o4 = _orient2(cx, cy, dx, dy, bx, by)
    if ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)) and \
            ((o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0)):
        return True
    # Collinear touching: an end point on the other segment.
    if o1 == 0.0 and min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by):
        return True
    if o2 == 0.0 and min(ax, bx) <= dx <= max(ax, bx) and min(ay, by) <= dy <= max(ay, by):
        return True
    if o3 == 0.0 and min(cx, dx) <= ax <= max(cx, dx) and min(cy, dy) <= ay <= max(cy, dy):
        return True
    if o4 == 0.0 and min(cx, dx) <= bx <= max(cx, dx) and min(cy, dy) <= by <= max(cy, dy):
        return True
    return False


@njit(cache=True)
def _point_in_tri_2d(px, py, T):
    """Point inside or on the closed 2D triangle ``T : (3, 2)`` (never for a degenerate one)."""
    if _orient2(T[0, 0], T[0, 1], T[1, 0], T[1, 1], T[2, 0], T[2, 1]) == 0.0:
        return False  # degenerate: its edges alone decide
    pos = 0
    neg = 0
    for e in range(3):
        a = T[e]
        b = T[(e + 1) % 3]
        o = _orient2(a[0], a[1], b[0], b[1], px, py)
        if o > 0.0:
            pos += 1
        elif o < 0.0:
            neg += 1
    return pos == 0 or neg == 0


@njit(cache=True)
def _coplanar_tri_tri(p1, q1, r1, p2, q2, r2, nx, ny, nz):
    """Overlap of two coplanar triangles, projected on the axis plane where normal ``n`` is largest."""
    ax = abs(nx)
    ay = abs(ny)
    az = abs(nz)
    if ax >= ay and ax >= az:
        u, v = 1, 2
    elif ay >= az:
        u, v = 0, 2
    else:
        u, v = 0, 1
    A = np.empty((3, 2))
    B = np.empty((3, 2))
    for k, P in enumerate((p1, q1, r1)):
        A[k, 0] = P[u]
        A[k, 1] = P[v]
    for k, P in enumerate((p2, q2, r2)):
        B[k, 0] = P[u]
        B[k, 1] = P[v]
    for i in range(3):
        a = A[i]
        b = A[(i + 1) % 3]
        for j in range(3):
            c = B[j]
            d = B[(j + 1) % 3]
            if _segments_meet_2d(a[0], a[1], b[0], b[1], c[0], c[1], d[0], d[1]):
                return True
    # No edges meet: either one triangle lies inside the other or they are apart.
    return _point_in_tri_2d(A[0, 0], A[0, 1], B) or _point_in_tri_2d(B[0, 0], B[0, 1], A)


@njit(cache=True)
def _tri_tri_canonical(p1, q1, r1, p2, q2, r2, dp2, dq2, dr2, nx, ny, nz):
    """Permute T2 so that ``p2`` is alone on its side of T1's plane (T1 already canonical)."""
    if dp2 > 0.0:
        if dq2 > 0.0:
            return _check_min_max(p1, r1, q1, r2, p2, q2)
        if dr2 > 0.0:
            return _check_min_max(p1, r1, q1, q2, r2, p2)
        return _check_min_max(p1, q1, r1, p2, q2, r2)
    if dp2 < 0.0:
        if dq2 < 0.0:
            return _check_min_max(p1, q1, r1, r2, p2, q2)
        if dr2 < 0.0:
            return _check_min_max(p1, q1, r1, q2, r2, p2)
        return _check_min_max(p1, r1, q1, p2, q2, r2)
    if dq2 < 0.0:
        if dr2 >= 0.0:
            return _check_min_max(p1, r1, q1, q2, r2, p2)
        return _check_min_max(p1, q1, r1, p2, q2, r2)
    if dq2 > 0.0:
        if dr2 > 0.0:
            return _check_min_max(p1, r1, q1, p2, q2, r2)
        return _check_min_max(p1, q1, r1, q2, r2, p2)
    if dr2 > 0.0:
        return _check_min_max(p1, q1, r1, r2, p2, q2)
    if dr2 < 0.0:
        return _check_min_max(p1, r1, q1, r2, p2, q2)
    # T2 in T1's plane although T1 is not in T2's: only through roundoff; decide in the plane.
    return _coplanar_tri_tri(p1, q1, r1, p2, q2, r2, nx, ny, nz)


@njit(cache=True)
def _snap(d, tol):
    """``d``, or exactly 0 when ``|d| <= tol``."""
    return 0.0 if abs(d) <= tol else d


@njit(cache=True)
def _tri_tri(p1, q1, r1, p2, q2, r2):
    """Whether closed triangles ``(p1, q1, r1)`` and ``(p2, q2, r2)`` intersect.

    Degenerate triangles (exactly zero normal) intersect nothing.
    """
    ux = q2[0] - p2[0]
    uy = q2[1] - p2[1]
    uz = q2[2] - p2[2]
    vx = r2[0] - p2[0]
    vy = r2[1] - p2[1]
    vz = r2[2] - p2[2]
    mx = uy * vz - uz * vy
    my = uz * vx - ux * vz
    mz = ux * vy - uy * vx
    ux = q1[0] - p1[0]
    uy = q1[1] - p1[1]
    uz = q1[2] - p1[2]
    vx = r1[0] - p1[0]
    vy = r1[1] - p1[1]
    vz = r1[2] - p1[2]
    nx = uy * vz - uz * vy
    ny = uz * vx - ux * vz
    nz = ux * vy - uy * vx
    if (mx == 0.0 and my == 0.0 and mz == 0.0) or (nx == 0.0 and ny == 0.0 and nz == 0.0):
        return False
    # Signed distances (times twice the area) of each triangle's corners to the other's plane. One
    # within round-off of the plane is on it: the pieces of a split flat triangle are coplanar, and
    # the signs of their ~1e-17 relative distances would call pieces half an edge apart crossing.
    ext = 0.0
    for P in (q1, r1, p2, q2, r2):
        for k in range(3):
            ext = max(ext, abs(P[k] - p1[k]))
    tol2 = COPLANAR_REL * ext * np.sqrt(mx * mx + my * my + mz * mz)
    tol1 = COPLANAR_REL * ext * np.sqrt(nx * nx + ny * ny + nz * nz)
    dp1 = _snap((p1[0] - p2[0]) * mx + (p1[1] - p2[1]) * my + (p1[2] - p2[2]) * mz, tol2)
    dq1 = _snap((q1[0] - p2[0]) * mx + (q1[1] - p2[1]) * my + (q1[2] - p2[2]) * mz, tol2)
    dr1 = _snap((r1[0] - p2[0]) * mx + (r1[1] - p2[1]) * my + (r1[2] - p2[2]) * mz, tol2)
    if dp1 * dq1 > 0.0 and dp1 * dr1 > 0.0:
        return False
    dp2 = _snap((p2[0] - p1[0]) * nx + (p2[1] - p1[1]) * ny + (p2[2] - p1[2]) * nz, tol1)
    dq2 = _snap((q2[0] - p1[0]) * nx + (q2[1] - p1[1]) * ny + (q2[2] - p1[2]) * nz, tol1)
    dr2 = _snap((r2[0] - p1[0]) * nx + (r2[1] - p1[1]) * ny + (r2[2] - p1[2]) * nz, tol1)
    if dp2 * dq2 > 0.0 and dp2 * dr2 > 0.0:
        return False
    # Permute T1 so that p1 is alone on its side of T2's plane (Guigue & Devillers 2003).
    if dp1 > 0.0:
        if dq1 > 0.0:
            return _tri_tri_canonical(r1, p1, q1, p2, r2, q2, dp2, dr2, dq2, nx, ny, nz)
        if dr1 > 0.0:
            return _tri_tri_canonical(q1, r1, p1, p2, r2, q2, dp2, dr2, dq2, nx, ny, nz)
        return _tri_tri_canonical(p1, q1, r1, p2, q2, r2, dp2, dq2, dr2, nx, ny, nz)
    if dp1 < 0.0:
        if dq1 < 0.0:
            return _tri_tri_canonical(r1, p1, q1, p2, q2, r2, dp2, dq2, dr2, nx, ny, nz)
        if dr1 < 0.0:
            return _tri_tri_canonical(q1, r1, p1, p2, q2, r2, dp2, dq2, dr2, nx, ny, nz)
        return _tri_tri_canonical(p1, q1, r1, p2, r2, q2, dp2, dr2, dq2, nx, ny, nz)
    if dq1 < 0.0:
        if dr1 >= 0.0:
            return _tri_tri_canonical(q1, r1, p1, p2, r2, q2, dp2, dr2, dq2, nx, ny, nz)
        return _tri_tri_canonical(p1, q1, r1, p2, q2, r2, dp2, dq2, dr2, nx, ny, nz)
    if dq1 > 0.0:
        if dr1 > 0.0:
            return _tri_tri_canonical(p1, q1, r1, p2, r2, q2, dp2, dr2, dq2, nx, ny, nz)
        return _tri_tri_canonical(q1, r1, p1, p2, q2, r2, dp2, dq2, dr2, nx, ny, nz)
    if dr1 > 0.0:
        return _tri_tri_canonical(r1, p1, q1, p2, q2, r2, dp2, dq2, dr2, nx, ny, nz)
    if dr1 < 0.0:
        return _tri_tri_canonical(r1, p1, q1, p2, r2, q2, dp2, dr2, dq2, nx, ny, nz)
    return _coplanar_tri_tri(p1, q1, r1, p2, q2, r2, nx, ny, nz)


@njit(cache=True)
def _tri_tri_batch(A, B):
    out = np.empty(A.shape[0], np.bool_)
    for i in range(A.shape[0]):
        out[i] = _tri_tri(A[i, 0], A[i, 1], A[i, 2], B[i, 0], B[i, 1], B[i, 2])
    return out


def triangles_intersect(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Pairwise intersection test of closed triangles (touching counts).

    Parameters
    ----------
    A, B : (p, 3, 3) float64
        ``A[i]`` and ``B[i]`` are the corners of the ``i``-th pair's triangles.

    Returns
    -------
    hit : (p,) bool
    """
    A = np.ascontiguousarray(A, dtype=np.float64)
    B = np.ascontiguousarray(B, dtype=np.float64)
    if A.ndim != 3 or A.shape[1:] != (3, 3) or A.shape != B.shape:
        raise ValueError(f"triangles must both have shape (p, 3, 3), got {A.shape} and {B.shape}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise ValueError("triangle corners must be finite")
    return _tri_tri_batch(A, B)


@njit(cache=True)
def _fill_cells(c0, c1, dims):
    """Cell keys ``(e,)`` and triangle ids ``(e,)`` of every (cell, triangle) AABB overlap."""
    m = c0.shape[0]
    total = 0
    for t in range(m):
        total += (c1[t, 0] - c0[t, 0] + 1) * (c1[t, 1] - c0[t, 1] + 1) * (c1[t, 2] - c0[t, 2] + 1)
    keys = np.empty(total, np.int64)
    tris = np.empty(total, np.int64)
    e = 0
    for t in range(m):
        for z in range(c0[t, 2], c1[t, 2] + 1):
            for y in range(c0[t, 1], c1[t, 1] + 1):
                for x in range(c0[t, 0], c1[t, 0] + 1):
                    keys[e] = x + dims[0] * (y + dims[1] * z)
                    tris[e] = t
                    e += 1
    return keys, tris


@njit(cache=True)
def _grid_tri_pairs(V, F, lo_t, hi_t, keys, tris, lo, cell, dims):
    """Intersecting pairs of vertex-disjoint triangles, each tested in exactly one cell."""
    cap = 64
    out = np.empty((cap, 2), np.int64)
    cnt = 0
    n = keys.shape[0]
    s = 0
    nx, ny = dims[0], dims[1]
    while s < n:
        e = s + 1
        while e < n and keys[e] == keys[s]:
            e += 1
        key = keys[s]
        cx = key % nx
        cy = (key // nx) % ny
        cz = key // (nx * ny)
        for a in range(s, e):
            t1 = tris[a]
            for b in range(a + 1, e):
                t2 = tris[b]
                # AABB overlap; the overlap's low corner names the single cell that tests the pair.
                ok = True
                for k in range(3):
                    if lo_t[t1, k] > hi_t[t2, k] or lo_t[t2, k] > hi_t[t1, k]:
                        ok = False
                if not ok:
                    continue
                own = True
                for k in range(3):
                    c = min(np.int64(np.floor((max(lo_t[t1, k], lo_t[t2, k]) - lo[k]) / cell)),
                            dims[k] - 1)
                    ck = cx if k == 0 else (cy if k == 1 else cz)
                    if c != ck:
                        own = False
                if not own:
                    continue
                shared = False
                for i in range(3):
                    for j in range(3):
                        if F[t1, i] == F[t2, j]:
                            shared = True
                if shared:
                    continue
                if _tri_tri(V[F[t1, 0]], V[F[t1, 1]], V[F[t1, 2]],
                            V[F[t2, 0]], V[F[t2, 1]], V[F[t2, 2]]):
                    if cnt == cap:
                        cap *= 2
                        grown = np.empty((cap, 2), np.int64)
                        grown[:cnt] = out[:cnt]
                        out = grown
                    out[cnt, 0] = min(t1, t2)
                    out[cnt, 1] = max(t1, t2)
                    cnt += 1
        s = e
    return out[:cnt].copy()


def intersecting_face_pairs(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Pairs of triangles that share no vertex and intersect (closed triangles).

    Triangles sharing a vertex are never reported, even if they also cross elsewhere.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int

    Returns
    -------
    pairs : (q, 2) int64
        Face indices ``f < g``, sorted lexicographically.
    """
    V = _check_vertices(V)
    F = _check_faces(F, len(V))
    if len(F) < 2:
        return np.empty((0, 2), np.int64)
    T = V[F]
    lo_t = T.min(axis=1)
    hi_t = T.max(axis=1)
    lo = lo_t.min(axis=0)
    # About one triangle per cell along each axis keeps both the cell lists and their pairs short.
    size = float((hi_t - lo_t).max(axis=1).mean())
    if size == 0.0:
        size = 1.0
    cell, dims = _grid(lo, hi_t.max(axis=0), size)
    c0 = np.minimum(np.floor((lo_t - lo) / cell).astype(np.int64), dims - 1)
    c1 = np.minimum(np.floor((hi_t - lo) / cell).astype(np.int64), dims - 1)
    keys, tris = _fill_cells(c0, c1, dims)
    srt = np.argsort(keys, kind="stable")
    pairs = _grid_tri_pairs(V, F, lo_t, hi_t, keys[srt], tris[srt], lo, cell, dims)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def count_intersections(V: np.ndarray, F: np.ndarray) -> int:
    """Number of pairs of vertex-disjoint triangles that intersect (see :func:`intersecting_face_pairs`).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int

    Returns
    -------
    count : int
    """
    return int(len(intersecting_face_pairs(V, F)))


class ContactTerm(EnergyTerm):
    """Self-contact repulsion (:class:`SelfContact`); its candidate pairs follow the shape."""

    name, load, follows_shape = "contact", True, True

    def __init__(self, contact: SelfContact):
        self.contact = contact

    @classmethod
    def build(cls, obj):
        return None if obj.contact is None else cls(obj.contact)

    def linearise(self, V):
        self.contact.update(V)

    def energy(self, V, G):
        Ec, Gc = self.contact.energy(V)
        G += Gc
        return Ec
