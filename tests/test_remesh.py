"""Remeshing: rest-state transport, topology, anchors, fields, determinism, reordering."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry import volume

from growcli.mesh import build_topology, edge_lengths
from growcli.remeshing.remesh import mesh_quality, remesh, reorder
from growcli.remeshing.transport import stewart_median, unfolded_diagonal


# ----------------------------------------------------------------------------------------------
# Meshes


def grid(nx: int = 13, ny: int = 11, jitter: float = 0.25, seed: int = 0):
    """Planar triangulated rectangle ``[0, 1] x [0, ny/nx]``, interior vertices jittered."""
    h = 1.0 / (nx - 1)
    x, y = np.meshgrid(np.arange(nx) * h, np.arange(ny) * h)
    V = np.stack([x.ravel(), y.ravel(), np.zeros(nx * ny)], axis=1)
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    inner = ((ix > 0) & (ix < nx - 1) & (iy > 0) & (iy < ny - 1)).ravel()
    V[inner, :2] += jitter * h * np.random.default_rng(seed).uniform(-1, 1, (inner.sum(), 2))
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int64)
    return V, F


def sphere(subdivisions: int = 3):
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def relaxed(V, F):
    """Rest lengths equal to the current ones."""
    return edge_lengths(V, build_topology(F, len(V)).E)


def lengths(r):
    return edge_lengths(r.V, build_topology(r.F, len(r.V)).E)


def anchor_points(V, F, face, bary):
    return np.einsum("pi,pij->pj", bary, V[F[face]])


def random_anchors(n_faces: int, p: int = 200, seed: int = 1):
    rng = np.random.default_rng(seed)
    return rng.integers(0, n_faces, p), rng.dirichlet([1.0, 1.0, 1.0], p)


def assert_valid_anchors(r, p):
    assert r.anchor_face.shape == (p,) and r.anchor_bary.shape == (p, 3)
    assert r.anchor_face.min() >= 0 and r.anchor_face.max() < len(r.F)
    assert r.anchor_bary.min() >= 0.0
    np.testing.assert_allclose(r.anchor_bary.sum(axis=1), 1.0, rtol=0, atol=1e-14)


def find_vertex(V, x):
    d = np.linalg.norm(V - x, axis=1)
    i = int(np.argmin(d))
    assert d[i] < 1e-12
    return i


def rest_of(r, i, j):
    E = build_topology(r.F, len(r.V)).E
    a, b = min(i, j), max(i, j)
    k = np.flatnonzero((E[:, 0] == a) & (E[:, 1] == b))
    assert len(k) == 1, "edge missing"
    return r.rest_len[k[0]]


# A two-triangle quad a=(0,0) b=(4,0) c0=(2,1) c1=(2,-1): faces (a,b,c0) and (b,a,c1).
QUAD_V = np.array([[0.0, 0, 0], [4, 0, 0], [2, 1, 0], [2, -1, 0]])
QUAD_F = np.array([[0, 1, 2], [1, 0, 3]])


def quad_rest(ab, a0, b0, a1, b1):
    """Rest lengths of the quad, in build_topology's edge order."""
    E = build_topology(QUAD_F, 4).E
    table = {(0, 1): ab, (0, 2): a0, (1, 2): b0, (0, 3): a1, (1, 3): b1}
    return np.array([table[tuple(e)] for e in E])


# ----------------------------------------------------------------------------------------------
# Rest-state formulas


def test_stewart_median_formula_and_clamp():
    # 3-4-5 right triangle: the median to the hypotenuse is half of it; equilateral: sqrt(3)/2 side.
    np.testing.assert_allclose(stewart_median(np.array([3.0]), np.array([4.0]), np.array([5.0])), [2.5])
    np.testing.assert_allclose(stewart_median(np.array([2.0]), np.array([2.0]), np.array([2.0])), [np.sqrt(3)])
    # Broken triangle inequality (m² < 0): clamped to a small positive length.
    m = stewart_median(np.array([1.0]), np.array([1.0]), np.array([3.0]))
    assert 0 < m[0] < 0.01


