"""Mesh topology and geometry: pure array functions.

Conventions used everywhere in growcli:

- ``V : (n, 3) float64`` vertex positions, ``F : (m, 3) int64`` faces, counter-clockwise seen from
  the side the normal points to.
- ``E : (k, 2) int64`` unique undirected edges with ``E[:, 0] < E[:, 1]``, sorted lexicographically,
  so the same face array always yields the same edge order.
- ``FE : (m, 3) int64``: ``FE[f, i]`` is the edge *opposite* corner ``i`` of face ``f``, i.e. the edge
  joining ``F[f, (i+1)%3]`` and ``F[f, (i+2)%3]``.
- ``EF : (k, 2) int64``: the faces on either side of each edge, ``-1`` on a boundary. ``EF[e, 0]``
  traverses the edge as ``E[e,0] -> E[e,1]``; ``EF[e, 1]`` traverses it the other way.
- ``EO : (k, 2) int64``: the vertex opposite the edge in ``EF[e, 0]`` / ``EF[e, 1]`` (``-1`` if none).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np


class MeshError(ValueError):
    """A mesh that cannot be simulated (non-manifold, degenerate, inconsistent...)."""


class OverBudget(RuntimeError):
    """A solve or a remesh stopped inside its loop by a budget (``limits.max_seconds``,
    ``limits.max_vertices``) it was given: the message says which, with the figures."""


def edge_keys(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """Order-independent int64 keys of undirected edges ``(a, b)`` on ``n`` vertices."""
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    return np.minimum(a, b) * np.int64(n) + np.maximum(a, b)


def merge_equal_vertices(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge bit-equal vertices, keeping first-occurrence order.

    Parameters
    ----------
    V : (n, 3) float64

    Returns
    -------
    keep : (n',) int64
        The first copy of each distinct position, in order: the merged vertices are ``V[keep]``.
    new : (n,) int64
        Each old vertex's merged index (re-index faces with ``new[F]``).
    """
    _, first, inverse = np.unique(V, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # unique rows in the order they first appear
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return first[order], rank[inverse.reshape(-1)]


@dataclass(frozen=True)
class Topology:
    """Connectivity derived from ``F`` alone (see module docstring for the conventions)."""

    n_vertices: int
    F: np.ndarray
    E: np.ndarray
    FE: np.ndarray
    EF: np.ndarray
    EO: np.ndarray

    @property
    def keys(self) -> np.ndarray:
        """``(k,) int64`` sorted keys of ``E`` (see :func:`edge_keys`)."""
        return edge_keys(self.E[:, 0], self.E[:, 1], self.n_vertices)

    @property
    def boundary_edges(self) -> np.ndarray:
        """``(k,) bool``: edges with a single adjacent face."""
        return (self.EF[:, 0] < 0) | (self.EF[:, 1] < 0)

    @property
    def interior_edges(self) -> np.ndarray:
        """``(k,) bool``: edges with two adjacent faces (the hinges of the bending energy)."""
        return ~self.boundary_edges

    @property
    def boundary_vertices(self) -> np.ndarray:
        """``(n,) bool``: vertices on a boundary edge."""
        mask = np.zeros(self.n_vertices, dtype=bool)
        mask[self.E[self.boundary_edges].ravel()] = True
        return mask

    @property
    def is_closed(self) -> bool:
        return not bool(self.boundary_edges.any())


def build_topology(F: np.ndarray, n_vertices: int) -> Topology:
    """Edges, face-edge and edge-face maps of a manifold, consistently oriented mesh.

    Parameters
    ----------
    F : (m, 3) int
        Faces.
    n_vertices : int
        Number of vertices (some may be unreferenced).

    Raises
    ------
    MeshError
        If a face index is out of range, an edge has more than two faces or two faces traverse it
        in the same direction.
    """
    F = np.ascontiguousarray(F, dtype=np.int64)
    m = len(F)
    if m and (F.min() < 0 or F.max() >= n_vertices):  # the kernel does not check its indices
        raise MeshError(f"face vertex index out of range [0, {int(n_vertices)})")
    E, inverse, counts, EF, EO, collide = _topology_kernel(F, int(n_vertices))
    if m and counts.max() > 2:
        bad = int(np.flatnonzero(counts > 2)[0])
        raise MeshError(f"non-manifold edge ({int(E[bad, 0])}, {int(E[bad, 1])}) is shared by {counts[bad]} faces")
    if m and collide.any():
        # two half-edges landing on the same (edge, side) means inconsistent orientation
        bad = int(np.flatnonzero(collide)[0])
        faces = np.flatnonzero(inverse == bad) // 3
        raise MeshError(
            f"inconsistent orientation: faces {int(faces[0])} and {int(faces[1])} traverse edge "
            f"({int(E[bad, 0])}, {int(E[bad, 1])}) in the same direction"
        )
    return Topology(n_vertices=int(n_vertices), F=F, E=E, FE=inverse.reshape(m, 3), EF=EF, EO=EO)


@nb.njit(cache=True)
def _topology_kernel(F, n):
    """Unique edges of the half-edges of ``F`` in lexicographic order, by a bucket sort on the
    lower endpoint (a vertex has a handful of edges) instead of ``np.unique`` over all keys: the
    remesher rebuilds the topology after every batch (docs/engine.md, "Cost of a growth step").

    Half-edge ``3f + i`` is opposite corner ``i`` of face ``f`` and runs ``F[f, i+1] -> F[f, i+2]``.
    Returns ``E, inverse (3m,), counts (k,), EF, EO, collide (k,)``; ``collide`` flags an edge two
    faces traverse the same way.
    """
    m = F.shape[0]
    h = 3 * m
    lo = np.empty(h, dtype=np.int64)
    hi = np.empty(h, dtype=np.int64)
    ptr = np.zeros(n + 1, dtype=np.int64)
    for f in range(m):
        for i in range(3):
            a = F[f, (i + 1) % 3]
            b = F[f, (i + 2) % 3]
            j = 3 * f + i
            lo[j] = min(a, b)
            hi[j] = max(a, b)
            ptr[lo[j] + 1] += 1
    for v in range(n):
        ptr[v + 1] += ptr[v]
    fill = ptr[:-1].copy()
    order = np.empty(h, dtype=np.int64)
    for j in range(h):  # half-edges in index order: the buckets are stable
        order[fill[lo[j]]] = j
        fill[lo[j]] += 1
    inverse = np.empty(h, dtype=np.int64)
    k = 0
    for v in range(n):
        s, e = ptr[v], ptr[v + 1]
        for x in range(s + 1, e):  # stable insertion sort of the bucket by the upper endpoint
            y = order[x]
            z = x - 1
            while z >= s and hi[order[z]] > hi[y]:
                order[z + 1] = order[z]
                z -= 1
            order[z + 1] = y
        for x in range(s, e):
            if x > s and hi[order[x]] == hi[order[x - 1]]:
                inverse[order[x]] = k - 1
            else:
                inverse[order[x]] = k
                k += 1
    E = np.empty((k, 2), dtype=np.int64)
    counts = np.zeros(k, dtype=np.int64)
    EF = np.full((k, 2), -1, dtype=np.int64)
    EO = np.full((k, 2), -1, dtype=np.int64)
    collide = np.zeros(k, dtype=np.bool_)
    for j in range(h):
        e = inverse[j]
        E[e, 0] = lo[j]
        E[e, 1] = hi[j]
        counts[e] += 1
        f = j // 3
        side = 0 if F[f, (j % 3 + 1) % 3] < F[f, (j % 3 + 2) % 3] else 1
        if EF[e, side] >= 0:
            collide[e] = True
        EF[e, side] = f
        EO[e, side] = F[f, j % 3]
    return E, inverse, counts, EF, EO, collide


def edge_lengths(V: np.ndarray, E: np.ndarray) -> np.ndarray:
    """``(k,) float64`` current lengths of edges ``E : (k, 2)``."""
    return _edge_lengths_kernel(np.ascontiguousarray(V, dtype=np.float64), np.ascontiguousarray(E, dtype=np.int64))


@nb.njit(cache=True)
def _edge_lengths_kernel(V, E):
    # the sum in np.linalg.norm's order: bit-identical to the numpy form, without its temporaries
    out = np.empty(E.shape[0])
    for e in range(E.shape[0]):
        a, b = E[e, 0], E[e, 1]
        d0 = V[b, 0] - V[a, 0]
        d1 = V[b, 1] - V[a, 1]
        d2 = V[b, 2] - V[a, 2]
        out[e] = np.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
    return out


def face_normals(V: np.ndarray, F: np.ndarray, unit: bool = True) -> np.ndarray:
    """``(m, 3)`` face normals; with ``unit=False`` their length is twice the face area."""
    return _face_normals_kernel(np.ascontiguousarray(V, dtype=np.float64), np.ascontiguousarray(F, dtype=np.int64),
                                unit)


@nb.njit(cache=True)
def _face_normals_kernel(V, F, unit):
    # np.cross and np.linalg.norm's operations in their order: bit-identical to the numpy form
    N = np.empty((F.shape[0], 3))
    for f in range(F.shape[0]):
        i, j, k = F[f, 0], F[f, 1], F[f, 2]
        a0 = V[j, 0] - V[i, 0]
        a1 = V[j, 1] - V[i, 1]
        a2 = V[j, 2] - V[i, 2]
        b0 = V[k, 0] - V[i, 0]
        b1 = V[k, 1] - V[i, 1]
        b2 = V[k, 2] - V[i, 2]
        n0 = a1 * b2 - a2 * b1
        n1 = a2 * b0 - a0 * b2
        n2 = a0 * b1 - a1 * b0
        if unit:
            norm = np.sqrt((n0 * n0 + n1 * n1) + n2 * n2)
            if not norm > 0:
                norm = 1.0
            n0 = n0 / norm
            n1 = n1 / norm
            n2 = n2 / norm
        N[f, 0] = n0
        N[f, 1] = n1
        N[f, 2] = n2
    return N


def face_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``(m,) float64`` triangle areas."""
    return 0.5 * np.linalg.norm(face_normals(V, F, unit=False), axis=1)


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``(n, 3)`` unit area-weighted vertex normals (zero for isolated vertices)."""
    VN = scatter_faces(F, face_normals(V, F, unit=False), len(V))
    norm = np.linalg.norm(VN, axis=1, keepdims=True)
    return VN / np.where(norm > 0, norm, 1.0)


def vertex_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``(n,)`` barycentric vertex areas (a third of each incident face).

    Used as the vertex area ``A_v`` of the bending and pressure terms: unlike mixed Voronoi areas it
    is smooth in ``V``, which keeps the energies' gradients exact and the line search well behaved.
    """
    return scatter_faces(F, face_areas(V, F) / 3.0, len(V))


def scatter_faces(F: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """``(n,)`` or ``(n, c)``: each face's ``values : (m,)`` or ``(m, c)`` added to its three corners.

    Adds in exactly ``np.add.at``'s order (corner 0 of every face, then corner 1, then corner 2), so
    results are bit-identical to it, in one compiled pass several times faster."""
    F = np.ascontiguousarray(F, dtype=np.int64)
    vals = np.ascontiguousarray(values, dtype=np.float64)
    out = _scatter_faces_kernel(F, vals.reshape(len(vals), -1), n)
    return out[:, 0] if vals.ndim == 1 else out


@nb.njit(cache=True)
def _scatter_faces_kernel(F, vals, n):
    out = np.zeros((n, vals.shape[1]))
    for i in range(3):
        for f in range(F.shape[0]):
            v = F[f, i]
            for c in range(vals.shape[1]):
                out[v, c] += vals[f, c]
    return out


#: Growth can break the triangle inequality of a rest triangle; such a triangle is replaced by the
#: nearest valid, nearly flat one, its longest edge at most ``1 − MIN_REST_SLACK`` times the sum of
#: the other two, so every rest quantity built on it (stiffness, areas, hinge weights) stays finite.
MIN_REST_SLACK = 1e-3


def clamp_rest_triangles(rest_len_face: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rest triangles made valid (see :data:`MIN_REST_SLACK`).

    Parameters
    ----------
    rest_len_face : (m, 3) float64
        Rest length of the edge opposite each corner.

    Returns
    -------
    L : (m, 3) float64
        The lengths, each at most ``(1 − MIN_REST_SLACK)`` times the sum of the other two.
    clamped : (m,) bool
        Triangles that were changed.
    """
    L = np.array(rest_len_face, dtype=np.float64)
    limit = (1.0 - MIN_REST_SLACK) * (L.sum(axis=1, keepdims=True) - L)
    bad = L > limit
    return np.minimum(L, limit), bad.any(axis=1)


def rest_triangle_areas(Lbar: np.ndarray, FE: np.ndarray) -> np.ndarray:
    """``(m,)`` areas of the rest triangles from rest edge lengths (Heron, on the clamped triangles
    of :func:`clamp_rest_triangles`: a broken triangle has a small area, never zero)."""
    L, _ = clamp_rest_triangles(Lbar[FE])
    a, b, c = L[:, 0], L[:, 1], L[:, 2]
    s2 = (a + b + c) * (-a + b + c) * (a - b + c) * (a + b - c)
    return 0.25 * np.sqrt(np.maximum(s2, 0.0))


def vertex_adjacency(E: np.ndarray, n: int):
    """``scipy.sparse.csr_matrix (n, n)`` symmetric 0/1 vertex adjacency."""
    import scipy.sparse as sp

    data = np.ones(2 * len(E))
    rows = np.concatenate([E[:, 0], E[:, 1]])
    cols = np.concatenate([E[:, 1], E[:, 0]])
    return sp.csr_matrix((data, (rows, cols)), shape=(n, n))
