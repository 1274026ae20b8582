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

import numpy as np


class MeshError(ValueError):
    """A mesh that cannot be simulated (non-manifold, degenerate, inconsistent...)."""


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
        If an edge has more than two faces or two faces traverse it in the same direction.
    """
    F = np.ascontiguousarray(F, dtype=np.int64)
    m = len(F)
    # Directed half-edges: corner i of face f owns the edge opposite it, from F[(i+1)%3] to F[(i+2)%3].
    src = F[:, [1, 2, 0]].ravel()
    dst = F[:, [2, 0, 1]].ravel()
    keys = edge_keys(src, dst, n_vertices)
    uniq, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    if m and counts.max() > 2:
        bad = int(np.flatnonzero(counts > 2)[0])
        a, b = divmod(int(uniq[bad]), n_vertices)
        raise MeshError(f"non-manifold edge ({a}, {b}) is shared by {counts[bad]} faces")
    E = np.stack(np.divmod(uniq, n_vertices), axis=1).astype(np.int64)
    FE = inverse.reshape(m, 3).astype(np.int64)
    forward = src < dst  # half-edge runs E[e,0] -> E[e,1]
    half_face = np.repeat(np.arange(m, dtype=np.int64), 3)
    half_opp = F.ravel()  # corner i is opposite its half-edge
    k = len(uniq)
    EF = np.full((k, 2), -1, dtype=np.int64)
    EO = np.full((k, 2), -1, dtype=np.int64)
    side = np.where(forward, 0, 1)
    # Two half-edges landing on the same (edge, side) means inconsistent orientation.
    slot = inverse * 2 + side
    slot_counts = np.bincount(slot, minlength=2 * k)
    if m and slot_counts.max() > 1:
        bad = int(np.flatnonzero(slot_counts > 1)[0]) // 2
        faces = half_face[inverse == bad]
        raise MeshError(
            f"inconsistent orientation: faces {int(faces[0])} and {int(faces[1])} traverse edge "
            f"({int(E[bad, 0])}, {int(E[bad, 1])}) in the same direction"
        )
    EF[inverse, side] = half_face
    EO[inverse, side] = half_opp
    return Topology(n_vertices=int(n_vertices), F=F, E=E, FE=FE, EF=EF, EO=EO)


def edge_lengths(V: np.ndarray, E: np.ndarray) -> np.ndarray:
    """``(k,) float64`` current lengths of edges ``E : (k, 2)``."""
    return np.linalg.norm(V[E[:, 1]] - V[E[:, 0]], axis=1)


def face_normals(V: np.ndarray, F: np.ndarray, unit: bool = True) -> np.ndarray:
    """``(m, 3)`` face normals; with ``unit=False`` their length is twice the face area."""
    N = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    if unit:
        norm = np.linalg.norm(N, axis=1, keepdims=True)
        N = N / np.where(norm > 0, norm, 1.0)
    return N


def face_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``(m,) float64`` triangle areas."""
    return 0.5 * np.linalg.norm(face_normals(V, F, unit=False), axis=1)


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``(n, 3)`` unit area-weighted vertex normals (zero for isolated vertices)."""
    N2 = face_normals(V, F, unit=False)
    VN = np.zeros_like(V)
    for i in range(3):
        np.add.at(VN, F[:, i], N2)
    norm = np.linalg.norm(VN, axis=1, keepdims=True)
    return VN / np.where(norm > 0, norm, 1.0)


def vertex_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``(n,)`` barycentric vertex areas (a third of each incident face).

    Used as the vertex area ``A_v`` of the bending and pressure terms: unlike mixed Voronoi areas it
    is smooth in ``V``, which keeps the energies' gradients exact and the line search well behaved.
    """
    A = face_areas(V, F) / 3.0
    out = np.zeros(len(V))
    for i in range(3):
        np.add.at(out, F[:, i], A)
    return out


def volume(V: np.ndarray, F: np.ndarray) -> float:
    """Signed enclosed volume of a closed, outward-oriented mesh (divergence theorem)."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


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