def test_split_rest_lengths_halves_and_stewart_medians():
    rest = quad_rest(ab=5.0, a0=3.0, b0=4.0, a1=5.0, b1=5.0)  # rest triangles 3-4-5 and equilateral
    r = remesh(QUAD_V, QUAD_F, rest, np.zeros(4), 2.0, operations=("split",))
    assert r.stats["splits"] == 1 and len(r.V) == 5 and len(r.F) == 4
    a, b, c0, c1, p = (find_vertex(r.V, x) for x in [*QUAD_V, [2.0, 0, 0]])
    assert rest_of(r, a, p) == rest_of(r, p, b) == 2.5
    assert rest_of(r, a, p) + rest_of(r, p, b) == 5.0
    np.testing.assert_allclose(rest_of(r, p, c0), 2.5, rtol=1e-14)
    np.testing.assert_allclose(rest_of(r, p, c1), 5.0 * np.sqrt(3) / 2, rtol=1e-14)
    # Untouched edges keep their rest lengths exactly.
    assert [rest_of(r, a, c0), rest_of(r, b, c0), rest_of(r, a, c1), rest_of(r, b, c1)] == [3.0, 4.0, 5.0, 5.0]


def test_flip_rest_diagonal_from_unfolded_rest_quad():
    # Current quad: long non-Delaunay diagonal a-b. Rest quad: an arbitrary convex flat quad.
    V = np.array([[0.0, 0, 0], [2, 0, 0], [1, 0.3, 0], [1, -0.3, 0]])
    A, B, C0, C1 = np.array([0.0, 0]), np.array([2.0, 0]), np.array([0.7, 0.6]), np.array([1.2, -0.8])
    d = np.linalg.norm
    rest = quad_rest(d(B - A), d(C0 - A), d(C0 - B), d(C1 - A), d(C1 - B))
    r = remesh(V, QUAD_F, rest, np.zeros(4), 1.0, operations=("flip",), split_ratio=10.0)
    assert r.stats["flips"] == 1
    idx = [find_vertex(r.V, x) for x in V]
    E = build_topology(r.F, 4).E
    assert not ((E[:, 0] == min(idx[:2])) & (E[:, 1] == max(idx[:2]))).any()  # a-b is gone
    np.testing.assert_allclose(rest_of(r, idx[2], idx[3]), d(C0 - C1), rtol=1e-14)
    # The same through the public helper, and a non-convex rest quad is reported as such.
    length, convex = unfolded_diagonal(*(np.array([x]) for x in (2.0, d(C0 - A), d(C0 - B), d(C1 - A), d(C1 - B))))
    np.testing.assert_allclose(length, [d(C0 - C1)], rtol=1e-14)
    assert convex[0]
    C1_out = np.array([3.5, -0.5])  # beyond b: c0-c1 no longer crosses a-b
    _, convex = unfolded_diagonal(*(np.array([x]) for x in (2.0, d(C0 - A), d(C0 - B), d(C1_out - A), d(C1_out - B))))
    assert not convex[0]


# ----------------------------------------------------------------------------------------------
# A relaxed mesh stays relaxed


@pytest.mark.parametrize("scale", [0.45, 0.7])
def test_relaxed_planar_mesh_stays_relaxed_through_splits_and_flips(scale):
    V, F = grid()
    L = relaxed(V, F)
    r = remesh(V, F, L, np.zeros(len(V)), scale * L.mean(), operations=("split", "flip"))
    assert r.stats["splits"] > 50 and r.stats["flips"] > 10
    L2 = lengths(r)
    assert np.max(np.abs(r.rest_len - L2) / L2) < 1e-9


def test_relaxed_planar_mesh_stays_relaxed_through_collapses():
    # A collapse moves the merged vertex by half the collapsed edge; carrying each moved edge's
    # rest/current ratio (not its rest length) keeps a relaxed flat mesh exactly relaxed.
    V, F = grid()
    L = relaxed(V, F)
    target = 1.6 * L.mean()
    r = remesh(V, F, L, np.zeros(len(V)), target, operations=("collapse",), max_passes=3, collapse_ratio=0.8)
    assert r.stats["collapses"] > 10
    err = np.abs(r.rest_len - lengths(r))
    assert err.max() < 1e-12 * target


# ----------------------------------------------------------------------------------------------
# Topology, lengths, quality


def stretched_cap(subdivisions: int = 3, factor: float = 2.0):
    """Unit icosphere whose cap above z = 0.6 is stretched along z, relaxed in that state: the
    growth-like case of a few percent of edges too long."""
    V, F = sphere(subdivisions)
    up = V[:, 2] > 0.6
    V[up, 2] = 0.6 + (V[up, 2] - 0.6) * factor
    return V, F


