import numpy as np
from fd import fd_gradient
import pytest
import scipy.sparse as sp
import trimesh
from scipy.sparse.csgraph import shortest_path

from growcli.mechanics.contact import (
    SelfContact,
    count_intersections,
    intersecting_face_pairs,
    triangles_intersect,
)
from growcli.mesh import build_topology


def sheet(nx, ny, h, z=0.0, jitter=0.0, seed=0):
    """Triangulated ``nx`` x ``ny`` grid of spacing ``h`` in the plane ``z``, jittered in-plane."""
    x, y = np.meshgrid(np.arange(nx) * h, np.arange(ny) * h, indexing="ij")
    V = np.column_stack([x.ravel(), y.ravel(), np.full(nx * ny, z)])
    V[:, :2] += np.random.default_rng(seed).uniform(-jitter, jitter, (nx * ny, 2)) * h
    idx = np.arange(nx * ny).reshape(nx, ny)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    F = np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return V, F


def union(*meshes):
    Vs, Fs, off = [], [], 0
    for V, F in meshes:
        Vs.append(V)
        Fs.append(F + off)
        off += len(V)
    return np.vstack(Vs), np.vstack(Fs)


def two_sheets(gap, h=0.1, n=6, jitter=0.0, seed=0):
    return union(sheet(n, n, h, 0.0, jitter, seed), sheet(n, n, h, gap, jitter, seed + 1))


def folded_strip(n_along=40, n_across=4, h=0.1, radius=0.08):
    """A strip bent into a tight U: its two arms face each other ``2 * radius`` apart."""
    V, F = sheet(n_along, n_across, h)
    s = V[:, 0]
    L = s.max() / 2 - np.pi * radius / 2
    out = V.copy()
    arc = (s > L) & (s < L + np.pi * radius)
    phi = (s[arc] - L) / radius
    out[arc, 0] = L + radius * np.sin(phi)
    out[arc, 2] = radius * (1 - np.cos(phi))
    back = s >= L + np.pi * radius
    out[back, 0] = L - (s[back] - L - np.pi * radius)
    out[back, 2] = 2 * radius
    return out, F


def point_face_distances(V, F, P):
    """Distance from vertex ``P[:, 0]`` to face ``P[:, 1]`` (trimesh's closest point, independent of ours)."""
    q = trimesh.triangles.closest_point(V[F[P[:, 1]]], V[P[:, 0]])
    return np.linalg.norm(V[P[:, 0]] - q, axis=1)


def brute_pairs(V, F, r, rings):
    """All (vertex, face) pairs closer than ``r`` with every corner more than ``rings`` edges from
    the vertex, by brute force."""
    n = len(V)
    E = build_topology(F, n).E
    A = sp.csr_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    hops = shortest_path(A, directed=False, unweighted=True)
    i, f = np.nonzero(hops[:, F].min(axis=2) > rings)
    P = np.column_stack([i, f])
    return P[point_face_distances(V, F, P) < r]


# ------------------------------------------------------------------------------------------------
# SelfContact
# ------------------------------------------------------------------------------------------------


def test_parallel_sheets_repel():
    V, F = two_sheets(gap=0.06)
    n = len(V) // 2
    sc = SelfContact(F, len(V), d0=0.1, stiffness=5.0, rings=3)
    sc.update(V)
    E, G = sc.energy(V)
    assert E > 0
    force = -G
    assert np.all(force[n:, 2] >= 0) and force[n:, 2].sum() > 0  # top sheet pushed up
    assert np.all(force[:n, 2] <= 0) and force[:n, 2].sum() < 0  # bottom sheet pushed down
    assert np.allclose(force.sum(axis=0), 0, atol=1e-12)  # internal forces balance
    # Every pair couples the two sheets, never a sheet with itself.
    assert np.all((sc.pairs[:, 0] < n) != (F[sc.pairs[:, 1], 0] < n))
    assert sc.energy(V + 1e-3 * force)[0] < E


