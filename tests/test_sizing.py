"""Adaptive remeshing: the sizing field (curvature, growth rate, bounds, grading) and remeshing to it."""

from __future__ import annotations

import numpy as np
import pytest

from growcli.remeshing import sizing
from growcli.mesh import build_topology, edge_lengths
from growcli.primitives import cylinder, disc
from growcli.remeshing.remesh import remesh


def test_curvature_of_a_cylinder_is_one_over_its_radius():
    for r in (0.5, 2.0):
        V, F = cylinder(r, 2.0, 0.08 * r)
        topo = build_topology(F, len(V))
        k = sizing.vertex_curvature(V, topo)
        inner = ~topo.boundary_vertices
        # the largest normal curvature at a vertex of a cylinder is 1/r (across the axis)
        assert np.median(k[inner]) == pytest.approx(1.0 / r, rel=0.15)


def test_a_flat_mesh_has_no_curvature():
    V, F = disc(1.0, 0.1)
    assert np.abs(sizing.vertex_curvature(V, build_topology(F, len(V)))).max() < 1e-9


def test_growth_rate_is_the_largest_principal_rate():
    logM = np.zeros((3, 3, 3))
    logM[1] = np.diag([0.2, -0.5, 0.0])
    logM[2] = np.diag([0.3, 0.1, 0.0])
    np.testing.assert_allclose(sizing.growth_rate(logM), [0.0, 0.5, 0.3])


def test_grading_limits_the_ratio_across_every_edge_and_only_lowers():
    n = 12
    E = np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)  # a path
    h = np.full(n, 1.0)
    h[0] = 0.01
    g = sizing.grade(h, E, 2.0)
    np.testing.assert_allclose(g, np.minimum(1.0, 0.01 * 2.0 ** np.arange(n)))
    assert (g <= h).all()
    assert (g[E].max(axis=1) / g[E].min(axis=1) <= 2.0 + 1e-12).all()
    np.testing.assert_array_equal(sizing.grade(g, E, 2.0), g)  # already graded: unchanged


def test_sizing_field_bounds_curvature_and_growth_terms():
    E = np.zeros((0, 2), dtype=np.int64)
    kw = dict(edge=0.1, min_edge=0.02, turning=0.25, grading=1.5)
    h = sizing.sizing_field(np.array([0.0, 1.0, 5.0, 1e3]), None, E, **kw)
    np.testing.assert_allclose(h, [0.1, 0.1, 0.05, 0.02])  # turning / κ within the bounds
    rate = np.array([0.0, 0.05, 0.1, 1.0])
    h = sizing.sizing_field(np.zeros(4), rate, E, growth_rate=0.1, **kw)
    np.testing.assert_allclose(h, [0.1, 0.1 * 0.2**0.5, 0.02, 0.02])  # geometric from edge to min_edge
    with pytest.raises(ValueError):
        sizing.sizing_field(np.zeros(4), None, E, edge=0.1, min_edge=0.2, turning=0.25, grading=1.5)


def test_remesh_to_a_per_vertex_target_puts_vertices_where_it_is_small():
    V, F = disc(1.0, 0.1)
    rest = edge_lengths(V, build_topology(F, len(V)).E)
    target = sizing.grade(np.where(V[:, 0] > 0.0, 0.04, 0.1), build_topology(F, len(V)).E, 1.5)
    r = remesh(V, F, rest, np.zeros(len(V)), target, max_passes=30)
    right = (r.V[:, 0] > 0.1).sum()
    left = (r.V[:, 0] < -0.1).sum()
    assert right > 3.5 * left  # (0.1 / 0.04)² = 6.25 in the limit, less near the interface
    # the rest state of a flat relaxed sheet survives exactly: every edge is still at rest
    np.testing.assert_allclose(r.rest_len, edge_lengths(r.V, build_topology(r.F, len(r.V)).E), rtol=1e-9)
    assert r.stats["min_angle_deg"] > 20.0


def test_a_uniform_per_vertex_target_is_the_scalar_target():
    V, F = disc(1.0, 0.1)
    rest = edge_lengths(V, build_topology(F, len(V)).E)
    a = remesh(V, F, rest, np.zeros(len(V)), 0.06)
    b = remesh(V, F, rest, np.zeros(len(V)), np.full(len(V), 0.06))
    np.testing.assert_array_equal(a.F, b.F)
    np.testing.assert_array_equal(a.V, b.V)
    np.testing.assert_array_equal(a.rest_len, b.rest_len)