# (mesh, target / mean edge of the unstretched sphere, minimal fraction of edges within
# [4/5, 4/3] target). Refining by 2 is an exact 1-to-4 split. Split halves of an edge just over 4/3
# are 2/3 < 4/5 of the target, and there is no tangential smoothing, so the other cases leave some
# edges short (measured: grown 0.942 from 0.944 with 5.6% too long, coarsen 0.779 from 0).
CASES = {"refine": (sphere, 0.5, 0.99), "grown": (stretched_cap, 1.0, 0.93), "coarsen": (sphere, 1.4, 0.75)}


@pytest.mark.parametrize("case", list(CASES))
def test_closed_mesh_remesh_topology_and_lengths(case):
    make, scale, min_in_range = CASES[case]
    V, F = make(3)
    L = relaxed(V, F)
    target = scale * relaxed(*sphere(3)).mean()  # the unstretched mean edge
    # Botsch & Kobbelt's 4/5 (the engine's default is 0.6) so that coarsening really collapses
    r = remesh(V, F, L, np.zeros(len(V)), target, collapse_ratio=0.8)
    s = r.stats
    topo = build_topology(r.F, len(r.V))  # raises on non-manifold or inconsistent orientation
    assert topo.is_closed
    assert len(r.V) - len(topo.E) + len(r.F) == 2
    assert volume(r.V, r.F) > 0  # still outward
    assert np.all(np.bincount(r.F.ravel(), minlength=len(r.V)) > 0)  # no dangling vertex
    assert r.rest_len.shape == (len(topo.E),) and r.rest_H.shape == (len(r.V),)
    assert len(r.V) == len(V) + s["splits"] - s["collapses"]
    assert len(r.F) == len(F) + 2 * (s["splits"] - s["collapses"])
    assert s["splits"] + s["collapses"] > 100
    L2 = lengths(r) / target
    assert np.mean((L2 >= 0.8) & (L2 <= 4 / 3)) >= min_in_range
    assert not np.any(L2 > 4 / 3)  # no edge left too long
    assert s["converged"] and s["min_angle_deg"] > 25 and s["max_valence"] <= 8
    q = mesh_quality(r.V, r.F)
    assert q == {k: s[k] for k in q}


def test_boundary_kept_on_open_mesh():
    V, F = grid()
    L = relaxed(V, F)
    for scale in (0.6, 1.8):
        r = remesh(V, F, L, np.zeros(len(V)), scale * L.mean())
        assert r.stats["collapses"] + r.stats["splits"] > 10
        t0, t1 = build_topology(F, len(V)), build_topology(r.F, len(r.V))
        assert len(V) - len(t0.E) + len(F) == len(r.V) - len(t1.E) + len(r.F)
        # Every boundary vertex survives in place, and the boundary polyline keeps its length.
        bv_in = V[t0.boundary_vertices]
        bv_out = r.V[t1.boundary_vertices]
        assert all(np.min(np.linalg.norm(bv_out - x, axis=1)) == 0.0 for x in bv_in)
        per = lambda V_, t: edge_lengths(V_, t.E[t.boundary_edges]).sum()  # noqa: E731
        np.testing.assert_allclose(per(r.V, t1), per(V, t0), rtol=1e-13)
        np.testing.assert_allclose(np.abs(r.V[:, 2]).max(), 0.0)


def test_nothing_to_do_returns_input_unchanged():
    V, F = sphere(2)
    L = relaxed(V, F)
    fields = {"g": np.arange(len(V), dtype=float)}
    r = remesh(V, F, L, np.ones(len(V)), L.mean(), fields=fields)
    assert r.stats["splits"] == r.stats["collapses"] == r.stats["flips"] == 0
    assert r.stats["passes"] == 1 and r.stats["converged"]
    assert np.array_equal(r.V, V) and np.array_equal(r.F, F) and np.array_equal(r.rest_len, L)
    assert np.array_equal(r.fields["g"], fields["g"])


def test_bad_rest_length_alignment_is_rejected():
    V, F = sphere(1)
    L = relaxed(V, F)
    with pytest.raises(ValueError, match="rest_len"):
        remesh(V, F, L[:-1], np.zeros(len(V)), L.mean())


