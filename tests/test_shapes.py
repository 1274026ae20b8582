"""The shape checks of DESIGN §5 and the engine's guarantees (plasticity, determinism)."""

import numpy as np
import pytest

from growcli.streams import Streams
from growcli import growth
from growcli.mechanics.objective import Material
from growcli.mechanics.solver import SolverOptions
from growcli.mesh import edge_lengths, vertex_normals
from growcli.primitives import disc, icosphere
from growcli.simulate import EngineConfig, relax, step
from growcli.surface import Surface


def fit_sphere(V):
    """Least-squares sphere ``(centre, radius)`` through points ``V : (n, 3)``."""
    A = np.c_[2 * V, np.ones(len(V))]
    sol = np.linalg.lstsq(A, (V**2).sum(1), rcond=None)[0]
    c = sol[:3]
    return c, float(np.sqrt(sol[3] + c @ c))


def grow_uniform(surf, rate, steps, cfg, seed=0):
    rng = Streams(seed)
    for i in range(steps):
        logM = growth.uniform_log_tensor(vertex_normals(surf.V, surf.F), rate)
        surf, rep = step(surf, logM, 1.0 / steps, cfg, rng, i)
    return surf, rep


def test_sphere_uniform_growth_scales_radius():
    R = 1.0
    surf = Surface.from_mesh(*icosphere(R, 0.1))
    cfg = EngineConfig(material=Material(thickness=0.01))
    surf, rep = grow_uniform(surf, 1.3, 5, cfg)
    assert rep.solve.stop in ("force", "energy")
    r = np.linalg.norm(surf.V - surf.V.mean(axis=0), axis=1)
    assert abs(r.mean() / (1.3 * R) - 1) < 0.005
    assert r.std() / r.mean() < 0.005


def test_flat_disc_uniform_growth_stays_flat_and_scales():
    R = 1.0
    surf = Surface.from_mesh(*disc(R, 0.1))
    assert np.all(surf.rest_H == 0)
    cfg = EngineConfig(material=Material(thickness=0.01))
    surf, rep = grow_uniform(surf, 1.2, 4, cfg)
    assert np.abs(surf.V[:, 2]).max() < 1e-6 * R
    rim = np.linalg.norm(surf.V[:, :2], axis=1).max()
    assert rim == pytest.approx(1.2 * R, rel=5e-3)


def cap_rest_lengths(V, E, K):
    """Rest lengths of a disc whose metric is a spherical cap of curvature ``K`` (radii kept)."""
    k = np.sqrt(K)
    r = np.linalg.norm(V[:, :2], axis=1)
    phi = np.arctan2(V[:, 1], V[:, 0])
    X = np.stack([np.sin(k * r) / k * np.cos(phi), np.sin(k * r) / k * np.sin(phi), (1 - np.cos(k * r)) / k], 1)
    return edge_lengths(X, E)


@pytest.mark.parametrize("K, ramp", [(1.0, 1), (2.0, 5)])
def test_disc_with_spherical_cap_metric_becomes_a_dome(K, ramp):
    """Klein, Efrati & Sharon 2007. The deep cap is reached as growth would reach it, by raising K
    over a few steps: straight from flat, the sheet can settle in a metastable inverted-rim state."""
    surf = Surface.from_mesh(*disc(1.0, 0.05))
    flat = surf.V.copy()
    surf.V = growth.perturb(surf.V, vertex_normals(surf.V, surf.F), 1e-6, np.random.default_rng(3))
    # straight from flat (ramp 1) on the hinge form: under the shell form the sheet settles there in
    # a wrinkled state (radius 0.72, energy 4.8e-7 against the dome's 4.1e-8) that is a minimum, not
    # a saddle (the dense Hessian's lowest pencil eigenvalue +2.9e-5), so the stability test rightly
    # leaves it: a metastable state of the thin sheet (the hinge, whose effective ν is ≈ −1/3, goes on
    # to the dome from here), so the pin is the physics, not a defect; the ramp reaches the dome under
    # the default form
    form = "hinge" if ramp == 1 else Material().bending
    cfg = EngineConfig(material=Material(thickness=0.005, bending=form), solver=SolverOptions(max_iterations=5000))
    for k in np.linspace(K / ramp, K, ramp):
        surf.rest_len = cap_rest_lengths(flat, surf.topo.E, k)
        surf, rep = relax(surf, cfg)
    assert rep.stop in ("force", "energy")
    _, radius = fit_sphere(surf.V)
    assert abs(radius * np.sqrt(K) - 1) < 0.05
    assert np.ptp(surf.V[:, 2]) > 0.2  # it really left the plane
    L = edge_lengths(surf.V, surf.topo.E)
    assert np.median(np.abs(L / surf.rest_len - 1)) < 0.01  # and took the cap's metric


def test_plasticity_moves_rest_lengths_toward_current():
    L = np.array([1.0, 1.0, 1.0, 1.0])
    rest = np.array([0.5, 0.95, 1.05, 1.6])
    out = growth.plasticity(rest, L, threshold=0.1, rate=0.25)
    # inside the threshold: untouched; outside: (1-k) L̄ + k (1±a) L
    np.testing.assert_allclose(out, [0.75 * 0.5 + 0.25 * 0.9, 0.95, 1.05, 0.75 * 1.6 + 0.25 * 1.1])
    assert growth.plasticity(rest, L, 0.1, 1.0)[0] == pytest.approx(0.9)


