"""The exact Hessians of growcli/mechanics/hessian.py against central differences of the
gradients they differentiate, on irregular meshes with curvature, compression and a boundary."""

import numpy as np
import pytest

from growcli.mechanics import hessian, membrane, shell
from growcli.mesh import build_topology, edge_lengths
from test_energies import irregular_disc, irregular_sphere


def fd_hessian_error(grad, H, V, rng, h=1e-6, trials=4):
    """Largest relative error of ``H v`` against the central difference of ``grad`` along random
    ``v``, relative to the largest entry of the difference."""
    worst = 0.0
    for _ in range(trials):
        D = rng.standard_normal(V.shape)
        fd = ((grad(V + h * D) - grad(V - h * D)) / (2 * h)).ravel()
        an = H @ D.ravel()
        worst = max(worst, float(np.abs(fd - an).max() / np.abs(fd).max()))
    return worst


def _setup(mesh):
    V, F, rng = mesh()
    topo = build_topology(F, len(V))
    # rest lengths 10 % longer on average: compressed edges, where the Hessian is indefinite
    rest = edge_lengths(V, topo.E) * (1 + 0.2 * rng.random(len(topo.E)))
    return V, topo, rest, rng


@pytest.mark.parametrize("mesh", [irregular_sphere, irregular_disc])
def test_membrane_hessian_matches_fd(mesh):
    V, topo, rest, rng = _setup(mesh)
    P = membrane.prepare(topo.F, topo.FE, rest, 1.0, 0.3, 0.1, 1 + rng.random(len(topo.F)))
    H = hessian.membrane_hessian(V, P, hessian.pattern(topo))
    assert abs(H - H.T).max() <= 1e-12 * abs(H).max()
    assert fd_hessian_error(lambda X: membrane.energy(X, P)[1], H, V, rng) < 1e-6
    assert np.linalg.eigvalsh(H.toarray()).min() < 0  # compressed: the softening is kept


@pytest.mark.parametrize("mesh", [irregular_sphere, irregular_disc])
def test_shell_hessian_matches_fd(mesh):
    V, topo, rest, rng = _setup(mesh)
    rest_b = shell.second_form(V, topo) + 0.3 * rng.standard_normal((len(topo.F), 3))
    P = shell.prepare(topo, rest, rest_b, 1.0, 0.3, 0.1, stiffness=1 + rng.random(len(V)))
    H = hessian.shell_hessian(V, P, hessian.pattern(topo))
    assert abs(H - H.T).max() <= 1e-10 * abs(H).max()
    assert fd_hessian_error(lambda X: shell.energy(X, P)[1], H, V, rng) < 1e-6


def test_elastic_hessian_is_the_sum():
    V, topo, rest, rng = _setup(irregular_disc)
    Pm = membrane.prepare(topo.F, topo.FE, rest, 1.0, 0.3, 0.1)
    Pb = shell.prepare(topo, rest, shell.second_form(V, topo), 1.0, 0.3, 0.1)
    pat = hessian.pattern(topo)
    H = hessian.elastic_hessian(V, Pm, Pb, pat)
    ref = hessian.membrane_hessian(V, Pm, pat) + hessian.shell_hessian(V, Pb, pat)
    assert abs(H - ref).max() <= 1e-12 * abs(ref).max()


def test_lumped_hessian_dominates_and_keeps_the_edge_pattern():
    V, topo, rest, rng = _setup(irregular_disc)
    Pm = membrane.prepare(topo.F, topo.FE, rest, 1.0, 0.3, 0.1)
    Pb = shell.prepare(topo, rest, shell.second_form(V, topo), 1.0, 0.3, 0.1)
    pat = hessian.pattern(topo)
    H = hessian.elastic_hessian(V, Pm, Pb, pat).toarray()
    L = hessian.elastic_hessian(V, Pm, Pb, pat, lump=True)
    assert np.linalg.eigvalsh(L.toarray() - H).min() >= -1e-12 * np.abs(H).max()
    i, j = np.nonzero(L.toarray())
    pairs = set(zip((i // 3).tolist(), (j // 3).tolist()))
    edges = set(map(tuple, topo.E.tolist())) | {(b, a) for a, b in topo.E.tolist()}
    assert pairs <= edges | {(v, v) for v in range(len(V))}
    assert len(hessian.elastic_hessian(V, Pm, Pb, pat).nonzero()[0]) > len(i)  # far blocks existed