def test_coarsening_keeps_a_flat_rest_state_at_rest():
    V, F = disc(1.0, 0.04)
    rest = edge_lengths(V, build_topology(F, len(V)).E)
    r = remesh(V, F, rest, np.zeros(len(V)), 0.12, max_passes=30)
    assert len(r.V) < len(V) / 3
    np.testing.assert_allclose(r.rest_len, edge_lengths(r.V, build_topology(r.F, len(r.V)).E), rtol=1e-9)



def _wavy_rim(P):
    """Height of a disc whose rim (r > 0.8) ruffles in 12 waves of amplitude 0.08 over a flat interior."""
    r = np.hypot(P[:, 0], P[:, 1])
    return 0.08 * np.clip((r - 0.8) / 0.2, 0.0, None) ** 2 * np.sin(12 * np.arctan2(P[:, 1], P[:, 0]))


def _shape_error(V, F):
    """Largest vertical distance from the wavy surface of the faces' centroids and edge midpoints."""
    P = np.concatenate([V[F].mean(axis=1)] + [0.5 * (V[F[:, i]] + V[F[:, (i + 1) % 3]]) for i in range(3)])
    return np.abs(P[:, 2] - _wavy_rim(P)).max()


def test_adaptive_coarsening_keeps_the_waves_with_a_third_of_the_vertices():
    """Detail costs vertices only where it shows: a fine mesh of a wavy rim over a flat interior,
    remeshed to the sizing field, keeps the shape within 5 % of the waves' amplitude with >= 3x fewer
    vertices; a uniform mesh of about as many vertices misses it by more."""
    from growcli.rim import rim_waves

    V, F = disc(1.0, 0.025)
    V[:, 2] = _wavy_rim(V)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    h = sizing.sizing_field(sizing.vertex_curvature(V, topo), None, topo.E, edge=0.2, min_edge=0.04,
                            turning=np.radians(15.0), grading=1.5)
    a = remesh(V, F, rest, np.zeros(len(V)), h, max_passes=40)
    assert len(a.V) * 3 <= len(V)
    assert rim_waves(a.V, a.F)[0] == 12
    assert _shape_error(a.V, a.F) <= 0.05 * 0.08
    u = remesh(V, F, rest, np.zeros(len(V)), 0.025 * 1.3 * np.sqrt(len(V) / len(a.V)), max_passes=40)
    assert len(u.V) <= 1.2 * len(a.V)
    assert _shape_error(u.V, u.F) > 1.5 * _shape_error(a.V, a.F)


def test_remesh_surface_refines_where_the_rest_state_grows():
    """The step's growth rate reaches the sizing field: a flat disc growing only within 0.2 of its rim
    is meshed at min_edge there and coarsened to edge inside."""
    from growcli.simulate import Adaptive, RemeshOptions, remesh_surface
    from growcli.surface import Surface

    V, F = disc(1.0, 0.06)
    surf = Surface.from_mesh(V, F)
    r = np.hypot(V[:, 0], V[:, 1])
    logM = np.zeros((len(V), 3, 3))
    logM[r > 0.8] = np.log(1.25) * np.diag([1.0, 1.0, 0.0])
    opts = RemeshOptions(target=0.18, adaptive=Adaptive(min_edge=0.06, growth_rate=0.2))
    out, stats = remesh_surface(surf, opts, logM=logM)
    topo = build_topology(out.F, len(out.V))
    L = edge_lengths(out.V, topo.E)
    rm = np.hypot(out.V[:, 0], out.V[:, 1])[topo.E].min(axis=1)
    # within the accepted band [collapse_ratio, split_ratio] x target of each: 0.06 at the rim, 0.18 inside
    assert np.median(L[rm > 0.85]) < 0.08 and np.median(L[rm < 0.4]) > 1.5 * np.median(L[rm > 0.85])
    assert stats["collapses"] > 0
    uniform, _ = remesh_surface(surf, RemeshOptions(target=0.18), logM=logM)
    assert len(uniform.V) < len(out.V) < len(V)
    with pytest.raises(ValueError):
        RemeshOptions(target=0.05, adaptive=Adaptive(min_edge=0.06))