def test_plasticity_in_a_step_relaxes_pinned_stretch():
    """A disc pinned at its rim and grown 30% cannot take its rest lengths at the rim; plasticity,
    applied after the solve, pulls exactly those rest lengths toward the current ones."""
    V, F = disc(1.0, 0.15)
    surf = Surface.from_mesh(V, F)
    rim = surf.topo.boundary_vertices
    surf.fields["attach_pin"] = rim.copy()
    logM = growth.uniform_log_tensor(vertex_normals(surf.V, F), 1.3)
    a, k = 0.02, 0.5
    out = {}
    for name, plast in (("elastic", None), ("plastic", (a, k))):
        cfg = EngineConfig(material=Material(thickness=0.01), plasticity=plast)
        out[name], _ = step(surf, logM, 1.0, cfg, Streams(0))
        assert np.array_equal(out[name].V[rim], V[rim])  # pins held exactly
    el, pl = out["elastic"], out["plastic"]
    assert np.array_equal(el.V, pl.V)
    L = edge_lengths(el.V, el.topo.E)
    ratio = el.rest_len / L
    outside = (ratio > 1 + a) | (ratio < 1 - a)
    assert outside.sum() >= np.count_nonzero(surf.topo.boundary_edges)
    expected = np.where(ratio > 1 + a, (1 - k) * el.rest_len + k * (1 + a) * L,
                        np.where(ratio < 1 - a, (1 - k) * el.rest_len + k * (1 - a) * L, el.rest_len))
    np.testing.assert_allclose(pl.rest_len, expected, rtol=1e-14)
    assert np.all(np.abs(pl.rest_len / L - 1)[outside] < np.abs(ratio - 1)[outside])


def test_same_seed_bit_identical_and_seed_matters():
    def run(seed):
        surf = Surface.from_mesh(*disc(1.0, 0.15))
        center = np.exp(-np.linalg.norm(surf.V[:, :2], axis=1) ** 2 / 0.2)
        cfg = EngineConfig(material=Material(thickness=0.01), perturbation=1e-3)
        rng = Streams(seed)
        for i in range(3):
            N = vertex_normals(surf.V, surf.F)
            logM = growth.log_tensor(1.5, 1.5, 0.0, growth.tangent_frames(N), N, weight=center)
            surf, _ = step(surf, logM, 1 / 3, cfg, rng, i)
        return surf.V

    a, b, c = run(1), run(1), run(2)
    assert a.tobytes() == b.tobytes()
    assert a.tobytes() != c.tobytes()


@pytest.mark.parametrize("target, collapse", [(0.06, 0.6), (0.11, 0.8)])
def test_relaxed_dome_remeshed_is_still_relaxed(target, collapse):
    """Splits, flips (refining) and collapses (coarsening) carry the rest state: the remeshed dome's
    energy barely moves against the energy the growth put in, and relaxing it again changes little."""
    from growcli.simulate import RemeshOptions, build_objective, remesh_surface

    surf = Surface.from_mesh(*disc(1.0, 0.08))
    flat = surf.V.copy()
    surf.rest_len = cap_rest_lengths(flat, surf.topo.E, 1.0)
    surf.V = growth.perturb(surf.V, vertex_normals(surf.V, surf.F), 1e-6, np.random.default_rng(3))
    cfg = EngineConfig(material=Material(thickness=0.005), solver=SolverOptions(max_iterations=5000))
    scale = build_objective(surf, cfg)(surf.V)[0]  # the energy the metric change puts in
    # the dome reached as growth would reach it (the test above): relaxed straight from flat, the
    # shell settles in a metastable wrinkled state instead (fit radius 0.93, bending 8.2e-7 where
    # the dome's is 4.0e-8), and remeshing that sheet's edge-scale ripples moved its membrane energy
    # by 1.6e-3 to 3.0e-3 of the energy put in; on the dome 6.8e-6 (refined) and 9.9e-7 (coarsened)
    for k in np.linspace(0.25, 1.0, 4):
        surf.rest_len = cap_rest_lengths(flat, surf.topo.E, k)
        surf, _ = relax(surf, cfg)
    surf, _ = relax(surf, cfg)
    assert fit_sphere(surf.V)[1] == pytest.approx(1.0, rel=0.01)  # the dome, not the wrinkled state
    before = build_objective(surf, cfg).terms(surf.V)
    out, stats = remesh_surface(surf, RemeshOptions(target=target, collapse_ratio=collapse))
    assert stats["splits"] + stats["collapses"] + stats["flips"] > 50
    after = build_objective(out, cfg).terms(out.V)
    assert abs(after["membrane"] - before["membrane"]) < 1e-4 * scale
    assert abs(sum(after.values()) - sum(before.values())) < 3e-3 * scale
    again, _ = relax(out, cfg)
    assert fit_sphere(again.V)[1] == pytest.approx(fit_sphere(surf.V)[1], rel=0.01)