def test_vertex_over_a_face_centre_is_repelled():
    # A vertex 0.1 h above the centre of a triangle of edge h is 0.58 h from its corners: vertex-vertex
    # repulsion at d0 = h / 2 would let it through; the distance to the face stops it.
    h = 1.0
    tri = np.array([[0, 0, 0], [h, 0, 0], [h / 2, h * np.sqrt(3) / 2, 0]])
    other = np.array([[h / 2, h / np.sqrt(12), 0.1 * h], [h / 2, h / np.sqrt(12), 5], [h / 2 + 1, h / np.sqrt(12), 5]])
    V = np.vstack([tri, other])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    sc = SelfContact(F, len(V), d0=0.5 * h, stiffness=1.0, rings=0)
    E, G = sc.energy(V)
    assert np.linalg.norm(V[3] - V[:3], axis=1).min() > 0.5 * h
    assert E == pytest.approx(0.5 * (0.5 - 0.1) ** 2)
    assert G[3, 2] < 0 and np.allclose(G[3, :2], 0, atol=1e-12)  # pushed up, off the face
    assert np.allclose(G[:3, 2], G[3, 2] * -np.ones(3) / 3)  # the face's corners share the reaction


def test_flat_sheet_has_no_contact():
    V, F = sheet(12, 12, 0.1, jitter=0.2, seed=3)
    sc = SelfContact(F, len(V), d0=0.1, stiffness=1.0, rings=3)
    E, G = sc.energy(V)
    assert len(sc.pairs) == 0 and E == 0.0 and np.all(G == 0.0)
    # The zero comes from the ring exclusion: without it neighbours would repel.
    E0, _ = SelfContact(F, len(V), d0=0.1, stiffness=1.0, rings=0).energy(V)
    assert E0 > 0


@pytest.mark.parametrize("rings", [1, 3])
def test_pairs_match_brute_force(rings):
    V, F = folded_strip()
    V = V + np.random.default_rng(4).normal(scale=0.01, size=V.shape)
    sc = SelfContact(F, len(V), d0=0.12, stiffness=1.0, rings=rings, skin=0.4)
    sc.update(V)
    ref = brute_pairs(V, F, 0.12 * 1.4, rings)
    assert len(ref) > 20
    assert np.array_equal(sc.pairs, ref)


def test_pairs_match_brute_force_when_the_dense_grid_is_coarsened():
    # a folded strip and a far sheet: cells of the strip's size would number ~1e6 for ~200
    # vertices, so the grid widens its cells to stay dense; the pairs must not change
    Vs, Fs = folded_strip()
    Vs = Vs + np.random.default_rng(6).normal(scale=0.01, size=Vs.shape)
    V, F = union((Vs, Fs), sheet(3, 3, 0.1, z=30.0))
    V[-9:, :2] += 30.0
    sc = SelfContact(F, len(V), d0=0.12, stiffness=1.0, rings=3, skin=0.4)
    sc.update(V)
    ref = brute_pairs(V, F, 0.12 * 1.4, 3)
    assert len(ref) > 20
    assert np.array_equal(sc.pairs, ref)


def test_energy_matches_direct_sum():
    V, F = folded_strip()
    V = V + np.random.default_rng(5).normal(scale=0.01, size=V.shape)
    d0, k = 0.17, 3.0
    sc = SelfContact(F, len(V), d0=d0, stiffness=k, rings=2)
    E, _ = sc.energy(V)
    P = brute_pairs(V, F, d0, 2)
    d = point_face_distances(V, F, P)
    assert len(P) > 10
    assert E == pytest.approx(0.5 * k * np.sum((d0 - d) ** 2), rel=1e-12)


def test_energy_gradient_fd():
    V, F = two_sheets(gap=0.05, n=5, jitter=0.25, seed=6)
    V = V + np.random.default_rng(7).normal(scale=0.02, size=V.shape)
    sc = SelfContact(F, len(V), d0=0.1, stiffness=2.0, rings=3)
    E, G = sc.energy(V)
    d = point_face_distances(V, F, sc.pairs)
    assert E > 0 and np.sum(d < 0.1) > 10 and np.any(d >= 0.1)  # active and inactive candidates
    fd = fd_gradient(lambda X: sc.energy(X)[0], V, 1e-6)
    assert np.linalg.norm(G - fd) / np.linalg.norm(fd) < 1e-6


