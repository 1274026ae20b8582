"""Tests for growcli.primitives: initial meshes, check_mesh, load_mesh, make_primitive."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from geometry import volume

from growcli.mesh import MeshError, build_topology, edge_lengths, face_areas, face_normals
from growcli.primitives import (
    MAX_FACES,
    PRIMITIVES,
    check_mesh,
    cylinder,
    disc,
    icosphere,
    load_mesh,
    make_primitive,
    mesh_size,
    rectangle,
    triangle,
)

EPS = np.finfo(np.float64).eps

# One moderate instance of each shape: (name, params, Euler characteristic).
CASES = [
    ("icosphere", dict(radius=1.3, edge=0.1), 2),
    ("disc", dict(radius=2.0, edge=0.15), 1),
    ("rectangle", dict(width=3.0, height=1.7, edge=0.12), 1),
    ("cylinder", dict(radius=0.8, height=2.5, edge=0.1), 0),
    ("triangle", dict(size=1.5, edge=0.07), 1),
]
FLAT = {"disc", "rectangle", "triangle"}


def corner_angles(V, F):
    """``(m, 3)`` interior angles in degrees."""
    P = V[F]
    out = np.empty(F.shape)
    for i in range(3):
        u = P[:, (i + 1) % 3] - P[:, i]
        w = P[:, (i + 2) % 3] - P[:, i]
        c = np.einsum("ij,ij->i", u, w) / (np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1))
        out[:, i] = np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
    return out


def quality(V, F):
    """(mean, min, max edge length, min angle in degrees)."""
    L = edge_lengths(V, build_topology(F, len(V)).E)
    return float(L.mean()), float(L.min()), float(L.max()), float(corner_angles(V, F).min())


def euler(V, F):
    return len(V) - len(build_topology(F, len(V)).E) + len(F)


def assert_quality(name, V, F, edge):
    mean, lo, hi, ang = quality(V, F)
    report = f"{name}: edge {edge:g}, mean {mean:.4g}, min {lo:.4g}, max {hi:.4g}, min angle {ang:.1f}"
    print(report)
    assert abs(mean / edge - 1.0) <= 0.15, report
    assert ang > 25.0, report


def max_opposite_angle_sum(V, F):
    """Largest sum of the two angles facing an interior edge (<= 180 means locally Delaunay)."""
    t = build_topology(F, len(V))
    e = np.flatnonzero(t.interior_edges)
    a, b = V[t.E[e, 0]], V[t.E[e, 1]]
    total = np.zeros(len(e))
    for side in (0, 1):
        o = V[t.EO[e, side]]
        u, w = a - o, b - o
        c = np.einsum("ij,ij->i", u, w) / (np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1))
        total += np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
    return float(total.max())


# --------------------------------------------------------------------------------------------------
# Every primitive
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name, params, chi", CASES, ids=[c[0] for c in CASES])
def test_primitive_is_valid_mesh(name, params, chi):
    V, F = make_primitive(name, **params)
    assert V.dtype == np.float64 and V.ndim == 2 and V.shape[1] == 3 and V.flags.c_contiguous
    assert F.dtype == np.int64 and F.ndim == 2 and F.shape[1] == 3
    check_mesh(V, F)
    assert euler(V, F) == chi
    topo = build_topology(F, len(V))
    assert topo.is_closed == (name == "icosphere")


@pytest.mark.parametrize("name, params, chi", CASES, ids=[c[0] for c in CASES])
def test_primitive_edge_statistics(name, params, chi):
    V, F = make_primitive(name, **params)
    assert_quality(name, V, F, params["edge"])
    assert max_opposite_angle_sum(V, F) <= 180.0 + 1e-9


@pytest.mark.parametrize("name, params, chi", CASES, ids=[c[0] for c in CASES])
def test_primitive_is_deterministic(name, params, chi):
    V1, F1 = make_primitive(name, **params)
    V2, F2 = make_primitive(name, **dict(reversed(list(params.items()))))
    assert V1.tobytes() == V2.tobytes()
    assert F1.tobytes() == F2.tobytes()


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(PRIMITIVES),
    ratio=st.floats(5.0, 40.0),
    aspect=st.floats(1.0, 3.0),
)
def test_quality_over_resolutions(name, ratio, aspect):
    # ratio: how many edges the shape's defining length spans (radius, smaller side, side).
    edge = 0.1
    size = ratio * edge
    params = {
        "icosphere": dict(radius=size, edge=edge),
        "disc": dict(radius=size, edge=edge),
        "rectangle": dict(width=size * aspect, height=size, edge=edge),
        "cylinder": dict(radius=size, height=size * aspect, edge=edge),
        "triangle": dict(size=size, edge=edge),
    }[name]
    V, F = make_primitive(name, **params)
    check_mesh(V, F)
    assert_quality(name, V, F, edge)
    assert max_opposite_angle_sum(V, F) <= 180.0 + 1e-9


def test_flat_primitives_face_up():
    for name, params, _ in CASES:
        if name not in FLAT:
            continue
        V, F = make_primitive(name, **params)
        assert np.all(V[:, 2] == 0.0), name
        N = face_normals(V, F)
        assert np.all(N[:, 2] > 1.0 - 1e-12), name


# --------------------------------------------------------------------------------------------------
# Icosphere
# --------------------------------------------------------------------------------------------------


def test_icosphere_on_sphere_and_outward():
    R = 2.7
    V, F = icosphere(R, 0.2)
    r = np.linalg.norm(V, axis=1)
    assert np.abs(r - R).max() <= 8 * EPS * R
    centroids = V[F].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", face_normals(V, F), centroids) > 0)
    # Inscribed polyhedron: a little less than the ball's volume, converging to it.
    ball = 4.0 / 3.0 * math.pi * R**3
    assert 0.97 * ball < volume(V, F) < ball


def test_icosphere_resolution_keywords():
    V, F = icosphere(1.0, frequency=1)
    assert V.shape == (12, 3) and F.shape == (20, 3)
    assert np.allclose(edge_lengths(V, build_topology(F, 12).E), 4 / math.sqrt(10 + 2 * math.sqrt(5)))
    for s in range(4):
        V, F = icosphere(1.0, subdivisions=s)
        assert len(F) == 20 * 4**s and len(V) == 10 * 4**s + 2
        check_mesh(V, F)
    V7, F7 = icosphere(1.0, frequency=7)
    assert len(F7) == 20 * 49 and len(V7) == 10 * 49 + 2
    check_mesh(V7, F7)
    V2, F2 = icosphere(1.0, subdivisions=1)
    V3, F3 = icosphere(1.0, frequency=2)
    assert V2.tobytes() == V3.tobytes() and F2.tobytes() == F3.tobytes()


@pytest.mark.parametrize(
    "kwargs",
    [dict(), dict(edge=0.1, frequency=3), dict(edge=0.1, subdivisions=2),
     dict(subdivisions=-1), dict(subdivisions=1.5), dict(frequency=0), dict(frequency=True)],
)  # fmt: skip
def test_icosphere_bad_resolution(kwargs):
    with pytest.raises(ValueError, match="icosphere"):
        icosphere(1.0, **kwargs)


# --------------------------------------------------------------------------------------------------
# Disc
# --------------------------------------------------------------------------------------------------


def test_disc_rings_and_boundary():
    R, edge = 1.7, 0.12
    V, F = disc(R, edge)
    topo = build_topology(F, len(V))
    r = np.hypot(V[:, 0], V[:, 1])
    b = topo.boundary_vertices
    assert np.abs(r[b] - R).max() <= 4 * EPS * R  # boundary exactly on the circle
    assert r[~b].max() < R * (1 - 1e-6)
    assert np.array_equal(V[0], np.zeros(3))
    # Rings: radii i R / N, ring i holding 6 i vertices.
    N = b.sum() // 6
    assert b.sum() == 6 * N
    ring = np.rint(r / (R / N)).astype(int)
    assert np.abs(r - ring * R / N).max() <= 1e-12 * R
    assert np.array_equal(np.bincount(ring), np.concatenate([[1], 6 * np.arange(1, N + 1)]))
    # Area: the inscribed 6N-gon.
    polygon = 0.5 * 6 * N * R**2 * math.sin(2 * math.pi / (6 * N))
    assert math.isclose(face_areas(V, F).sum(), polygon, rel_tol=1e-12)


def test_disc_has_no_radial_seams():
    # Unrotated rings of 6 i vertices would all have vertices on the six hexagon directions
    # (multiples of 60 degrees): six straight seams through every ring.
    V, F = disc(1.0, 0.05)
    theta = np.degrees(np.arctan2(V[1:, 1], V[1:, 0])) % 60.0
    on_seam = np.minimum(theta, 60.0 - theta) < 1e-6
    assert on_seam.sum() <= 2


# --------------------------------------------------------------------------------------------------
# Rectangle, cylinder, triangle
# --------------------------------------------------------------------------------------------------


def test_rectangle_extent_and_boundary():
    w, h = 2.3, 1.1
    V, F = rectangle(w, h, 0.1)
    assert V[:, 0].min() == -w / 2 and V[:, 0].max() == w / 2
    assert V[:, 1].min() == -h / 2 and V[:, 1].max() == h / 2
    b = build_topology(F, len(V)).boundary_vertices
    on_side = (np.abs(np.abs(V[:, 0]) - w / 2) == 0) | (np.abs(np.abs(V[:, 1]) - h / 2) == 0)
    assert np.array_equal(b, on_side)
    assert math.isclose(face_areas(V, F).sum(), w * h, rel_tol=1e-12)


def test_cylinder_shape_and_outward():
    R, H = 0.6, 1.9
    V, F = cylinder(R, H, 0.08)
    assert np.abs(np.hypot(V[:, 0], V[:, 1]) - R).max() <= 4 * EPS * R
    assert V[:, 2].min() == 0.0 and V[:, 2].max() == H
    topo = build_topology(F, len(V))
    b = topo.boundary_vertices
    assert np.array_equal(b, (V[:, 2] == 0.0) | (V[:, 2] == H))  # two rims, nothing else open
    c = V[F].mean(axis=1)
    radial = np.c_[c[:, 0], c[:, 1], np.zeros(len(c))]
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    N = face_normals(V, F)
    assert np.all(np.einsum("ij,ij->i", N, radial) > 0.99)  # outward, nearly radial


def test_triangle_corners():
    s = 1.3
    V, F = triangle(s, 0.1)
    assert len(F) == 13**2
    corners = V[[np.argmin(V[:, 0]), np.argmax(V[:, 0]), np.argmax(V[:, 1])]]
    assert np.allclose(corners.mean(axis=0), 0.0, atol=1e-15)  # centroid at the origin
    assert corners[2, 0] == 0.0 and corners[2, 1] > 0  # apex on +y
    d = np.linalg.norm(corners - np.roll(corners, 1, axis=0), axis=1)
    assert np.allclose(d, s, rtol=1e-14)
    assert math.isclose(face_areas(V, F).sum(), math.sqrt(3) / 4 * s**2, rel_tol=1e-12)
    mean, lo, hi, _ = quality(V, F)
    assert math.isclose(lo, hi, rel_tol=1e-12)  # all triangles equilateral


# --------------------------------------------------------------------------------------------------
# make_primitive errors
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "shape, params, pattern",
    [
        ("cube", dict(size=1.0, edge=0.1), r"unknown primitive 'cube'.*icosphere"),
        ("disc", dict(radius=1.0, edge=0.1, height=2.0), r"disc: unknown parameter.*height"),
        ("disc", dict(radius=1.0), r"disc: missing parameter.*edge"),
        ("disc", dict(radius=0.0, edge=0.1), r"disc: radius must be a positive"),
        ("disc", dict(radius=-1.0, edge=0.1), r"disc: radius must be a positive"),
        ("disc", dict(radius=1.0, edge=float("nan")), r"disc: edge must be a positive"),
        ("disc", dict(radius=1.0, edge=float("inf")), r"disc: edge must be a positive"),
        ("disc", dict(radius="1", edge=0.1), r"disc: radius must be a number"),
        ("disc", dict(radius=True, edge=0.1), r"disc: radius must be a number"),
        ("disc", dict(radius=1.0, edge=2.5), r"disc: edge 2.5 is larger than the disc's diameter"),
        ("icosphere", dict(radius=1.0, edge=3.0), r"icosphere: edge 3 is larger"),
        ("rectangle", dict(width=3.0, height=0.5, edge=0.6), r"rectangle: edge 0.6 is larger"),
        ("cylinder", dict(radius=1.0, height=0.2, edge=0.3), r"cylinder: edge 0.3 is larger"),
        ("cylinder", dict(radius=0.1, height=5.0, edge=0.3), r"cylinder: edge 0.3 is larger"),
        ("triangle", dict(size=1.0, edge=1.5), r"triangle: edge 1.5 is larger"),
        ("disc", dict(radius=1.0, edge=1e-5), r"disc: .* faces, more than the 2,000,000 limit"),
        ("icosphere", dict(radius=1.0, subdivisions=30), r"icosphere: .* more than the 2,000,000"),
        ("rectangle", dict(width=1.0, height=1.0, edge=1e-6), r"more than the 2,000,000 limit"),
        ("cylinder", dict(radius=1.0, height=1.0, edge=1e-6), r"more than the 2,000,000 limit"),
        ("triangle", dict(size=1.0, edge=1e-6), r"more than the 2,000,000 limit"),
    ],
)
def test_make_primitive_rejects(shape, params, pattern):
    with pytest.raises(ValueError, match=pattern):
        make_primitive(shape, **params)


def test_face_cap_is_the_limit():
    # The largest triangle under the cap builds; one more row does not.
    n = math.isqrt(MAX_FACES)
    V, F = triangle(1.0, 1.0 / n)
    assert len(F) == n * n <= MAX_FACES
    with pytest.raises(ValueError, match="limit"):
        triangle(1.0, 1.0 / (n + 1))


def test_make_primitive_matches_builders():
    assert make_primitive("disc", radius=1.0, edge=0.2)[0].tobytes() == disc(1.0, 0.2)[0].tobytes()
    assert set(PRIMITIVES) == {"icosphere", "disc", "rectangle", "cylinder", "triangle"}


# --------------------------------------------------------------------------------------------------
# check_mesh
# --------------------------------------------------------------------------------------------------


def small_mesh():
    """A valid 16-face triangle to corrupt."""
    V, F = triangle(1.0, 0.25)
    check_mesh(V, F)
    return V.copy(), F.copy()


def raises(V, F, pattern):
    with pytest.raises(MeshError, match=pattern) as info:
        check_mesh(V, F)
    return str(info.value)


def test_check_nonfinite_vertex_names_first():
    V, F = small_mesh()
    V[7, 1] = np.nan
    V[3, 2] = np.inf
    raises(V, F, r"^vertex 3 has a non-finite coordinate")


def test_check_index_out_of_range():
    V, F = small_mesh()
    F[9, 2] = len(V)
    F[12, 0] = -1
    raises(V, F, rf"^face 9 .*out of range \(valid indices are 0\.\.{len(V) - 1}\)")


def test_check_repeated_vertex():
    V, F = small_mesh()
    F[5, 2] = F[5, 0]
    raises(V, F, r"^degenerate face 5 .*repeats a vertex")


def test_check_zero_and_tiny_area():
    V, F = small_mesh()
    f = 6
    a, b, c = F[f]
    # Make face 6 a sliver: drag its third vertex onto the line through the other two.
    V[c] = V[a] + 0.5 * (V[b] - V[a]) + np.array([0.0, 0.0, 1e-12])
    msg = raises(V, F, r"^degenerate face \d+ .*near zero")
    first = int(re.search(r"face (\d+)", msg).group(1))
    areas = face_areas(V, F)
    assert areas[first] <= 1e-10 * areas.mean()
    assert np.all(areas[:first] > 1e-10 * areas.mean())
    # Exactly zero area (three collinear points) too.
    V2 = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], dtype=float)
    raises(V2, np.array([[0, 1, 3], [1, 2, 3], [0, 2, 1]]), r"^degenerate face 2 ")


def test_check_duplicate_faces():
    V, F = small_mesh()
    F = np.vstack([F, F[[11]][:, ::-1], F[[4]]])  # face 16 repeats 11 (flipped), 17 repeats 4
    raises(V, F, r"^duplicate faces 11 and 16")


def test_check_unreferenced_vertex():
    V, F = small_mesh()
    V = np.vstack([V, [[5.0, 5.0, 0.0], [6.0, 5.0, 0.0]]])
    raises(V, F, rf"^vertex {len(V) - 2} is not used by any face")


def test_check_nonmanifold_edge():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1]], dtype=float)
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    raises(V, F, r"non-manifold edge \(0, 1\) is shared by 3 faces")


def test_check_inconsistent_orientation():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 1, 3]])
    raises(V, F, r"inconsistent orientation: faces 0 and 1 .*edge \(0, 1\)")


def test_check_nonmanifold_vertex_open_bowtie():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 3, 4]])
    raises(V, F, r"^non-manifold vertex 0: its faces form 2 separate fans")


def test_check_nonmanifold_vertex_closed_fans():
    # An icosahedron and a box sharing only vertex 0: every edge is manifold, each fan is closed.
    Va, Fa = icosphere(1.0, frequency=1)
    t = trimesh.creation.box()  # outward, closed, 8 vertices
    Vb = np.asarray(t.vertices) + Va[0] - t.vertices[0]
    V = np.vstack([Va, np.delete(Vb, 0, axis=0)])
    remap = np.concatenate([[0], np.arange(len(Va), len(Va) + 7)])
    F = np.vstack([Fa, remap[np.asarray(t.faces)]])
    assert euler(V, F) == 3  # two spheres glued at a point
    raises(V, F, r"^non-manifold vertex 0: its faces form 2 separate fans")


@pytest.mark.parametrize(
    "V, F, pattern",
    [
        (np.zeros((3, 2)), np.array([[0, 1, 2]]), r"vertices must have shape \(n, 3\)"),
        (np.eye(3), np.array([0, 1, 2]), r"faces must have shape \(m, 3\)"),
        (np.eye(3), np.array([[0.0, 1.0, 2.0]]), r"face indices must be integers"),
        (np.eye(3), np.zeros((0, 3), dtype=np.int64), r"mesh has no faces"),
    ],
)
def test_check_bad_arrays(V, F, pattern):
    raises(V, F, pattern)


# --------------------------------------------------------------------------------------------------
# load_mesh
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("ext", ["ply", "obj"])
def test_load_roundtrip(tmp_path, ext):
    V, F = icosphere(1.0, frequency=3)
    path = tmp_path / f"sphere.{ext}"
    trimesh.Trimesh(V, F, process=False).export(path)
    V2, F2 = load_mesh(path)
    assert V2.dtype == np.float64 and F2.dtype == np.int64
    assert np.array_equal(F2, F)
    assert np.allclose(V2, V, atol=1e-6)


def test_load_rejects_bad_mesh_naming_path_and_vertex(tmp_path):
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 3, 4]])
    path = tmp_path / "bowtie.ply"
    trimesh.Trimesh(V, F, process=False).export(path)
    with pytest.raises(MeshError, match=r"bowtie\.ply: non-manifold vertex 0"):
        load_mesh(path)


def test_load_rejects_duplicate_faces_in_obj(tmp_path):
    path = tmp_path / "dup.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\nf 3 1 2\n")
    with pytest.raises(MeshError, match=r"dup\.obj: duplicate faces 0 and 2"):
        load_mesh(path)


def test_load_rejects_empty_and_garbage(tmp_path):
    empty = tmp_path / "points.obj"
    empty.write_text("v 0 0 0\nv 1 0 0\n")
    with pytest.raises(MeshError, match="no triangle mesh"):
        load_mesh(empty)
    garbage = tmp_path / "garbage.ply"
    garbage.write_text("hello\n")
    with pytest.raises(MeshError, match=r"garbage\.ply: cannot read mesh"):
        load_mesh(garbage)
    with pytest.raises(FileNotFoundError):
        load_mesh(tmp_path / "missing.ply")


@pytest.mark.parametrize("edge", [0.013, 0.07, 0.2, 0.33, 0.5])
@pytest.mark.parametrize("shape, sizes", [
    ("icosphere", {"radius": 1.0}), ("disc", {"radius": 0.7}), ("rectangle", {"width": 1.3, "height": 0.6}),
    ("rectangle", {"width": 0.6, "height": 1.1}), ("cylinder", {"radius": 0.4, "height": 1.5}),
    ("triangle", {"size": 0.9}),
])
def test_mesh_size_is_the_built_meshs_counts(shape, sizes, edge):
    extents = [2 * v if k == "radius" else v for k, v in sizes.items()]
    assert edge <= min(extents), "a case the builders refuse: not a size to count"
    V, F = make_primitive(shape, edge=edge, **sizes)
    assert mesh_size(shape, edge, **sizes) == (len(V), len(F))
