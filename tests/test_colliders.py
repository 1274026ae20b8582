import numpy as np
from fd import fd_gradient
import pytest

from growcli.mechanics.colliders import (
    Box,
    Capsule,
    Plane,
    Sphere,
    collider_energy,
    project_out,
)


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


ROT = rotation([1.0, 2.0, -0.5], 0.7)
COLLIDERS = {
    "plane": Plane(point=[0.1, -0.2, 0.3], normal=[0.3, -1.0, 2.0]),
    "sphere": Sphere(center=[0.2, 0.1, -0.3], radius=0.8),
    "box": Box(center=[0.1, 0.2, -0.1], half_extents=[0.5, 0.8, 0.3], rotation=ROT),
    "capsule": Capsule(a=[-0.4, 0.1, 0.0], b=[0.5, -0.3, 0.4], radius=0.35),
}


def box_local_sdf(L, h):
    """Reference box SDF in box coordinates, brute force over the closest point of the box."""
    closest = np.clip(L, -h, h)
    out = np.linalg.norm(L - closest, axis=1)
    inside = np.all(np.abs(L) <= h, axis=1)
    depth = np.min(h - np.abs(L), axis=1)
    return np.where(inside, -depth, out)


def test_analytic_distances():
    plane = Plane(point=[0, 0, 1], normal=[0, 0, 5])
    d, g = plane.signed_distance(np.array([[3.0, 4.0, 3.0], [0.0, 0.0, -1.0]]))
    assert np.allclose(d, [2.0, -2.0]) and np.allclose(g, [[0, 0, 1], [0, 0, 1]])

    sphere = Sphere(center=[1, 0, 0], radius=2)
    d, g = sphere.signed_distance(np.array([[4.0, 0, 0], [1.0, 0.5, 0]]))
    assert np.allclose(d, [1.0, -1.5]) and np.allclose(g, [[1, 0, 0], [0, 1, 0]])

    box = Box(center=[0, 0, 0], half_extents=[1, 2, 3])
    X = np.array([[3.0, 0, 0], [2.0, 3.0, 4.0], [0.5, 0, 0], [0, -1.9, 0]])
    d, g = box.signed_distance(X)
    assert np.allclose(d, [2.0, np.sqrt(3.0), -0.5, -0.1])
    assert np.allclose(g, [[1, 0, 0], np.ones(3) / np.sqrt(3), [1, 0, 0], [0, -1, 0]])

    capsule = Capsule(a=[0, 0, 0], b=[0, 0, 2], radius=0.5)
    d, g = capsule.signed_distance(np.array([[1.0, 0, 1], [0, 0, 3.0], [0, 0.2, -0.1]]))
    assert np.allclose(d, [0.5, 0.5, np.hypot(0.2, 0.1) - 0.5])
    assert np.allclose(g[:2], [[1, 0, 0], [0, 0, 1]])


def test_rotated_box_matches_brute_force():
    rng = np.random.default_rng(1)
    box = COLLIDERS["box"]
    X = rng.uniform(-1.5, 1.5, (500, 3))
    d, g = box.signed_distance(X)
    ref = box_local_sdf((X - box.center) @ box.rotation, box.half_extents)
    assert np.allclose(d, ref, atol=1e-12)
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0)


@pytest.mark.parametrize("name", sorted(COLLIDERS))
def test_sdf_gradient_is_unit_and_matches_fd(name):
    c = COLLIDERS[name]
    rng = np.random.default_rng(2)
    X = rng.uniform(-1.2, 1.2, (60, 3))
    d, g = c.signed_distance(X)
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0)
    h = 1e-6
    fd = np.stack([(c.signed_distance(X + h * e)[0] - c.signed_distance(X - h * e)[0]) / (2 * h)
                   for e in np.eye(3)], axis=1)
    # Stay away from the kinks of the SDF (medial axis), where one-sided gradients differ.
    smooth = np.linalg.norm(fd, axis=1) > 1 - 1e-6
    assert smooth.sum() > 50
    assert np.allclose(g[smooth], fd[smooth], atol=1e-6)


@pytest.mark.parametrize("name", sorted(COLLIDERS))
def test_energy_gradient_fd(name):
    c = COLLIDERS[name]
    rng = np.random.default_rng(3)
    X = rng.uniform(-1.2, 1.2, (200, 3))
    d = c.signed_distance(X)[0]
    margin, k = 0.1, 7.0
    X = X[d < margin + 0.2][:25]  # penetrating, within the margin, and just clear of it
    E, G = collider_energy(X, [c], k, margin)
    d = c.signed_distance(X)[0]
    assert E == pytest.approx(0.5 * k * np.sum(np.maximum(0, margin - d) ** 2), rel=1e-14)
    assert E > 0 and np.any(d > margin)
    fd = fd_gradient(lambda Y: collider_energy(Y, [c], k, margin)[0], X, 1e-6)
    assert np.linalg.norm(G - fd) / np.linalg.norm(fd) < 1e-6
    assert np.all(G[d >= margin] == 0.0)


