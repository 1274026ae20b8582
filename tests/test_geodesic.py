"""Heat-method geodesic distances, radial directions and closest points (growcli.geodesic)."""

import numpy as np
import pytest

from geometry import distances

from growcli.geodesic import HeatSolver, closest_points, cotan_laplacian, radial_directions
from growcli.mesh import vertex_normals
from growcli.primitives import disc, icosphere, rectangle


def vertex_source(F, v):
    f = int(np.flatnonzero((F == v).any(axis=1))[0])
    return f, (F[f] == v).astype(float)


@pytest.fixture(scope="module")
def sphere20k():
    V, F = icosphere(1.0, frequency=32)
    assert len(F) == 20480
    return V, F, HeatSolver(V, F)


def test_cotan_laplacian_is_symmetric_and_kills_constants_and_linear_functions_on_flat_meshes():
    V, F = rectangle(1.0, 0.5, 0.1)
    L = cotan_laplacian(V, F)
    assert abs(L - L.T).max() < 1e-12
    assert np.abs(L @ np.ones(len(V))).max() < 1e-12
    from growcli.mesh import build_topology

    inner = ~build_topology(F, len(V)).boundary_vertices
    x = V[:, 0] + 2 * V[:, 1]  # harmonic: zero at interior vertices
    assert np.abs((L @ x)[inner]).max() < 1e-10
    assert np.abs((L @ x)[~inner]).max() > 1e-3  # the boundary flux: the check can fail


def test_sphere_vertex_source_against_great_circle(sphere20k):
    V, F, solver = sphere20k
    f, b = vertex_source(F, 0)
    d = solver.distance([f], [b])[0]
    exact = np.arccos(np.clip(V @ V[0], -1, 1))
    err = np.abs(d - exact)
    near = exact < np.pi / 2
    # measured: near mean 0.0033 max 0.0080; whole sphere mean 0.0045 max 0.0139 (at the antipode)
    assert err[near].mean() < 0.004 and err[near].max() < 0.010
    assert err.mean() < 0.0055 and err.max() < 0.017
    assert d[0] < 0.005 and d.argmin() in F[f]  # the source is (nearly) the minimum


def test_sphere_source_inside_a_face(sphere20k):
    V, F, solver = sphere20k
    f, b = 123, np.array([0.2, 0.3, 0.5])
    p = b @ V[F[f]]
    p /= np.linalg.norm(p)
    d = solver.distance([f], [b])[0]
    exact = np.arccos(np.clip(V @ p, -1, 1))
    err = np.abs(d - exact)
    # measured: near mean 0.0033 max 0.0095, all max 0.0113 (without the offset calibration the
    # mean near error was 0.018)
    assert err[exact < np.pi / 2].mean() < 0.004
    assert err.max() < 0.015


@pytest.mark.parametrize("shape, systems", [("icosphere", 2), ("disc", 3)])
def test_a_mesh_is_factorised_once_for_every_source(monkeypatch, shape, systems):
    """What the cost rests on: building factorises the heat and Poisson systems (and the Dirichlet
    heat system on a mesh with a boundary) once; each source is back-substitutions only. The
    timings (0.12 s to build, 0.016 s a source, on the 20k-face sphere) are `make bench`'s
    sphere_20k."""
    from growcli import cholesky

    made = []
    real = cholesky.Cholesky.__init__
    monkeypatch.setattr(cholesky.Cholesky, "__init__", lambda self, A: made.append(A.shape) or real(self, A))
    V, F = icosphere(1.0, frequency=8) if shape == "icosphere" else disc(1.0, 0.1)
    solver = HeatSolver(V, F)
    assert len(made) == systems
    for v in (0, 7, 50):
        assert np.isfinite(solver.distance(*vertex_source(F, v))).all()
    faces = [int(np.flatnonzero((F == v).any(axis=1))[0]) for v in (3, 9)]
    solver.distance(faces, [np.full(3, 1 / 3)] * 2)
    assert len(made) == systems


def test_several_sources_match_one_at_a_time():
    V, F = icosphere(1.0, frequency=12)
    rng = np.random.default_rng(4)
    faces = rng.integers(0, len(F), 3)
    bary = rng.dirichlet(np.ones(3), 3)
    D = distances(V, F, faces, bary)
    assert D.shape == (3, len(V))
    solver = HeatSolver(V, F)
    for j in range(3):
        np.testing.assert_allclose(D[j], solver.distance(faces[j:j + 1], bary[j:j + 1])[0], atol=1e-12)
    # the union of separate points: the ridges between them are rounded over about one edge (0.09)
    U = solver.distance(faces, bary, union=True)
    assert U.shape == (len(V),)
    err = np.abs(U - D.min(axis=0))
    assert err.mean() < 0.04 and err.max() < 0.12  # measured: mean 0.031, max 0.11


def test_union_distance_to_a_sampled_curve():
    V, F = icosphere(1.0, frequency=12)
    a = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    f, b = closest_points(V, F, np.c_[np.cos(a), np.sin(a), 0 * a], candidates=8)
    U = distances(V, F, f, b, union=True)
    exact = np.abs(np.arcsin(np.clip(V[:, 2], -1, 1)))  # distance to the equator
    err = np.abs(U - exact)
    # measured: mean 0.0034, max 0.018 (at the poles, the cut locus); 0.008 within 0.5 of the curve
    assert err.mean() < 0.005 and err.max() < 0.025
    assert err[exact < 0.5].max() < 0.012


