"""Ties (growcli/mechanics/ties.py): a vertex held at an offset from another inside the solve."""

from __future__ import annotations

import numpy as np
import pytest

from fd import fd_gradient
from growcli.mechanics.objective import Material, Objective
from growcli.mechanics.solver import SolverOptions, solve
from growcli.mechanics.ties import Tied, tie_energy, tie_laplacian
from growcli.mesh import build_topology, edge_lengths
from growcli.primitives import disc
from growcli.surface import Surface
from growcli.fields import attach_field


def two_sheets():
    """A disc (the stem) and a small strip beside it (the blade), two components of one mesh; the
    strip's first row tied to the disc's nearest vertices."""
    Vd, Fd = disc(0.5, 0.1)
    x = np.linspace(0.0, 0.3, 4)
    y = np.linspace(-0.1, 0.1, 3)
    X, Y = np.meshgrid(x, y, indexing="ij")
    Vs = np.stack([X.ravel() + 0.1, Y.ravel(), np.full(X.size, 0.05)], axis=1)
    Fs = []
    for i in range(3):
        for j in range(2):
            a, b, c, d = i * 3 + j, i * 3 + j + 1, (i + 1) * 3 + j, (i + 1) * 3 + j + 1
            Fs += [(a, c, b), (b, c, d)]
    n0 = len(Vd)
    V = np.vstack([Vd, Vs])
    F = np.vstack([Fd, np.array(Fs) + n0])
    base = n0 + np.arange(3)
    near = np.argmin(np.linalg.norm(Vd[None, :, :] - Vs[None, :3, :].transpose(1, 0, 2), axis=2), axis=1)
    return V, F, np.stack([base, near], axis=1), n0


def test_tie_gradient_matches_finite_differences_and_its_hessian():
    rng = np.random.default_rng(3)
    V = rng.normal(size=(7, 3))
    pairs = np.array([[0, 3], [1, 3], [5, 2], [6, 4]])
    d = rng.normal(size=(4, 3)) * 0.1
    k = 2.5

    def f(X):
        return tie_energy(X, pairs, d, k)[0]

    G = tie_energy(V, pairs, d, k, np.zeros_like(V))[1]
    np.testing.assert_allclose(G, fd_gradient(f, V, 1e-6), rtol=1e-7, atol=1e-8)
    assert np.allclose(G.sum(axis=0), 0.0)  # internal: the forces sum to zero
    # quadratic: the gradient is the Laplacian per axis applied to V, less a constant
    L = tie_laplacian(pairs, k, len(V)).toarray()
    dV = rng.normal(size=V.shape)
    G2 = tie_energy(V + dV, pairs, d, k, np.zeros_like(V))[1]
    np.testing.assert_allclose(G2 - G, L @ dV, atol=1e-12)
    assert f(V + d[0] * 0) >= 0 and tie_energy(V, pairs, V[pairs[:, 0]] - V[pairs[:, 1]], k)[0] == 0.0


def test_objective_gradient_with_ties():
    V, F, pairs, _ = two_sheets()
    rng = np.random.default_rng(1)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    tied = Tied.at(V, pairs, 10.0)
    obj = Objective(topo, rest, np.zeros(len(V)), Material(thickness=0.05), tied=tied)
    assert "ties" in obj.terms(V)
    X = V + rng.normal(size=V.shape) * 0.01
    E, G = obj(X)
    np.testing.assert_allclose(G, fd_gradient(lambda Y: obj(Y)[0], X, 1e-6), rtol=1e-5, atol=1e-7)
    assert obj.sums_to_zero


@pytest.mark.parametrize("method", ["lbfgs", "lbfgs_newton"])
def test_a_tied_strip_follows_its_stem_in_the_solve(method):
    """The disc's rim is pinned and moved up by 0.1, so the disc rises; the strip, held only by its
    ties, must come along: its base row keeps its offsets to the disc vertices it is tied to and the
    strip stays unstrained."""
    V, F, pairs, n0 = two_sheets()
    surf = Surface.from_mesh(V, F)
    topo = surf.topo
    rim = np.zeros(len(V), dtype=bool)
    r = np.linalg.norm(V[:n0, :2], axis=1)
    rim[:n0] = r > 0.45
    surf.fields[attach_field("pin")] = rim
    start = V.copy()
    start[rim, 2] += 0.1  # the pinned rim moved: the disc must follow, and the strip with it
    offset = V[pairs[:, 0]] - V[pairs[:, 1]]
    tied = Tied(pairs, offset, 100.0 * 0.05)
    mat = Material(thickness=0.05)
    obj = Objective(topo, surf.rest_len, surf.rest_H, mat, attachments=surf.attachments(), tied=tied)
    out, rep = solve(obj, start, SolverOptions(method=method, max_iterations=4000, force_tol=1e-7), None, False)
    assert rep.stop not in ("max_iterations", "stalled"), rep.stop
    got = out[pairs[:, 0]] - out[pairs[:, 1]]
    np.testing.assert_allclose(got, offset, atol=1e-4)
    np.testing.assert_allclose(out[pairs[:, 0], 2] - V[pairs[:, 0], 2], 0.1, atol=1e-4)  # carried up
    # and unstrained (the strip may turn about its base row, a rigid motion the ties leave free)
    strip = (topo.E >= n0).all(axis=1)
    np.testing.assert_allclose(edge_lengths(out, topo.E[strip]), surf.rest_len[strip], rtol=1e-4)


def test_a_thickness_field_scales_membrane_by_t_and_bending_by_t_cubed():
    """A part thinner than the material (a leaf blade, field ``thickness``): its membrane energy
    scales by the thickness ratio, its bending energy by its cube."""
    from growcli.fields import THICKNESS
    from growcli.simulate import EngineConfig, build_objective

    V, F = disc(0.5, 0.1)
    surf = Surface.from_mesh(V, F)
    rng = np.random.default_rng(0)
    X = V + rng.normal(size=V.shape) * 0.01
    cfg = EngineConfig(material=Material(thickness=0.02))
    e0 = build_objective(surf, cfg).terms(X)
    surf.fields[THICKNESS] = np.full(len(V), 0.25)
    e1 = build_objective(surf, cfg).terms(X)
    assert np.isclose(e1["membrane"], 0.25 * e0["membrane"], rtol=1e-12)
    assert np.isclose(e1["bending"], 0.25**3 * e0["bending"], rtol=1e-12)
    # the same as a material that thin
    e2 = build_objective(surf.with_(fields={}), EngineConfig(material=Material(thickness=0.005))).terms(X)
    assert np.isclose(e1["membrane"], e2["membrane"], rtol=1e-9) and np.isclose(e1["bending"], e2["bending"], rtol=1e-9)
