"""The ``shell`` bending energy (growcli/mechanics/shell.py): its gradient against finite
differences, and its energy on imposed shapes against the continuum plate."""

import numpy as np
import pytest

from growcli.mechanics import shell
from growcli.mechanics.objective import Material, Objective
from growcli.mesh import build_topology, edge_lengths, rest_triangle_areas
from test_energies import fd_check, irregular_disc, irregular_sphere

NU, YOUNG, T, R = 0.3, 1.0, 0.01, 2.0
D = YOUNG * T**3 / (12 * (1 - NU**2))


@pytest.mark.parametrize("mesh", [irregular_sphere, irregular_disc])
def test_shell_gradient(mesh):
    V, F, rng = mesh()
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E) * (1 + 0.1 * rng.random(len(topo.E)))
    rest_b = shell.second_form(V, topo) + 0.3 * rng.standard_normal((len(F), 3))
    P = shell.prepare(topo, rest, rest_b, YOUNG, NU, 0.1, stiffness=1 + rng.random(len(V)))
    assert shell.energy(V, P)[0] > 0
    assert fd_check(lambda X: shell.energy(X, P), V, rng) < 1e-6


def grid(N: int, jitter: float = 0.0, seed: int = 0):
    """The unit square as an N x N grid of squares cut by one diagonal each; interior vertices
    moved by up to ``jitter`` of a spacing."""
    x = np.linspace(-0.5, 0.5, N + 1)
    P = np.stack(np.meshgrid(x, x, indexing="ij"), axis=-1).reshape(-1, 2)
    inner = (np.abs(P) < 0.5 - 1e-9).all(axis=1)
    P[inner] += jitter / N * np.random.default_rng(seed).uniform(-1, 1, (int(inner.sum()), 2))
    i, j = np.meshgrid(np.arange(N), np.arange(N), indexing="ij")
    a = (i * (N + 1) + j).ravel()
    b, c, d = a + N + 1, a + N + 2, a + 1
    return P, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int64)


def sphere(P):
    r = np.hypot(P[:, 0], P[:, 1])
    s = np.where(r > 0, R * np.sin(r / R) / np.maximum(r, 1e-300), 1.0)
    return np.c_[P * s[:, None], R * np.cos(r / R) - R]


def cylinder(P, degrees):
    a = np.radians(degrees)
    d, o = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    u, v = P @ d, P @ o
    return np.c_[(R * np.sin(u / R))[:, None] * d + v[:, None] * o, R * np.cos(u / R) - R]


def energy_ratios(V, F, density, interior_only):
    """Energy of the shell at rest flat, bent to ``V`` (rest lengths the bent ones: pure bending),
    over the continuum ``density`` times the area (of the faces off the boundary, or all)."""
    topo = build_topology(F, len(V))
    L = edge_lengths(V, topo.E)
    P = shell.prepare(topo, L, np.zeros((len(F), 3)), YOUNG, NU, T)
    q = shell.second_form(V, topo)
    e = 0.5 * np.einsum("ti,tij,tj->t", q, P.K, q)
    area = rest_triangle_areas(L, topo.FE)
    keep = ~topo.boundary_edges[topo.FE].any(axis=1) if interior_only else np.ones(len(F), bool)
    if not interior_only:
        assert shell.energy(V, P)[0] == pytest.approx(e.sum(), rel=1e-12)
    return e[keep].sum() / (density * area[keep].sum())


def test_shell_is_exact_on_a_regular_grid_away_from_the_boundary():
    """A 40x40 grid with diagonals, ν = 0.3: the sphere costs D(1+ν)κ², every cylinder Dκ²/2."""
    P, F = grid(40)
    assert energy_ratios(sphere(P), F, D * (1 + NU) / R**2, True) == pytest.approx(1.0, abs=3e-3)
    for deg in (0, 15, 30, 45, 60, 90):
        assert energy_ratios(cylinder(P, deg), F, 0.5 * D / R**2, True) == pytest.approx(1.0, abs=1e-3), deg