@pytest.mark.parametrize("centre, mean_tol, max_tol", [((0, 0, 0), 0.001, 0.008), ((0.5, 0.2, 0), 0.008, 0.02)])
def test_flat_disc_against_euclidean(centre, mean_tol, max_tol):
    V, F = disc(1.0, 0.05)
    f, b = closest_points(V, F, np.array([centre], float))
    d = distances(V, F, f, b)[0]
    err = np.abs(d - np.linalg.norm(V - np.array(centre), axis=1))
    # measured: centre mean 0.0005 max 0.0052; (0.5, 0.2) mean 0.0057 max 0.0151
    assert err.mean() < mean_tol and err.max() < max_tol


def test_radial_directions_follow_great_circles(sphere20k):
    V, F, solver = sphere20k
    d = solver.distance(*vertex_source(F, 0))[0]
    R = radial_directions(V, F, d)
    s = V[0]
    T = -(s - (V @ s)[:, None] * V)  # tangent of the great circle from s, pointing away from it
    T /= np.maximum(np.linalg.norm(T, axis=1, keepdims=True), 1e-12)
    exact = np.arccos(np.clip(V @ s, -1, 1))
    m = (exact > 0.2) & (exact < np.pi - 0.2)
    ang = np.degrees(np.arccos(np.clip((R * T).sum(1), -1, 1)))
    # measured: mean 0.38°, max 1.0°
    assert ang[m].mean() < 0.6 and ang[m].max() < 2.0
    assert np.allclose(np.linalg.norm(R[m], axis=1), 1.0)
    assert np.abs((R * vertex_normals(V, F)).sum(1)).max() < 1e-12  # tangent


def test_closest_points_exact_and_candidate_modes():
    V, F = icosphere(1.0, frequency=8)
    rng = np.random.default_rng(0)
    P = rng.normal(size=(60, 3))
    P *= (rng.uniform(0.85, 1.15, 60) / np.linalg.norm(P, axis=1))[:, None]
    f1, b1 = closest_points(V, F, P)
    f2, b2 = closest_points(V, F, P, candidates=8)
    X1 = np.einsum("qi,qij->qj", b1, V[F[f1]])
    X2 = np.einsum("qi,qij->qj", b2, V[F[f2]])
    assert np.allclose(X1, X2)
    assert np.all(b1 >= 0) and np.allclose(b1.sum(1), 1)
    d = np.linalg.norm(X1 - P, axis=1)
    # no vertex, and no point of a sampled face, is closer than the answer
    assert np.all(d <= np.linalg.norm(P[:, None] - V[None], axis=2).min(1) + 1e-12)
    W = rng.dirichlet(np.ones(3), 20)
    S = np.einsum("si,fij->fsj", W, V[F]).reshape(-1, 3)
    assert np.all(d <= np.linalg.norm(P[:, None] - S[None], axis=2).min(1) + 1e-12)


def test_closest_points_on_a_plane_is_the_orthogonal_projection():
    V, F = rectangle(2.0, 1.0, 0.1)
    P = np.array([[0.3, 0.1, 0.5], [-0.7, -0.2, -0.3], [0.05, 0.4, 2.0]])
    f, b = closest_points(V, F, P)
    X = np.einsum("qi,qij->qj", b, V[F[f]])
    assert np.allclose(X, P * [1, 1, 0], atol=1e-12)
    # outside the rectangle: the nearest boundary point
    f, b = closest_points(V, F, np.array([[3.0, 0.2, 0.1]]))
    assert np.allclose(np.einsum("qi,qij->qj", b, V[F[f]]), [[1.0, 0.2, 0.0]], atol=1e-12)


def test_closest_points_ignores_vertices_without_faces():
    """Vertices outside ``F`` (a blade's, beside the stem's faces) crowding a query must not take
    the candidates' places: the answer is the exact one, never a query left with no face."""
    V, F = icosphere(1.0, frequency=8)
    P = V[:5] * 1.01
    crowd = np.repeat(P, 20, axis=0) + 1e-4 * np.random.default_rng(0).standard_normal((100, 3))
    f, b = closest_points(np.vstack([V, crowd]), F, P, candidates=16)
    fe, be = closest_points(V, F, P)
    assert np.array_equal(f, fe) and np.allclose(b, be) and np.all(np.isfinite(b))


@pytest.mark.parametrize("how", ["coincident", "on_edge"])
def test_degenerate_faces_drop_out_of_the_heat_method(how):
    """A face flat to round-off (two corners at one point, or a corner on the opposite edge, as a grown
    plant once made) has cotangents of ~1/round-off that made the heat matrix indefinite
    (the run died on its factorisation); it encloses no area, so the operators leave it out, and the
    distance elsewhere is unchanged in accuracy."""
    from growcli.geodesic import degenerate_faces
    from growcli.mesh import build_topology

    V, F = disc(1.0, 0.05)
    E = build_topology(F, len(V)).E
    r = np.linalg.norm(V[E].mean(axis=1)[:, :2], axis=1)
    i, j = E[np.argmin(np.abs(r - 0.5))]  # an interior edge half way out
    V = V.copy()
    if how == "coincident":
        V[i] = V[j]
    else:  # the corner opposite (i, j) in one face moved onto its midpoint
        f = int(np.flatnonzero(np.isin(F, [i, j]).sum(axis=1) == 2)[0])
        k = int(np.setdiff1d(F[f], [i, j])[0])
        V[k] = 0.5 * (V[i] + V[j])
    flat = degenerate_faces(V, F)
    assert 1 <= flat.sum() <= 2
    f0, b0 = closest_points(V, F, np.zeros((1, 3)))
    d = HeatSolver(V, F).distance(f0, b0)[0]
    err = np.abs(d - np.linalg.norm(V, axis=1))
    assert np.isfinite(d).all() and err.mean() < 0.002 and err.max() < 0.02, (err.mean(), err.max())