def test_energy_rebuilds_pairs_after_large_motion():
    V, F = two_sheets(gap=1.0)
    sc = SelfContact(F, len(V), d0=0.1, stiffness=1.0, rings=3)
    sc.update(V)
    assert len(sc.pairs) == 0
    W = V.copy()
    W[len(V) // 2:, 2] = 0.05  # far beyond the skin: the stale list would miss every pair
    E, G = sc.energy(W)
    E_fresh, G_fresh = SelfContact(F, len(V), d0=0.1, stiffness=1.0, rings=3).energy(W)
    assert E > 0 and E == E_fresh and np.array_equal(G, G_fresh)


def test_unreferenced_vertices_take_no_part():
    V, F = two_sheets(gap=0.05)
    V = np.vstack([V, V[:3] + [0, 0, 0.01]])  # stray vertices right on top of the bottom sheet
    sc = SelfContact(F, len(V), d0=0.1, stiffness=1.0, rings=3)
    sc.update(V)
    assert len(sc.pairs) > 0 and sc.pairs[:, 0].max() < len(V) - 3


def test_self_contact_validation():
    V, F = sheet(3, 3, 0.1)
    with pytest.raises(ValueError, match="d0"):
        SelfContact(F, len(V), d0=0.0, stiffness=1.0)
    with pytest.raises(ValueError, match="stiffness"):
        SelfContact(F, len(V), d0=0.1, stiffness=-1.0)
    with pytest.raises(ValueError, match="rings"):
        SelfContact(F, len(V), d0=0.1, stiffness=1.0, rings=1.5)
    with pytest.raises(ValueError, match="skin"):
        SelfContact(F, len(V), d0=0.1, stiffness=1.0, skin=-0.1)
    with pytest.raises(ValueError, match="face indices"):
        SelfContact(F, 4, d0=0.1, stiffness=1.0)
    sc = SelfContact(F, len(V), d0=0.1, stiffness=1.0)
    with pytest.raises(ValueError, match="expected 9 vertices"):
        sc.energy(V[:5])
    with pytest.raises(ValueError, match="finite"):
        sc.update(np.full_like(V, np.nan))


# ------------------------------------------------------------------------------------------------
# Triangle-triangle intersection
# ------------------------------------------------------------------------------------------------


def _orient(a, b, c, d):
    return np.einsum("ij,ij->i", np.cross(a - c, b - c), d - c)


def reference_intersect(A, B):
    """Triangles in general position meet iff an edge of one pierces the other."""
    hit = np.zeros(len(A), bool)
    for X, Y in ((A, B), (B, A)):
        p, q, r = Y[:, 0], Y[:, 1], Y[:, 2]
        for i in range(3):
            a, b = X[:, i], X[:, (i + 1) % 3]
            o = [_orient(a, b, p, q), _orient(a, b, q, r), _orient(a, b, r, p)]
            across = _orient(p, q, r, a) * _orient(p, q, r, b) < 0
            hit |= across & (((o[0] > 0) & (o[1] > 0) & (o[2] > 0))
                             | ((o[0] < 0) & (o[1] < 0) & (o[2] < 0)))
    return hit


def test_triangle_test_matches_reference_on_random_pairs():
    rng = np.random.default_rng(8)
    A = rng.random((20000, 3, 3))
    B = rng.random((20000, 3, 3))
    ref = reference_intersect(A, B)
    assert 0.1 < ref.mean() < 0.9
    assert np.array_equal(triangles_intersect(A, B), ref)
    # Symmetric and independent of the corners' order.
    assert np.array_equal(triangles_intersect(B[:, [2, 0, 1]], A[:, [0, 2, 1]]), ref)


@pytest.mark.parametrize(
    "B, expected",
    [
        ([[1, 1, 0], [3, 1, 0], [1, 3, 0]], True),  # coplanar, overlapping
        ([[0.5, 0.5, 0], [1, 0.5, 0], [0.5, 1, 0]], True),  # coplanar, inside
        ([[-1, -1, 0], [9, -1, 0], [-1, 9, 0]], True),  # coplanar, containing
        ([[5, 5, 0], [6, 5, 0], [5, 6, 0]], False),  # coplanar, apart
        ([[1, 1, 0], [1, 1, 1], [2, 1, 1]], True),  # a corner touching the interior
        ([[1, 1, 1e-9], [1, 1, 1], [2, 1, 1]], False),  # just above it
        ([[4, 0, 0], [2, 2, -1], [2, 2, 1]], True),  # an edge crossing through an edge
        ([[0, 0, 1], [4, 0, 1], [0, 4, 1]], False),  # parallel planes
        ([[0, 0, 0], [0, 0, 0], [1, 1, 1]], False),  # degenerate
    ],
)
def test_triangle_test_special_cases(B, expected):
    A = np.array([[[0, 0, 0], [4, 0, 0], [0, 4, 0]]], float)
    B = np.array([B], float)
    assert triangles_intersect(A, B)[0] == expected
    assert triangles_intersect(B, A)[0] == expected


def test_pieces_of_one_flat_triangle_never_cross():
    # the pieces a remesher's splits make of a flat triangle lie in one plane up to round-off
    # (~1e-17 of their size); read as signs, that round-off called pieces half an edge apart crossing
    # (7 pairs over these 20 triangles before the plane test snapped it to the plane)
    rng = np.random.default_rng(0)
    for _ in range(20):
        R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        V, F = rng.normal(size=(3, 3)) @ R.T * 0.05 + rng.normal(size=3), np.array([[0, 1, 2]])
        for _ in range(3):
            V, F = trimesh.remesh.subdivide(V, F)
        assert count_intersections(V, F) == 0
        # ... while a copy tilted 5 degrees about a line through its centre crosses it along that line
        c, axis = V.mean(axis=0), V[1] - V[0]
        tilt = trimesh.transformations.rotation_matrix(np.radians(5), axis, c)
        W = trimesh.transform_points(V, tilt)
        assert count_intersections(*union((V, F), (W, F))) > 0


def test_two_crossing_triangles():
    V = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [0.5, 0.5, -1], [0.5, 0.5, 1], [3, 3, 0.5]])
    assert count_intersections(V, [[0, 1, 2], [3, 4, 5]]) == 1
    V[3:, 0] += 10
    assert count_intersections(V, [[0, 1, 2], [3, 4, 5]]) == 0