# ----------------------------------------------------------------------------------------------
# Anchors, fields, locked vertices


def test_anchors_map_exactly_through_splits():
    V, F = sphere(2)
    L = relaxed(V, F)
    face, bary = random_anchors(len(F))
    r = remesh(V, F, L, np.zeros(len(V)), 0.5 * L.mean(), anchor_face=face, anchor_bary=bary,
               operations=("split",))
    assert r.stats["splits"] > 100
    assert_valid_anchors(r, len(face))
    before = anchor_points(V, F, face, bary)
    after = anchor_points(r.V, r.F, r.anchor_face, r.anchor_bary)
    np.testing.assert_allclose(after, before, rtol=0, atol=1e-13)


def test_anchors_on_planar_mesh_keep_their_position_through_all_operations():
    # Flips and collapses retile the same planar region, so closest points are the points themselves.
    V, F = grid()
    L = relaxed(V, F)
    face, bary = random_anchors(len(F))
    for scale in (0.6, 1.8):
        r = remesh(V, F, L, np.zeros(len(V)), scale * L.mean(), anchor_face=face, anchor_bary=bary)
        assert r.stats["flips"] > 0 and r.stats["collapses"] > 0
        assert_valid_anchors(r, len(face))
        np.testing.assert_allclose(
            anchor_points(r.V, r.F, r.anchor_face, r.anchor_bary), anchor_points(V, F, face, bary), atol=1e-13
        )


def test_anchors_on_sphere_stay_close_through_collapses_and_flips():
    V, F = sphere(3)
    L = relaxed(V, F)
    face, bary = random_anchors(len(F), p=500)
    target = 1.7 * L.mean()
    r = remesh(V, F, L, np.zeros(len(V)), target, anchor_face=face, anchor_bary=bary)
    assert r.stats["collapses"] > 100 and r.stats["flips"] > 10
    assert_valid_anchors(r, len(face))
    d = np.linalg.norm(anchor_points(r.V, r.F, r.anchor_face, r.anchor_bary) - anchor_points(V, F, face, bary), axis=1)
    assert d.max() < 0.1 * target


def test_fields_and_rest_H_interpolation():
    # Linear functions of position stay exact: splits and midpoint collapses take the mean, a
    # collapse onto a boundary vertex keeps that vertex's value.
    V, F = grid()
    L = relaxed(V, F)
    lin = lambda X: X @ np.array([1.0, -2.0, 0.0]) + 0.5  # noqa: E731
    vec = lambda X: np.stack([X[:, 0], 3 * X[:, 1]], axis=1).astype(np.float32)  # noqa: E731
    fields = {"lin": lin(V), "vec": vec(V), "id": np.arange(len(V)), "on": np.ones(len(V), dtype=bool)}
    for scale in (0.6, 1.8):
        r = remesh(V, F, L, lin(V), scale * L.mean(), fields=fields)
        assert r.stats["splits"] + r.stats["collapses"] > 10
        np.testing.assert_allclose(r.fields["lin"], lin(r.V), atol=1e-12)
        np.testing.assert_allclose(r.rest_H, lin(r.V), atol=1e-12)
        assert r.fields["vec"].dtype == np.float32 and r.fields["vec"].shape == (len(r.V), 2)
        np.testing.assert_allclose(r.fields["vec"], vec(r.V), atol=1e-6)
        assert r.fields["on"].dtype == bool and r.fields["on"].all()
        assert r.fields["id"].dtype == fields["id"].dtype and r.fields["id"].min() >= 0


def test_split_field_rules_bool_and_int():
    fields = {"mask": np.array([True, False, True, True]), "label": np.array([7, 9, 1, 2])}
    r = remesh(QUAD_V, QUAD_F, relaxed(QUAD_V, QUAD_F), np.zeros(4), 2.0, fields=fields, operations=("split",))
    p = find_vertex(r.V, [2.0, 0, 0])
    assert not r.fields["mask"][p]  # True AND False
    assert r.fields["label"][p] == 7  # the first endpoint of edge (0, 1)
    a = find_vertex(r.V, QUAD_V[0])
    assert r.fields["label"][a] == 7 and r.fields["mask"][a]