def test_box_edge_and_corner_gradient_fd():
    box = COLLIDERS["box"]
    h = box.half_extents
    rng = np.random.default_rng(4)
    # Box-local points in the Voronoi regions of an edge (two axes out) and of a corner (three out),
    # where the SDF is the distance to that edge / corner.
    edge = np.column_stack([h[0] + rng.uniform(0.01, 0.08, 8), -h[1] - rng.uniform(0.01, 0.08, 8),
                            rng.uniform(-0.8, 0.8, 8) * h[2]])
    corner = h * np.sign(rng.normal(size=(8, 3))) * (1 + rng.uniform(0.02, 0.2, (8, 3)))
    L = np.vstack([edge, corner])
    X = box.center + L @ box.rotation.T
    d = box.signed_distance(X)[0]
    assert np.allclose(d, box_local_sdf(L, h))
    margin, k = 0.5, 3.0
    E, G = collider_energy(X, [box], k, margin)
    assert E > 0
    fd = fd_gradient(lambda Y: collider_energy(Y, [box], k, margin)[0], X, 1e-6)
    assert np.linalg.norm(G - fd) / np.linalg.norm(fd) < 1e-6


def test_energy_sums_over_colliders_and_is_zero_outside():
    rng = np.random.default_rng(5)
    X = rng.uniform(-1, 1, (50, 3))
    cs = list(COLLIDERS.values())
    E, G = collider_energy(X, cs, 2.0, 0.05)
    parts = [collider_energy(X, [c], 2.0, 0.05) for c in cs]
    assert E == pytest.approx(sum(p[0] for p in parts), rel=1e-13)
    assert np.allclose(G, sum(p[1] for p in parts), rtol=1e-13, atol=0)
    far = np.array([[10.0, 10.0, 10.0]])
    E, G = collider_energy(far, [COLLIDERS["sphere"]], 2.0, 0.05)
    assert E == 0.0 and np.all(G == 0.0)


@pytest.mark.parametrize("margin", [0.0, 0.05])
@pytest.mark.parametrize("name", sorted(COLLIDERS))
def test_project_out_single_collider(name, margin):
    c = COLLIDERS[name]
    rng = np.random.default_rng(6)
    X = rng.uniform(-1.2, 1.2, (400, 3))
    d = c.signed_distance(X)[0]
    assert np.any(d < 0)
    Y = project_out(X, [c], margin)
    dy = c.signed_distance(Y)[0]
    assert np.all(dy >= margin)
    clear = d >= margin
    assert np.array_equal(Y[clear], X[clear])
    # One convex collider: each moved vertex lands on the offset surface, moved the shortest way.
    moved = ~clear
    assert np.allclose(dy[moved], margin, atol=1e-9)
    assert np.allclose(np.linalg.norm(Y[moved] - X[moved], axis=1), margin - d[moved], atol=1e-9)


def test_project_out_overlapping_colliders():
    cs = [
        Plane(point=[0, 0, 0], normal=[0, 0, 1]),
        Sphere(center=[0, 0, 0.3], radius=0.5),
        Box(center=[0.4, 0.0, 0.2], half_extents=[0.3, 0.3, 0.3], rotation=ROT),
        Capsule(a=[-0.6, -0.2, 0.1], b=[0.2, 0.5, 0.4], radius=0.2),
    ]
    rng = np.random.default_rng(7)
    X = rng.uniform(-1, 1, (2000, 3))
    assert sum(np.sum(c.signed_distance(X)[0] < 0.02) for c in cs) > 500
    Y = project_out(X, cs, margin=0.02)
    for c in cs:
        assert np.all(c.signed_distance(Y)[0] >= 0.02)
    assert project_out(Y, cs, margin=0.02).tobytes() == Y.tobytes()


def test_project_out_reports_no_room():
    # Solid below z = 1 and solid above z = 0: together they fill space.
    cs = [Plane(point=[0, 0, 1], normal=[0, 0, 1]), Plane(point=[0, 0, 0], normal=[0, 0, -1])]
    with pytest.raises(RuntimeError, match="no room"):
        project_out(np.array([[0.0, 0.0, 0.5]]), cs, max_sweeps=10)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Plane(point=[0, 0, 0], normal=[0, 0, 0]), "normal must be non-zero"),
        (lambda: Plane(point=[0, 0], normal=[0, 0, 1]), "plane point must be a 3-vector"),
        (lambda: Sphere(center=[0, 0, 0], radius=0), "radius must be"),
        (lambda: Sphere(center=[0, np.nan, 0], radius=1), "sphere center must be finite"),
        (lambda: Box(center=[0, 0, 0], half_extents=[1, -1, 1]), "half_extents must all be > 0"),
        (lambda: Box(center=[0, 0, 0], half_extents=[1, 1, 1], rotation=2 * np.eye(3)),
         "orthonormal"),
        (lambda: Box(center=[0, 0, 0], half_extents=[1, 1, 1], rotation=-np.eye(3)), "reflection"),
        (lambda: Capsule(a=[1, 1, 1], b=[1, 1, 1], radius=1), "must differ"),
        (lambda: Capsule(a=[0, 0, 0], b=[1, 1, 1], radius=-2), "capsule radius"),
    ],
)
def test_construction_validation(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_function_validation():
    X = np.zeros((3, 3))
    s = COLLIDERS["sphere"]
    with pytest.raises(ValueError, match="shape"):
        collider_energy(np.zeros((3, 2)), [s], 1.0)
    with pytest.raises(ValueError, match="list or tuple"):
        collider_energy(X, s, 1.0)
    with pytest.raises(ValueError, match=r"colliders\[1\]"):
        project_out(X, [s, "sphere"])
    with pytest.raises(ValueError, match="stiffness"):
        collider_energy(X, [s], -1.0)
    with pytest.raises(ValueError, match="margin"):
        project_out(X, [s], margin=-0.1)


def test_colliders_are_immutable():
    s = Sphere(center=[0, 0, 0], radius=1)
    with pytest.raises(Exception):
        s.radius = 2.0
    with pytest.raises(ValueError):
        s.center[0] = 1.0