def icosphere(subdivisions, center=(0, 0, 0)):
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.array(m.vertices) + center, np.array(m.faces)


def test_icosphere_clean_and_pushed_through():
    V, F = icosphere(3)
    assert count_intersections(V, F) == 0
    W = V.copy()
    W[0] = -1.3 * V[0]  # through the opposite side
    assert count_intersections(W, F) > 0


def test_sphere_pairs():
    overlapping = union(icosphere(2), icosphere(2, center=(1.2, 0, 0)))
    assert count_intersections(*overlapping) > 0
    apart = union(icosphere(2), icosphere(2, center=(2.1, 0, 0)))
    assert count_intersections(*apart) == 0


def test_parallel_disjoint_sheets():
    V, F = two_sheets(gap=1e-3, n=10, jitter=0.2)
    assert count_intersections(V, F) == 0
    V[len(V) // 2 + 45, 2] = -0.01  # poke one vertex of the top sheet through the bottom one
    assert count_intersections(V, F) > 0


def test_grid_finds_exactly_the_brute_force_pairs():
    V, F = union(icosphere(2), icosphere(1, center=(0.9, 0.2, 0.1)))
    V[5] = -1.2 * V[5]
    i, j = np.triu_indices(len(F), 1)
    disjoint = ~np.any(F[i][:, :, None] == F[j][:, None, :], axis=(1, 2))
    i, j = i[disjoint], j[disjoint]
    hit = triangles_intersect(V[F[i]], V[F[j]])
    ref = np.column_stack([i[hit], j[hit]])
    assert len(ref) > 20
    assert np.array_equal(intersecting_face_pairs(V, F), ref)


def test_intersection_validation():
    V, F = icosphere(1)
    with pytest.raises(ValueError, match="face indices"):
        count_intersections(V, F + len(V))
    with pytest.raises(ValueError, match=r"shape \(m, 3\)"):
        count_intersections(V, F[:, :2])
    with pytest.raises(ValueError, match="integers"):
        count_intersections(V, F.astype(float))
    with pytest.raises(ValueError, match="shape"):
        triangles_intersect(np.zeros((2, 3, 3)), np.zeros((3, 3, 3)))