def test_locked_vertices_are_neither_moved_nor_removed():
    V, F = sphere(3)
    L = relaxed(V, F)
    locked = np.zeros(len(V), dtype=bool)
    locked[np.random.default_rng(3).choice(len(V), 60, replace=False)] = True
    r = remesh(V, F, L, np.zeros(len(V)), 1.7 * L.mean(), locked=locked)
    assert r.stats["collapses"] > 100
    assert r.locked.sum() == locked.sum()
    out = r.V[r.locked]
    for x in V[locked]:
        assert np.min(np.linalg.norm(out - x, axis=1)) == 0.0


# ----------------------------------------------------------------------------------------------
# Determinism and reordering


def test_remesh_is_deterministic():
    V, F = sphere(3)
    L = relaxed(V, F) * 1.01
    face, bary = random_anchors(len(F))
    fields = {"g": np.sin(V[:, 0])}
    kw = dict(fields=fields, anchor_face=face, anchor_bary=bary)
    r1 = remesh(V, F, L, V[:, 2].copy(), 0.7 * L.mean(), **kw)
    r2 = remesh(V.copy(), F.copy(), L.copy(), V[:, 2].copy(), 0.7 * L.mean(), **kw)
    for name in ("V", "F", "rest_len", "rest_H", "anchor_face", "anchor_bary"):
        assert np.array_equal(getattr(r1, name), getattr(r2, name)), name
    assert np.array_equal(r1.fields["g"], r2.fields["g"]) and r1.stats == r2.stats


def test_remesh_renumbering_permutes_everything_consistently():
    V, F = sphere(3)
    L = relaxed(V, F) * np.linspace(0.95, 1.05, len(relaxed(V, F)))
    face, bary = random_anchors(len(F))
    kw = dict(fields={"g": V[:, 0] * V[:, 1]}, anchor_face=face, anchor_bary=bary)
    r1 = remesh(V, F, L, V[:, 2].copy(), 0.7 * L.mean(), **kw)
    r0 = remesh(V, F, L, V[:, 2].copy(), 0.7 * L.mean(), reorder=False, **kw)
    assert r1.stats == r0.stats
    assert np.all(np.diff(r1.F.min(axis=1)) >= 0)  # faces follow their smallest vertex
    # Match vertices by position (all distinct), then compare every per-vertex, per-edge and
    # per-face quantity in the common numbering.
    o1, o0 = np.lexsort(r1.V.T), np.lexsort(r0.V.T)
    m = np.empty(len(r1.V), dtype=np.int64)
    m[o1] = o0  # vertex i of r1 is vertex m[i] of r0
    assert np.array_equal(r1.V, r0.V[m])
    assert np.array_equal(r1.rest_H, r0.rest_H[m]) and np.array_equal(r1.fields["g"], r0.fields["g"][m])

    def canonical(F_):  # rotate each face so its smallest vertex comes first (orientation kept)
        k = np.argmin(F_, axis=1)[:, None]
        return F_[np.arange(len(F_))[:, None], (k + np.arange(3)) % 3]

    faces = lambda F_: {tuple(f) for f in canonical(F_)}  # noqa: E731
    assert faces(m[r1.F]) == faces(r0.F)
    E1 = np.sort(m[build_topology(r1.F, len(r1.V)).E], axis=1)
    E0 = build_topology(r0.F, len(r0.V)).E
    rest1 = {tuple(e): x for e, x in zip(E1, r1.rest_len)}
    assert rest1 == {tuple(e): x for e, x in zip(E0, r0.rest_len)}
    np.testing.assert_array_equal(
        anchor_points(r1.V, r1.F, r1.anchor_face, r1.anchor_bary),
        anchor_points(r0.V, r0.F, r0.anchor_face, r0.anchor_bary),
    )


def bandwidth(F, n):
    E = build_topology(F, n).E
    return int(np.max(E[:, 1] - E[:, 0]))


def test_reorder_is_a_geometry_preserving_permutation_with_small_bandwidth():
    V, F = sphere(3)
    rng = np.random.default_rng(5)
    shuffle = rng.permutation(len(V))
    inv = np.argsort(shuffle)
    Vs, Fs = V[shuffle], inv[F][rng.permutation(len(F))]
    vp, fp = reorder(Vs, Fs)
    assert np.array_equal(np.sort(vp), np.arange(len(V))) and np.array_equal(np.sort(fp), np.arange(len(F)))
    new_of_old = np.argsort(vp)
    V2, F2 = Vs[vp], new_of_old[Fs[fp]]
    # Same triangles, same orientation (corner order untouched).
    np.testing.assert_array_equal(V2[F2], Vs[Fs[fp]])
    assert np.all(np.diff(F2.min(axis=1)) >= 0)
    assert bandwidth(F2, len(V)) < bandwidth(Fs, len(V)) / 5
    assert np.array_equal(reorder(Vs, Fs)[0], vp)  # deterministic