def test_rest_curvature_reads_the_rest_form_as_the_shell_does():
    """The largest principal rest curvature from b̄ on the rest metric: an isotropic b̄ = H̄ ā gives
    |H̄|, a cylinder's b̄ (curved across one direction only) and a saddle's (H̄ = 0) give their k."""
    from growcli.mechanics.membrane import rest_layout
    from growcli.mechanics.shell import form_values, isotropic_rest_b

    V, F = disc(1.0, 0.1)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    inner = ~topo.boundary_vertices
    H = np.full(len(V), -0.7)
    np.testing.assert_allclose(sizing.rest_curvature(topo, rest, isotropic_rest_b(topo, rest, H)), 0.7, rtol=1e-9)
    P = rest_layout(rest[topo.FE])[0]
    # every face's layout is rotated, so the forms are built per face in its own frame, then read back
    e = V[F[:, 1], :2] - V[F[:, 0], :2]
    c, s = e[:, 0] / np.hypot(*e.T), e[:, 1] / np.hypot(*e.T)
    R = np.stack([np.stack([c, -s], 1), np.stack([s, c], 1)], 1)  # layout -> world (x along corner 0 -> 1)
    for k, diag in ((2.0, [2.0, 0.0]), (3.0, [3.0, -3.0])):
        Bw = np.diag(diag)
        B = np.einsum("tba,bc,tcd->tad", R, Bw, R)  # Rᵀ Bw R: the world form in each layout
        kap = sizing.rest_curvature(topo, rest, form_values(P, B))
        np.testing.assert_allclose(kap[inner], k, rtol=1e-9)
    # what the sizing read before: rest_H, which the saddle (and a bend along one direction) leaves at 0 / k/2


def test_flatness_is_one_where_flat_and_zero_once_the_curvature_term_refines():
    f = sizing.flatness(np.array([0.0, 1.0, 2.0, 50.0]), edge=0.1, turning=0.2)
    np.testing.assert_allclose(f, [1.0, 0.5, 0.0, 0.0])
    E = np.zeros((0, 2), dtype=np.int64)
    kw = dict(edge=0.1, min_edge=0.02, turning=0.2, grading=1.5, growth_rate=0.1)
    rate = np.full(4, 1.0)
    # growing fast everywhere: min_edge where flat, halfway (geometrically) at half flat, the
    # curvature's own turning / κ once curved
    h = sizing.sizing_field(np.array([0.0, 1.0, 2.0, 5.0]), rate, E, flat=f[[0, 1, 2, 2]], **kw)
    np.testing.assert_allclose(h, [0.02, 0.1 * 0.2**0.5, 0.1, 0.04])


def test_a_buckled_growing_band_coarsens_and_a_flat_one_refines():
    """remesh_surface with `until_buckled`: a rim band growing fast is meshed at min_edge while it is
    flat; once it has waves, at what their curvature needs (coarser), and without `until_buckled`
    the same waves stay at min_edge for as long as the band grows."""
    from growcli.simulate import Adaptive, RemeshOptions, remesh_surface
    from growcli.surface import Surface

    V, F = disc(1.0, 0.04)
    r = np.hypot(V[:, 0], V[:, 1])
    logM = np.zeros((len(V), 3, 3))
    logM[r > 0.75] = np.log(1.25) * np.diag([1.0, 1.0, 0.0])
    wavy = V.copy()
    wavy[:, 2] = 0.25 * _wavy_rim(V)  # 12 waves: curvature up to ~3 at the rim, 0 inside r = 0.8
    ad = dict(min_edge=0.04, growth_rate=0.2, turning=np.radians(15.0))

    def rim_edge(V0, until_buckled):
        surf = Surface.from_mesh(V0, F)
        opts = RemeshOptions(target=0.16, adaptive=Adaptive(until_buckled=until_buckled, **ad))
        out, _ = remesh_surface(surf, opts, logM=logM)
        topo = build_topology(out.F, len(out.V))
        rm = np.hypot(out.V[:, 0], out.V[:, 1])[topo.E].min(axis=1)
        return np.median(edge_lengths(out.V, topo.E)[rm > 0.85]), len(out.V)

    flat_on, n_flat = rim_edge(V, True)
    flat_off, _ = rim_edge(V, False)
    waves_on, n_waves = rim_edge(wavy, True)
    waves_off, n_off = rim_edge(wavy, False)
    assert flat_on < 1.4 * 0.04 and flat_off < 1.4 * 0.04  # flat and growing: refined either way
    assert waves_off < 1.4 * 0.04  # the old growth term: still at min_edge
    assert waves_on > 1.3 * waves_off and n_waves < 0.8 * n_off  # buckled: coarser, fewer vertices
    assert waves_on < 0.16  # still finer than the flat interior: the waves' curvature is resolved