def test_shell_energy_on_jittered_and_whole_grids():
    """Jitter costs a few percent, in every direction alike; the boundary faces (their edge's normal
    is the face's own) are a layer one face wide that refinement thins out."""
    P, F = grid(40, jitter=0.1)
    ratios = [energy_ratios(cylinder(P, deg), F, 0.5 * D / R**2, True) for deg in (0, 30, 45, 60, 90)]
    assert 1.0 < min(ratios) and max(ratios) < 1.05, ratios
    assert max(ratios) - min(ratios) < 0.02, ratios
    errs = []
    for n in (10, 20, 40):
        P, F = grid(n)
        errs.append(abs(1 - energy_ratios(cylinder(P, 30), F, 0.5 * D / R**2, False)))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 0.03, errs


def test_shell_in_the_objective_takes_the_rigid_multiplier_and_the_isotropic_rest_form():
    P, F = grid(6)
    V = sphere(P)
    topo = build_topology(F, len(V))
    L = edge_lengths(V, topo.E)
    mat = Material(young=YOUNG, poisson=NU, thickness=T, bending="shell")
    flat = Objective(topo, L, np.zeros(len(V)), mat)
    stiff = Objective(topo, L, np.zeros(len(V)), mat, vertex_stiffness=np.full(len(V), 3.0))
    assert stiff.terms(V)["bending"] == pytest.approx(3 * flat.terms(V)["bending"], rel=1e-12)
    # rest_H = 1/R everywhere is b̄ = ā / R, which a sphere's interior faces match
    curved = Objective(topo, L, np.full(len(V), 1.0 / R), mat)
    np.testing.assert_allclose(curved.bending.rest_b, L[topo.FE] ** 2 / R, rtol=1e-14)
    inner = ~topo.boundary_edges[topo.FE].any(axis=1)
    np.testing.assert_allclose(shell.second_form(V, topo)[inner], curved.bending.rest_b[inner], rtol=0.01)


def folded_strip(theta: float) -> tuple[np.ndarray, np.ndarray]:
    """A strip of four triangles, its two halves turned by ``theta`` about the middle line y = 0
    (a crease; ``theta = π`` lays one half flat on the other)."""
    x = np.array([0.0, 1.0, 2.0])
    flat = [(xi, 0.0) for xi in x] + [(xi, 1.0) for xi in x]
    V = np.array([[px, py, 0.0] for px, py in flat] + [[xi, np.cos(np.pi - theta), np.sin(np.pi - theta)]
                                                        for xi in x])
    F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4], [0, 7, 1], [0, 6, 7], [1, 8, 2], [1, 7, 8]])
    return V, F


def test_a_crease_costs_more_the_sharper_it_is_without_bound():
    """The mid-edge normal's in-plane component is tan(θ/2) (growcli/mechanics/shell.py), so a
    fold towards 180° costs ever more energy and its gradient stays finite and exact: with the
    normalised mean (sin(θ/2)) the cost saturated (2x from 90° to 179°) and a compressed crotch
    folded a triangle pair flat onto itself, where the normal is undefined and the line search stalled."""
    energies = []
    for deg in (90, 150, 170, 179):
        V, F = folded_strip(np.radians(deg))
        topo = build_topology(F, len(V))
        P = shell.prepare(topo, edge_lengths(V, topo.E), np.zeros((len(F), 3)), YOUNG, NU, 0.1)
        energies.append(shell.energy(V, P)[0])
        if deg == 170:
            assert fd_check(lambda X: shell.energy(X, P), V, np.random.default_rng(0)) < 1e-6
    assert all(b > a for a, b in zip(energies, energies[1:])), energies
    # tan(89.5°)² / tan(45°)² ≈ 1.3e4 (sin's ratio is 2)
    assert energies[-1] > 1e3 * energies[0], energies