# ----------------------------------------------------------------------------------------------
# Property: random planar meshes and targets


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**16), scale=st.floats(0.5, 1.9), jitter=st.floats(0.0, 0.35))
def test_random_planar_remesh_invariants(seed, scale, jitter):
    V, F = grid(9, 8, jitter=jitter, seed=seed)
    L = relaxed(V, F)
    face, bary = random_anchors(len(F), p=50, seed=seed)
    r = remesh(V, F, L, np.zeros(len(V)), scale * L.mean(), anchor_face=face, anchor_bary=bary)
    t = build_topology(r.F, len(r.V))
    assert len(r.V) - len(t.E) + len(r.F) == 1  # still a disc
    assert_valid_anchors(r, len(face))
    np.testing.assert_allclose(
        anchor_points(r.V, r.F, r.anchor_face, r.anchor_bary), anchor_points(V, F, face, bary), atol=1e-13
    )
    assert np.all(r.rest_len > 0)
    if r.stats["collapses"] == 0:
        assert np.max(np.abs(r.rest_len - lengths(r)) / lengths(r)) < 1e-9
    # Orientation is kept: every face still faces +z.
    n = np.cross(r.V[r.F[:, 1]] - r.V[r.F[:, 0]], r.V[r.F[:, 2]] - r.V[r.F[:, 0]])
    assert np.all(n[:, 2] > 0)


def uniform_form(V, F, B):
    """``(m, 3)`` ``q_i = e_iᵀ B e_i`` of a flat mesh in ``z = 0`` (its rest layout up to a rotation)."""
    e = (V[F[:, [2, 0, 1]]] - V[F[:, [1, 2, 0]]])[..., :2]
    return np.einsum("tia,ab,tib->ti", e, B, e)


@pytest.mark.parametrize("ops", [("split",), ("split", "flip"), ("split", "collapse", "flip")])
def test_a_uniform_rest_form_survives_every_operation(ops):
    """Splits and flips carry a uniform anisotropic rest form exactly; collapses an isotropic one."""
    V, F = grid(jitter=0.25)
    B = np.array([[1.3, 0.4], [0.4, -0.7]]) if "collapse" not in ops else 0.8 * np.eye(2)
    target = 0.05 if "collapse" not in ops else 0.15
    r = remesh(V, F, relaxed(V, F), np.zeros(len(V)), target, operations=ops, rest_b=uniform_form(V, F, B))
    done = [k for k in ("split", "flip", "collapse") if r.stats[k + "s"] > 0]
    assert done == [k for k in ("split", "flip", "collapse") if k in ops and (k != "split" or "collapse" not in ops)]
    # splits and flips keep rest lengths = current on a planar relaxed mesh; collapses do not, so the
    # isotropic form is compared against its rest lengths
    if "collapse" in ops:
        topo = build_topology(r.F, len(r.V))
        expected = 0.8 * r.rest_len[topo.FE] ** 2
    else:
        expected = uniform_form(r.V, r.F, B)
    np.testing.assert_allclose(r.rest_b, expected, atol=1e-12 * np.abs(expected).max())


