"""Adaptive remeshing of a growing surface that carries its reference state through every operation.

Current edge lengths are kept near a target ``h`` by batched passes of edge splits, collapses and flips
(Botsch & Kobbelt 2004, without the tangential smoothing: growth never moves vertices, so neither does
the remesher, except the merged vertex of a collapse). Each pass takes, per operation, a greedy
independent set of candidate edges in priority order, applies it with array operations (numba for
the sequential selection) and rebuilds the topology with :func:`growcli.mesh.build_topology`.
A flip or collapse batch whose new faces would cut through the surface (:mod:`growcli.remeshing.guard`)
is undone and redone without the operations that made them (``stats["refused"]`` counts those).
The target is one length or one per vertex (a sizing field, :mod:`growcli.remeshing.sizing`); an edge's is the
mean of its ends', so a uniform field makes exactly the decisions of the scalar.
Vertex indices stay stable during a call; removed vertices are dropped and everything is renumbered
once at the end (:func:`reorder`).

The rest state is transported, never measured again (:mod:`growcli.remeshing.transport`):

- split (rest ``L̄``): halves ``L̄/2``; new edge to an opposite vertex: the median of the *rest*
  triangle (Stewart), ``m² = (2a² + 2b² − c²)/4``;
- flip: the new diagonal of the two rest triangles unfolded into the plane;
- collapse: every edge that moves with the merged vertex keeps its rest-to-current ratio
  ``L̄ / L`` (its rest length is scaled by how much the move changed its current length), and the
  two pairs of merged edges average their carried rest lengths.

Keeping the ratio, not the rest length, matters for collapses: the merged vertex moves by
``|uv|/2``, and an edge that kept its rest length would gain a strain of up to
``collapse_ratio · h / 2`` out of nothing (measured: it multiplied a relaxed dome's membrane energy by
10^5). With the ratio a relaxed mesh stays relaxed through every operation on a flat region: splits,
flips and collapses are exact there.

Per-vertex fields are interpolated (float: mean of the two endpoints; bool: AND; integer: the value
of the first endpoint ``E[e, 0]``, or of the vertex that is kept). Surface-attached points
``(face, barycentric)`` in faces an operation replaces are moved to the closest point of the faces
that replace it (the same point for a split, and for any operation on a flat region).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..mesh import Topology, build_topology, edge_keys, edge_lengths, vertex_adjacency
from .guard import crossing_faces
from .kernels import (
    csr,
    face_min_angle,
    flip_prefilter,
    greedy_disjoint,
    min_angles,
    relocate_anchors,
    select_collapses,
    select_flips,
)
from .transport import flip_rest_form, split_rest_form, stewart_median, unfolded_diagonal

OPERATIONS = ("split", "collapse", "flip")

# A quality flip must raise the pair's minimum angle by this much (radians): no ping-pong on
# cocircular quads, where both diagonals are equally good up to round-off.
FLIP_MIN_GAIN = 1e-3


@dataclass
class RemeshResult:
    """Remeshed surface and its transported reference state.

    Attributes
    ----------
    V : (n', 3) float64
    F : (m', 3) int64
        Consistently oriented (same orientation as the input).
    rest_len : (k',) float64
        Aligned with ``build_topology(F, n').E``.
    rest_H : (n',) float64
        Rest mean curvature per vertex.
    rest_b : (m', 3) float64 or None
        Rest second fundamental form per face (:mod:`growcli.mechanics.shell`), if one was given.
    fields : dict of str to (n', ...) arrays
    anchor_face : (p,) int64
    anchor_bary : (p, 3) float64
        Barycentrics ``>= 0`` summing to 1, in the corner order of ``F[anchor_face]``.
    stats : dict
        ``splits, collapses, flips, refused`` (flips and collapses left out because their faces
        would cut through the surface), ``passes, converged, n_vertices, n_faces`` and the
        :func:`mesh_quality` entries of the result.
    locked : (n',) bool or None
        The input's locked vertices in the output numbering (``None`` if none were given).
    born : (n',) bool
        Vertices this call created (by splits), so callers can stamp what interpolation cannot
        give them, such as their birth time.
    """

    V: np.ndarray
    F: np.ndarray
    rest_len: np.ndarray
    rest_H: np.ndarray
    fields: dict[str, np.ndarray]
    anchor_face: np.ndarray
    anchor_bary: np.ndarray
    stats: dict
    locked: np.ndarray | None = field(default=None)
    born: np.ndarray | None = field(default=None)
    rest_b: np.ndarray | None = field(default=None)


# --------------------------------------------------------------------------------------------------
# Geometry helpers


def _angle_between(n0: np.ndarray, n1: np.ndarray) -> np.ndarray:
    """``(t,)`` angle between the vectors of ``n0, n1 : (t, 3)`` (any length)."""
    return np.arctan2(np.linalg.norm(np.cross(n0, n1), axis=1), np.einsum("ij,ij->i", n0, n1))


# --------------------------------------------------------------------------------------------------
# Pass machinery


class _State:
    """Mutable mesh state during one :func:`remesh` call. Vertex indices are stable until the end."""

    def __init__(self, V, F, rest, rest_H, fields, locked, anchor_face, anchor_bary, rest_b, size):
        self.V = V
        self.size = size  # target edge length per vertex, carried like a float field
        self.topo = build_topology(F, len(V))
        self.rest = rest
        self.rest_H = rest_H
        self.rest_b = rest_b
        self.fields = fields
        self.locked = locked
        self.alive = np.ones(len(V), dtype=bool)
        self.anchor_face = anchor_face
        self.anchor_bary = anchor_bary

    @property
    def n(self) -> int:
        return len(self.V)

    def edge_target(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Target length of edges ``(a, b)``: the mean of their ends' (exactly ``h`` when uniform)."""
        return 0.5 * (self.size[a] + self.size[b])

    def commit(self, V_new, F_new, op_a, op_b, op_rest, face_map, face_op, op_ids, op_new_faces, n_ops):
        """Install a batch of operations: carry rest lengths and anchors to the new topology.

        ``op_a, op_b, op_rest``: rest lengths of created or rewired edges (override the old ones).
        ``face_map (m_old,)``: new index of each old face whose anchors stay (``-1`` if removed).
        ``face_op (m_old,)``: operation that replaced the face (``-1`` if untouched).
        ``op_ids, op_new_faces``: pairs (operation, new face index) of the faces each operation made.
        """
        old = self.topo
        N = len(V_new)
        new = build_topology(F_new, N)
        new_keys = edge_keys(new.E[:, 0], new.E[:, 1], N)
        op_keys = edge_keys(op_a, op_b, N)
        o = np.argsort(op_keys, kind="stable")
        op_keys, op_rest = op_keys[o], op_rest[o]
        if len(op_keys) > 1 and np.any(op_keys[1:] == op_keys[:-1]):
            raise AssertionError("remesh: one edge rewritten twice in a batch")
        rest = np.empty(len(new_keys))
        i = np.minimum(np.searchsorted(op_keys, new_keys), max(len(op_keys) - 1, 0))
        hit = op_keys[i] == new_keys if len(op_keys) else np.zeros(len(new_keys), dtype=bool)
        rest[hit] = op_rest[i[hit]]
        old_keys = edge_keys(old.E[:, 0], old.E[:, 1], N)  # still sorted: N only grows
        rest_keys = new_keys[~hit]
        j = np.minimum(np.searchsorted(old_keys, rest_keys), len(old_keys) - 1)
        if np.any(old_keys[j] != rest_keys):
            raise AssertionError("remesh: an edge appeared without a rest length")
        rest[~hit] = self.rest[j]

        if len(self.anchor_face):
            o = np.argsort(op_ids, kind="stable")
            op_ptr = np.zeros(n_ops + 1, dtype=np.int64)
            np.cumsum(np.bincount(op_ids, minlength=n_ops), out=op_ptr[1:])
            self.anchor_face, self.anchor_bary = relocate_anchors(
                self.anchor_face, self.anchor_bary, self.V, old.F, V_new, new.F, face_map, face_op,
                op_ptr, np.ascontiguousarray(op_new_faces[o]),
            )
        self.V = V_new
        self.topo = new
        self.rest = rest

    def extend_vertices(self, a: np.ndarray, b: np.ndarray) -> None:
        """Append per-vertex data for vertices interpolated between ``a`` and ``b`` (new at the end)."""
        self.rest_H = np.concatenate([self.rest_H, 0.5 * (self.rest_H[a] + self.rest_H[b])])
        self.size = np.concatenate([self.size, 0.5 * (self.size[a] + self.size[b])])
        self.fields = {k: np.concatenate([x, _interp_field(x, a, b)]) for k, x in self.fields.items()}
        self.locked = np.concatenate([self.locked, np.zeros(len(a), dtype=bool)])
        self.alive = np.concatenate([self.alive, np.ones(len(a), dtype=bool)])


def _interp_field(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Field value between vertices ``a`` and ``b`` (first endpoint ``a``): mean, AND or ``x[a]``."""
    if x.dtype == np.bool_:
        return x[a] & x[b]
    if np.issubdtype(x.dtype, np.inexact):
        return (0.5 * (x[a] + x[b])).astype(x.dtype)
    return x[a].copy()


def _split_pass(st: _State, banned: np.ndarray, split_ratio: float) -> Batch:
    topo = st.topo
    E, EF, FE, F = topo.E, topo.EF, topo.FE, topo.F
    L = edge_lengths(st.V, E)
    long_ = (L > split_ratio * st.edge_target(E[:, 0], E[:, 1])) & ~banned
    if not long_.any():
        return NOTHING
    # Split an edge only once it is the longest candidate of both its faces: a triangle's long sides
    # go before the medians that splitting one of them creates (those are then flipped into the
    # mid-edge connections of a 1-to-4 split instead of being split into short halves).
    face_max = np.where(long_, L, 0.0)[FE].max(axis=1)
    side_max = np.where(EF >= 0, face_max[EF], 0.0).max(axis=1)
    cand = np.flatnonzero(long_ & (L >= side_max))
    order = cand[np.argsort(-L[cand], kind="stable")]  # longest first
    sel = order[greedy_disjoint(np.ascontiguousarray(EF[order]), len(F))]
    q, N, m = len(sel), st.n, len(F)
    a, b = E[sel, 0], E[sel, 1]
    p = N + np.arange(q, dtype=np.int64)
    V_new = np.concatenate([st.V, 0.5 * (st.V[a] + st.V[b])])
    F_new = F.copy()
    half = 0.5 * st.rest[sel]
    op_a, op_b, op_r = [a, p], [p, b], [half, half]
    face_op = np.full(m, -1, dtype=np.int64)
    op_ids, op_faces, added = [], [], []
    rb, rb_added = (None, []) if st.rest_b is None else (st.rest_b.copy(), [])
    for side in range(2):
        f = EF[sel, side]
        has = f >= 0
        f, s, pp, op = f[has], sel[has], p[has], np.flatnonzero(has)
        i = np.argmax(FE[f] == s[:, None], axis=1)  # corner opposite the split edge
        c = F[f, i]
        u = F[f, (i + 1) % 3]
        w = F[f, (i + 2) % 3]
        F_new[f] = np.stack([c, u, pp], axis=1)
        if rb is not None:
            rb[f], q2 = split_rest_form(st.rest[FE[f]], st.rest_b[f], i)
            rb_added.append(q2)
        g = m + sum(len(x) for x in added) + np.arange(len(f), dtype=np.int64)
        added.append(np.stack([c, pp, w], axis=1))
        op_a.append(pp)
        op_b.append(c)
        op_r.append(stewart_median(st.rest[FE[f, (i + 2) % 3]], st.rest[FE[f, (i + 1) % 3]], st.rest[s]))
        face_op[f] = op
        op_ids += [op, op]
        op_faces += [f, g]
    F_new = np.concatenate([F_new] + added)
    if rb is not None:
        st.rest_b = np.concatenate([rb] + rb_added)
    st.extend_vertices(a, b)
    st.commit(
        V_new, F_new, np.concatenate(op_a), np.concatenate(op_b), np.concatenate(op_r),
        np.arange(m, dtype=np.int64), face_op, np.concatenate(op_ids), np.concatenate(op_faces), q,
    )
    return Batch(q, np.concatenate(op_faces), sel[np.concatenate(op_ids)])



def _collapse_pass(st: _State, banned: np.ndarray, collapse_ratio: float, split_ratio: float, cos_normal: float,
                   angle_floor: float) -> Batch:
    topo = st.topo
    E, F = topo.E, topo.F
    L = edge_lengths(st.V, E)
    cand = np.flatnonzero((L < collapse_ratio * st.edge_target(E[:, 0], E[:, 1])) & topo.interior_edges & ~banned)
    if not len(cand):
        return NOTHING
    bnd = topo.boundary_vertices
    fixed = st.locked | bnd
    cand = cand[~(fixed[E[cand, 0]] & fixed[E[cand, 1]])]
    if not len(cand):
        return NOTHING
    order = cand[np.argsort(L[cand], kind="stable")]  # shortest first
    N, m, k = st.n, len(F), len(E)
    eid = np.arange(k, dtype=np.int64)
    # E is sorted lexicographically, so listing (E1 -> E0) before (E0 -> E1) leaves every row of the
    # stable sort with its neighbours in increasing order (the link condition merges sorted rows).
    nbr_ptr, nbr, nbr_edge = csr(
        np.concatenate([E[:, 1], E[:, 0]]), np.concatenate([E[:, 0], E[:, 1]]), np.concatenate([eid, eid]), N
    )
    fid = np.repeat(np.arange(m, dtype=np.int64), 3)
    vf_ptr, _, vf = csr(F.ravel(), fid, fid, N)
    keep, rem, edge, pos, moved, ra, rb, rv = select_collapses(
        order, st.V, F, E, topo.EO, nbr_ptr, nbr, nbr_edge, vf_ptr, vf, fixed, bnd, st.rest,
        split_ratio * st.size, cos_normal, angle_floor,
    )
    q = len(keep)
    if not q:
        return NOTHING
    ops = np.arange(q, dtype=np.int64)
    vmap = np.arange(N, dtype=np.int64)
    vmap[rem] = keep
    live = np.ones(m, dtype=bool)
    live[topo.EF[edge].ravel()] = False
    face_map = np.cumsum(live) - 1
    face_map[~live] = -1
    F_new = vmap[F][live]
    V_new = st.V.copy()
    V_new[keep[moved]] = pos[moved]
    touched = np.full(N, -1, dtype=np.int64)  # faces whose geometry changes
    touched[rem] = ops
    touched[keep[moved]] = ops[moved]
    face_op = touched[F].max(axis=1)
    star = np.full(N, -1, dtype=np.int64)
    star[keep] = ops
    new_op = star[F_new].max(axis=1)
    new_faces = np.flatnonzero(new_op >= 0)
    # Per-vertex data at the merged position (midpoint: interpolate; onto a fixed vertex: keep its own).
    km, rm = keep[moved], rem[moved]
    st.rest_H = st.rest_H.copy()
    st.rest_H[km] = 0.5 * (st.rest_H[km] + st.rest_H[rm])
    st.size = st.size.copy()
    st.size[km] = 0.5 * (st.size[km] + st.size[rm])
    st.fields = {name: x.copy() for name, x in st.fields.items()}
    for x in st.fields.values():
        x[km] = _interp_field(x, km, rm)
    st.alive = st.alive.copy()
    st.alive[rem] = False
    old_rest = st.rest[topo.FE][live]
    st.commit(V_new, F_new, ra, rb, rv, face_map, face_op, new_op[new_faces], new_faces, q)
    if st.rest_b is not None:
        # the documented approximation: each face keeps the normal curvature q̄_i / l̄_i² along its
        # corners' edges, over the rest lengths the collapse gives them
        ratio = np.divide(st.rest[st.topo.FE], old_rest, out=np.ones_like(old_rest), where=old_rest > 0)
        st.rest_b = st.rest_b[live] * ratio**2
    return Batch(q, new_faces, edge[new_op[new_faces]])


def _flip_pass(st: _State, banned: np.ndarray, split_ratio: float, max_dihedral: float, angle_floor: float) -> Batch:
    topo = st.topo
    E, EF, EO, FE, F, V = topo.E, topo.EF, topo.EO, topo.FE, topo.F, st.V
    N = st.n
    val = np.bincount(E.ravel(), minlength=N)
    bnd = topo.boundary_vertices
    ideal = np.where(bnd, 4, 6)
    pre, dv = flip_prefilter(V, E, EO, ideal, val)
    ie = np.flatnonzero(pre & ~banned)
    if not len(ie):
        return NOTHING
    a, b, c0, c1, dv = E[ie, 0], E[ie, 1], EO[ie, 0], EO[ie, 1], dv[ie]
    f0, f1 = EF[ie, 0], EF[ie, 1]
    q_old = np.minimum(min_angles(V[a], V[b], V[c0]), min_angles(V[b], V[a], V[c1]))
    q_new = np.minimum(min_angles(V[a], V[c1], V[c0]), min_angles(V[b], V[c0], V[c1]))
    gain = q_new - q_old
    n_old = _angle_between(np.cross(V[b] - V[a], V[c0] - V[a]), np.cross(V[a] - V[b], V[c1] - V[b]))
    n_new = _angle_between(np.cross(V[c1] - V[a], V[c0] - V[a]), np.cross(V[c0] - V[b], V[c1] - V[b]))
    # Rest quad, laid flat: corner opposite the edge in f0 / f1 gives the side edges through FE.
    i0 = np.argmax(FE[f0] == ie[:, None], axis=1)
    i1 = np.argmax(FE[f1] == ie[:, None], axis=1)
    R = st.rest
    l_b0, l_a0 = R[FE[f0, (i0 + 1) % 3]], R[FE[f0, (i0 + 2) % 3]]
    l_a1, l_b1 = R[FE[f1, (i1 + 1) % 3]], R[FE[f1, (i1 + 2) % 3]]
    diag, convex = unfolded_diagonal(R[ie], l_a0, l_b0, l_a1, l_b1)
    keys = topo.keys
    new_key = edge_keys(c0, c1, N)
    dup = keys[np.minimum(np.searchsorted(keys, new_key), len(keys) - 1)] == new_key
    valid = (
        convex & ~dup & (c0 != c1)
        & (n_old <= max_dihedral) & (n_new <= max_dihedral)
        & (np.linalg.norm(V[c0] - V[c1], axis=1) <= split_ratio * st.edge_target(c0, c1))
    )
    c = np.flatnonzero(valid & ((dv < 0) | (gain > FLIP_MIN_GAIN)))
    if not len(c):
        return NOTHING
    c = c[np.lexsort((ie[c], -gain[c], dv[c]))]  # best valence first, then best angle gain
    _, first = np.unique(new_key[c], return_index=True)
    c = c[np.sort(first)]  # two flips must not create the same edge
    ok = select_flips(a[c], b[c], c0[c], c1[c], f0[c], f1[c], q_old[c], q_new[c], val, ideal, bnd,
                       angle_floor, FLIP_MIN_GAIN, len(F))
    c = c[ok]
    if not len(c):
        return NOTHING
    q, m = len(c), len(F)
    F_new = F.copy()
    F_new[f0[c]] = np.stack([a[c], c1[c], c0[c]], axis=1)
    F_new[f1[c]] = np.stack([b[c], c0[c], c1[c]], axis=1)
    if st.rest_b is not None:
        rb = st.rest_b.copy()
        rb[f0[c]], rb[f1[c]] = flip_rest_form(F, st.rest_b, a[c], b[c], c0[c], c1[c], f0[c], f1[c], R[ie[c]],
                                              l_a0[c], l_b0[c], l_a1[c], l_b1[c])
        st.rest_b = rb
    ops = np.arange(q, dtype=np.int64)
    face_op = np.full(m, -1, dtype=np.int64)
    face_op[f0[c]] = ops
    face_op[f1[c]] = ops
    st.commit(
        V, F_new, c0[c], c1[c], diag[c], np.arange(m, dtype=np.int64), face_op,
        np.concatenate([ops, ops]), np.concatenate([f0[c], f1[c]]), q,
    )
    return Batch(q, np.concatenate([f0[c], f1[c]]), np.concatenate([ie[c], ie[c]]))


# --------------------------------------------------------------------------------------------------
# Public API


def _quality(V: np.ndarray, topo: Topology) -> dict:
    F = topo.F
    min_angle = float(np.degrees(face_min_angle(V, F))) if len(F) else float("nan")
    val = np.bincount(topo.E.ravel(), minlength=topo.n_vertices)
    used = np.zeros(topo.n_vertices, dtype=bool)
    used[F.ravel()] = True
    interior = used & ~topo.boundary_vertices
    vi = val[interior]
    return {
        "min_angle_deg": min_angle,
        "max_valence": int(vi.max()) if len(vi) else 0,
        "mean_valence": float(vi.mean()) if len(vi) else float("nan"),
    }


def mesh_quality(V: np.ndarray, F: np.ndarray) -> dict:
    """Triangle and valence quality of a mesh.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int

    Returns
    -------
    dict
        ``min_angle_deg`` (smallest interior angle of any face), ``max_valence`` and ``mean_valence``
        over interior vertices (vertices used by a face and not on a boundary).
    """
    V = np.asarray(V, dtype=np.float64)
    return _quality(V, build_topology(F, len(V)))


def reorder(V: np.ndarray, F: np.ndarray, *, edges: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Cache-friendly, deterministic vertex and face order.

    Vertices follow reverse Cuthill–McKee on the vertex adjacency (small bandwidth: neighbours get
    nearby indices); faces are sorted by their smallest new vertex index (stable, so ties keep their
    order). Corners within a face are not rotated, so orientation and barycentrics are unchanged.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int
    edges : (k, 2) int, optional
        ``build_topology(F, n).E`` if already known.

    Returns
    -------
    vertex_perm : (n,) int64
        New vertex ``i`` is old vertex ``vertex_perm[i]``: ``V_new = V[vertex_perm]``.
    face_perm : (m,) int64
        ``F_new = inverse[F[face_perm]]`` with ``inverse[vertex_perm] = arange(n)``.
    """
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    n = len(V)
    F = np.asarray(F, dtype=np.int64)
    E = build_topology(F, n).E if edges is None else np.asarray(edges, dtype=np.int64)
    vertex_perm = reverse_cuthill_mckee(vertex_adjacency(E, n), symmetric_mode=True).astype(np.int64)
    inverse = np.empty(n, dtype=np.int64)
    inverse[vertex_perm] = np.arange(n, dtype=np.int64)
    face_perm = np.argsort(inverse[F].min(axis=1), kind="stable").astype(np.int64)
    return vertex_perm, face_perm


def _within_budget(st, passes: int, deadline: float | None, max_vertices: int | None) -> None:
    """Stop between passes at the run's budgets (a pass adds at most one vertex per edge, so the
    mesh never grows past a few times ``max_vertices`` before this sees it)."""
    import time

    from ..mesh import OverBudget

    if deadline is not None and time.perf_counter() > deadline:
        raise OverBudget(f"time budget exceeded inside remeshing (limits.max_seconds), before pass {passes}")
    if max_vertices is not None and (n := int(st.alive.sum())) > max_vertices:
        raise OverBudget(f"vertex budget exceeded inside remeshing: {n:,} vertices before pass {passes} "
                         f"> limits.max_vertices = {max_vertices:,}")


def remesh(
    V: np.ndarray,
    F: np.ndarray,
    rest_len: np.ndarray,
    rest_H: np.ndarray,
    target: float | np.ndarray,
    *,
    fields: dict[str, np.ndarray] | None = None,
    anchor_face: np.ndarray | None = None,
    anchor_bary: np.ndarray | None = None,
    locked: np.ndarray | None = None,
    max_passes: int = 10,
    split_ratio: float = 4 / 3,
    collapse_ratio: float = 0.6,
    operations: tuple[str, ...] = OPERATIONS,
    angle_floor_deg: float = 30.0,
    max_normal_change_deg: float = 30.0,
    max_flip_dihedral_deg: float = 30.0,
    reorder: bool = True,
    deadline: float | None = None,
    max_vertices: int | None = None,
    rest_b: np.ndarray | None = None,
) -> RemeshResult:
    """Split, collapse and flip edges until current lengths are near ``target``, carrying the rest state.

    Each pass runs one batch of each operation in ``operations`` (split, then collapse, then flip);
    passes stop when one changes nothing or after ``max_passes``.

    - split: edges longer than ``split_ratio * target``, longest first, no two in the same face, and
      only an edge that is the longest candidate of both its faces (a triangle's sides go before the
      medians created by splitting one of them, which flips then turn into a 1-to-4 split). The new
      vertex is the current midpoint.
    - collapse: interior edges shorter than ``collapse_ratio * target``, shortest first, no endpoint
      in the closed 1-ring of another collapse of the batch; link condition; the opposite vertices
      keep valence >= 3 (>= 2 on a boundary). Boundary and locked vertices stay where they are: an
      edge with one such endpoint collapses onto it, with two it is skipped, so the boundary keeps
      its shape (splits only add vertices on it). Otherwise the merged vertex is the midpoint.
      Rejected if it would turn a face by more than ``max_normal_change_deg``, create an edge longer
      than ``split_ratio * target`` or push the smallest angle of the faces it changes below
      ``min(angle_floor_deg, their smallest angle before)``.
    - flip: interior edges, no two sharing a face, never creating an existing edge, with the old and
      the new pair of faces both within ``max_flip_dihedral_deg`` of flat (creases are kept), a new
      edge no longer than ``split_ratio * target``, and a strictly convex rest quad. Flipped when it
      lowers the valence deviation (ideal 6 inside, 4 on the boundary) without pushing the pair's
      smallest angle below ``min(angle_floor_deg, before)``, or when the edge is not locally Delaunay
      (opposite angles sum past pi) and flipping raises that smallest angle without raising the
      valence deviation (or does, if the pair is already below the floor). Candidates are taken best
      valence gain first, then best angle gain, with valences updated after each accepted flip.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int
        Consistently oriented manifold faces.
    rest_len : (k,) float64
        Rest lengths aligned with ``build_topology(F, n).E``.
    rest_H : (n,) float64
        Rest mean curvature.
    target : float or (n,) float64
        Target edge length ``h``, uniform or per vertex (a sizing field, :mod:`growcli.remeshing.sizing`): an
        edge's target is then the mean of its ends', and new vertices take the mean of the edge's.
    fields : dict of str to (n, ...) arrays, optional
        Per-vertex fields (float, bool or integer dtypes).
    anchor_face : (p,) int, optional
    anchor_bary : (p, 3) float64, optional
        Surface-attached points.
    locked : (n,) bool, optional
        Vertices never removed or moved.
    max_passes : int
    split_ratio, collapse_ratio : float
    operations : tuple of str
        Subset of ``("split", "collapse", "flip")``.
    angle_floor_deg, max_normal_change_deg, max_flip_dihedral_deg : float
        Quality guards, see above.
    rest_b : (m, 3) float64, optional
        Rest second fundamental form per face (:mod:`growcli.mechanics.shell`): exact through splits
        (a half is a sub-triangle of its parent's rest layout); through a flip the area-weighted mean
        of the pair's forms unfolded into one frame; through a collapse each face keeps its normal
        curvature along its edges (an approximation, like the collapse's rest lengths).
    reorder : bool
        Renumber vertices and faces with :func:`reorder` at the end. Skipped (and the input returned
        as copies) when no operation applied, so repeated calls on a settled mesh keep its numbering.

    Returns
    -------
    RemeshResult
        Removed vertices are dropped; everything per vertex, per edge and per face, and the anchors,
        follow the final numbering.
    """
    if not 0 <= collapse_ratio < split_ratio:
        raise ValueError("remesh: need 0 <= collapse_ratio < split_ratio")
    unknown = set(operations) - set(OPERATIONS)
    if unknown:
        raise ValueError(f"remesh: unknown operations {sorted(unknown)}, choose from {OPERATIONS}")
    st = _checked_state(V, F, rest_len, rest_H, target, fields, anchor_face, anchor_bary, locked, rest_b)
    n = st.n
    counts, passes, converged = _run_passes(
        st, operations, max_passes, split_ratio, collapse_ratio, float(np.cos(np.radians(max_normal_change_deg))),
        float(np.radians(angle_floor_deg)), float(np.radians(max_flip_dihedral_deg)), deadline, max_vertices)
    result = _renumbered(st, n, reorder, changed=sum(counts.values()) > 0)
    result.stats = {**counts, "passes": passes, "converged": converged, "n_vertices": len(result.V),
                    "n_faces": len(result.F), **result.stats}
    if locked is None:
        result.locked = None
    return result


def _checked_state(V, F, rest_len, rest_H, target, fields, anchor_face, anchor_bary, locked, rest_b) -> _State:
    """:func:`remesh`'s inputs as the fresh arrays a :class:`_State` owns; ``ValueError`` (or
    ``TypeError``, for a field's dtype) naming the first that does not fit the mesh."""
    V = np.array(V, dtype=np.float64)
    F = np.array(F, dtype=np.int64)
    n = len(V)
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3:
        raise ValueError("remesh: V must be (n, 3) and F (m, 3)")
    size = np.broadcast_to(np.asarray(target, dtype=np.float64), (n,)).copy()
    if not (np.isfinite(size).all() and (size > 0).all()):
        raise ValueError("remesh: target must be a positive length (or one per vertex)")
    rest_len = np.array(rest_len, dtype=np.float64)
    rest_H = np.array(rest_H, dtype=np.float64)
    if rest_H.shape != (n,):
        raise ValueError(f"remesh: rest_H must be ({n},), got {rest_H.shape}")
    fields = {k: np.array(x) for k, x in (fields or {}).items()}
    for k, x in fields.items():
        if x.shape[:1] != (n,):
            raise ValueError(f"remesh: field {k!r} must have {n} rows, got shape {x.shape}")
        if not (x.dtype == np.bool_ or np.issubdtype(x.dtype, np.number)):
            raise TypeError(f"remesh: field {k!r} has unsupported dtype {x.dtype}")
    anchor_face = np.zeros(0, np.int64) if anchor_face is None else np.array(anchor_face, dtype=np.int64)
    anchor_bary = np.zeros((0, 3)) if anchor_bary is None else np.array(anchor_bary, dtype=np.float64)
    if anchor_bary.shape != (len(anchor_face), 3):
        raise ValueError("remesh: anchor_bary must be (p, 3) with p = len(anchor_face)")
    if len(anchor_face) and (anchor_face.min() < 0 or anchor_face.max() >= len(F)):
        raise ValueError("remesh: anchor_face out of range")
    locked = np.zeros(n, dtype=bool) if locked is None else np.array(locked, dtype=bool)
    if locked.shape != (n,):
        raise ValueError(f"remesh: locked must be ({n},), got {locked.shape}")
    if rest_b is not None:
        rest_b = np.array(rest_b, dtype=np.float64)
        if rest_b.shape != (len(F), 3):
            raise ValueError(f"remesh: rest_b must be ({len(F)}, 3), got {rest_b.shape}")
    st = _State(V, F, rest_len, rest_H, fields, locked, anchor_face, anchor_bary, rest_b, size)
    if rest_len.shape != (len(st.topo.E),):
        raise ValueError(f"remesh: rest_len must be aligned with the {len(st.topo.E)} edges, got {rest_len.shape}")
    return st


def _run_passes(st: _State, operations, max_passes: int, split_ratio: float, collapse_ratio: float,
                cos_normal: float, floor: float, max_dihedral: float, deadline: float | None,
                max_vertices: int | None) -> tuple[dict[str, int], int, bool]:
    """``(counts, passes, converged)``: passes of split, collapse and flip (those in ``operations``)
    until one changes nothing (converged) or ``max_passes``; the budgets are checked before each."""
    counts = {"splits": 0, "collapses": 0, "flips": 0, "refused": 0}
    passes = 0
    while passes < max_passes:
        passes += 1
        _within_budget(st, passes, deadline, max_vertices)
        done = 0
        for op, name, run in (("split", "splits", lambda b: _split_pass(st, b, split_ratio)),
                              ("collapse", "collapses",
                               lambda b: _collapse_pass(st, b, collapse_ratio, split_ratio, cos_normal, floor)),
                              ("flip", "flips", lambda b: _flip_pass(st, b, split_ratio, max_dihedral, floor))):
            if op in operations:
                # a split keeps the surface where it is: only flips and collapses can cut through it
                k, refused = ((run(np.zeros(len(st.topo.E), dtype=bool)).count, 0) if op == "split"
                              else _guarded(st, run))
                counts[name] += k
                counts["refused"] += refused
                done += k
        if not done:
            return counts, passes, True
    return counts, passes, False


@dataclass
class Batch:
    """What one pass did: ``count`` operations, the ``faces`` they made or moved (new numbering) and,
    per face, the ``edge`` (before the pass) of the operation that made it."""

    count: int
    faces: np.ndarray
    edge: np.ndarray


NOTHING = Batch(0, np.zeros(0, np.int64), np.zeros(0, np.int64))
# Redo a batch at most this many times without the operations whose faces crossed the surface; a
# batch that still crosses is dropped (its operations wait for the next pass or remesh).
GUARD_ROUNDS = 4


def _guarded(st: _State, run) -> tuple[int, int]:
    """``(applied, refused)``: one batch ``run(banned)`` that leaves no new face crossing the surface
    (:func:`growcli.remeshing.guard.crossing_faces`): a batch that makes one is undone and redone
    without the operations that made them. The passes replace the state's arrays, never write into
    them, so a shallow copy of its attributes is the state before the batch."""
    before = dict(vars(st))
    banned = np.zeros(len(st.topo.E), dtype=bool)
    for _ in range(GUARD_ROUNDS):
        batch = run(banned)
        if not batch.count:
            return 0, int(banned.sum())
        bad = crossing_faces(st.V, st.topo.F, batch.faces)
        if not len(bad):
            return batch.count, int(banned.sum())
        vars(st).update(before)
        banned[batch.edge[np.isin(batch.faces, bad)]] = True
    return 0, int(banned.sum())


def _renumbered(st: _State, n: int, reorder: bool, changed: bool) -> RemeshResult:
    """The final state, collapsed vertices dropped and everything renumbered once (one vertex map
    and one face map, :func:`reorder`'s if asked), with the quality entries of its ``stats``; the
    input numbering (as copies) when nothing changed. ``n``: the input's vertex count."""
    V, F, rest, E = st.V, st.topo.F, st.rest, st.topo.E
    rest_H, fields, lk, rest_b = st.rest_H, st.fields, st.locked, st.rest_b
    a_face = st.anchor_face
    if changed:
        old_of_new = np.flatnonzero(st.alive)
        new_of_old = np.full(st.n, -1, dtype=np.int64)
        new_of_old[old_of_new] = np.arange(len(old_of_new), dtype=np.int64)
        face_perm = np.arange(len(F), dtype=np.int64)
        if reorder:
            vperm, face_perm = _reorder(V[old_of_new], new_of_old[F], edges=np.sort(new_of_old[E], axis=1))
            old_of_new = old_of_new[vperm]
            new_of_old[old_of_new] = np.arange(len(old_of_new), dtype=np.int64)
        n_out = len(old_of_new)
        F = new_of_old[F[face_perm]]
        rest_b = None if rest_b is None else rest_b[face_perm]
        face_new = np.empty(len(face_perm), dtype=np.int64)
        face_new[face_perm] = np.arange(len(face_perm), dtype=np.int64)
        a_face = face_new[a_face]
        V = V[old_of_new]
        rest_H = rest_H[old_of_new]
        fields = {k: x[old_of_new] for k, x in fields.items()}
        lk = lk[old_of_new]
        born = old_of_new >= n  # splits append their vertices after the input's n
        E = np.sort(new_of_old[E], axis=1)
        o = np.argsort(edge_keys(E[:, 0], E[:, 1], n_out), kind="stable")
        rest = rest[o]
        topo = build_topology(F, n_out)
        if not np.array_equal(topo.E, E[o]):
            raise AssertionError("remesh: edge set changed while renumbering")
    else:
        topo = st.topo
        born = np.zeros(n, dtype=bool)
    return RemeshResult(V=V, F=F, rest_len=rest, rest_H=rest_H, fields=fields, anchor_face=a_face,
                        anchor_bary=st.anchor_bary, stats=_quality(V, topo), locked=lk, born=born, rest_b=rest_b)


_reorder = reorder  # the function, reachable inside remesh() whose keyword shadows its name