def test_a_bent_plate_keeps_its_shape_through_remeshing():
    """A free plate whose rest form is a cylinder's (``b̄ = κ e_x e_xᵀ``) rolls into that cylinder.
    Remeshed through splits and flips, then collapses and flips, and solved again, it rolls into the
    cylinder the same mesh gives with the exact rest form (the transfer loses nothing that matters).
    That cylinder is 10-15 % below κ: the averaged mid-edge normals are biased on the irregular
    remeshed triangles (docs/model.md, "Bending")."""
    from growcli.mechanics.objective import Material, Objective
    from growcli.mechanics.solver import SolverOptions, solve
    from test_bend import cylinder

    kappa = 2.0
    V, F = grid(15, 9, jitter=0.1)
    mat = Material(young=1.0, poisson=0.3, thickness=0.01, bending="shell")
    opts = SolverOptions(max_iterations=3000, escapes=0)

    def curl(V, F, rest, rest_b):
        obj = Objective(build_topology(F, len(V)), rest, np.zeros(len(V)), mat, rest_b=rest_b)
        X, _ = solve(obj, V + np.c_[np.zeros((len(V), 2)), 0.05 * (V[:, 0] - 0.5) ** 2], opts)
        _, k, spread, _ = cylinder(X, F)
        assert spread < 0.02  # a cylinder
        return k

    rest_b = uniform_form(V, F, np.diag([kappa, 0.0]))
    assert curl(V, F, relaxed(V, F), rest_b) == pytest.approx(kappa, rel=0.05)
    fine = remesh(V, F, relaxed(V, F), np.zeros(len(V)), 0.045, rest_b=rest_b)
    r = remesh(fine.V, fine.F, fine.rest_len, fine.rest_H, 0.1, rest_b=fine.rest_b)
    assert min(fine.stats["splits"], fine.stats["flips"], r.stats["collapses"], r.stats["flips"]) > 0
    exact = curl(r.V, r.F, r.rest_len, uniform_form(r.V, r.F, np.diag([kappa, 0.0])))
    assert curl(r.V, r.F, r.rest_len, r.rest_b) == pytest.approx(exact, rel=0.03)
    assert exact == pytest.approx(kappa, rel=0.2)


def test_refining_a_curled_strip_makes_no_intersections():
    # a strip rolled 286 degrees round a radius 0.3 (a curled rim), refined from edge 0.1 to 0.02:
    # splits, flips and collapses on it must leave no pair of triangles crossing. Before the
    # intersection test snapped round-off to the plane, the split pieces of its flat triangles
    # (coplanar, half an edge apart) counted as 25 crossing pairs, which is how kale's first remesh
    # of its curled rim "made" 13 of them.
    from growcli.mechanics.contact import count_intersections

    u, v = np.linspace(0.0, 1.5, 16), np.linspace(0.0, 0.4, 5)
    U, W = np.meshgrid(u, v, indexing="ij")
    r = 0.3
    V = np.stack([r * np.sin(U / r), W, r * (1 - np.cos(U / r))], axis=-1).reshape(-1, 3)
    idx = np.arange(len(V)).reshape(len(u), len(v))
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    res = remesh(V, F, edge_lengths(V, build_topology(F, len(V)).E), np.zeros(len(V)), 0.02)
    assert res.stats["splits"] > 1000 and res.stats["flips"] > 0
    assert count_intersections(res.V, res.F) == 0


def quad_under_a_ridge(obstacle: bool):
    """A long quad folded 19 degrees along its diagonal ``ab`` (a ridge at z = 0.05, not Delaunay: the
    flip to ``c0 c1`` is wanted) and, if asked, a small tilted triangle under the ridge (z -0.01 to
    0.03, the ridge is at 0.042 above it) that the flipped quad (a valley down to z = 0) cuts."""
    V = [[0, 0, 0.05], [1, 0, 0.05], [0.5, 0.3, 0], [0.5, -0.3, 0]]
    F = [[0, 1, 2], [1, 0, 3]]
    if obstacle:
        V += [[0.45, -0.04, -0.01], [0.55, -0.04, -0.01], [0.5, 0.05, 0.03]]
        F += [[4, 5, 6]]
    V, F = np.array(V, float), np.array(F, np.int64)
    return V, F, edge_lengths(V, build_topology(F, len(V)).E)


def test_a_flip_that_would_cut_through_the_surface_is_refused():
    from growcli.mechanics.contact import count_intersections

    V, F, L = quad_under_a_ridge(obstacle=False)
    free = remesh(V, F, L, np.zeros(len(V)), 1.0, operations=("flip",))
    assert free.stats["flips"] == 1 and free.stats["refused"] == 0
    V, F, L = quad_under_a_ridge(obstacle=True)
    assert count_intersections(V, F) == 0
    # the same flip made by hand cuts the triangle
    assert count_intersections(V, np.array([[0, 3, 2], [1, 2, 3], [4, 5, 6]])) == 2  # both new faces
    held = remesh(V, F, L, np.zeros(len(V)), 1.0, operations=("flip",))
    assert held.stats["flips"] == 0 and held.stats["refused"] == 1
    assert count_intersections(held.V, held.F) == 0
