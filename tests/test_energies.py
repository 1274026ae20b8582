"""Every energy term against central finite differences, on irregular meshes."""

import numpy as np
import pytest
import trimesh

from growcli.mechanics import bending, membrane, pressure
from growcli.mechanics.objective import Material, Objective
from growcli.mesh import build_topology, edge_lengths
from growcli.primitives import disc


def irregular_sphere(seed=0):
    m = trimesh.creation.icosphere(2)
    rng = np.random.default_rng(seed)
    V = np.asarray(m.vertices) * (1 + 0.05 * rng.standard_normal((len(m.vertices), 1)))
    V = V + 0.02 * rng.standard_normal(V.shape)
    return V, np.asarray(m.faces, dtype=np.int64), rng


def irregular_disc(seed=0):
    V, F = disc(1.0, 0.2)
    rng = np.random.default_rng(seed)
    V = V + 0.03 * rng.standard_normal(V.shape)
    return V, F, rng


def fd_check(fun, V, rng, h=1e-6, trials=3):
    """Relative error of the gradient along random directions, and per-coordinate on a few."""
    E, G = fun(V)
    worst = 0.0
    for _ in range(trials):
        D = rng.standard_normal(V.shape)
        fd = (fun(V + h * D)[0] - fun(V - h * D)[0]) / (2 * h)
        an = float(np.sum(G * D))
        worst = max(worst, abs(fd - an) / max(abs(fd), abs(an), 1e-300))
    for idx in rng.choice(V.size, size=5, replace=False):
        D = np.zeros(V.size)
        D[idx] = 1.0
        D = D.reshape(V.shape)
        fd = (fun(V + h * D)[0] - fun(V - h * D)[0]) / (2 * h)
        scale = np.abs(G).max()
        worst = max(worst, abs(fd - G.ravel()[idx]) / scale)
    return worst


@pytest.mark.parametrize("mesh", [irregular_sphere, irregular_disc])
def test_membrane_gradient(mesh):
    V, F, rng = mesh()
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E) * (1 + 0.2 * rng.random(len(topo.E)))
    P = membrane.prepare(F, topo.FE, rest, 2.0, 0.35, 0.05)
    assert fd_check(lambda X: membrane.energy(X, P), V, rng) < 1e-6


def test_membrane_matches_numpy_and_svk_density():
    V, F, rng = irregular_disc(1)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E) * (1 + 0.1 * rng.random(len(topo.E)))
    young, nu, t = 3.0, 0.25, 0.1
    P = membrane.prepare(F, topo.FE, rest, young, nu, t)
    E, G = membrane.energy(V, P)
    En, Gn = membrane.energy_numpy(V, P)
    assert E == pytest.approx(En, rel=1e-12)
    np.testing.assert_allclose(G, Gn, rtol=1e-10, atol=1e-12 * np.abs(G).max())
    # Oracle: Green strain from the deformation gradient of each rest triangle.
    layout, area, clamped = membrane.rest_layout(rest[topo.FE])
    assert clamped == 0
    total = 0.0
    for f in range(len(F)):
        Dr = np.stack([layout[f, 1] - layout[f, 0], layout[f, 2] - layout[f, 0]], axis=1)
        Dc = np.stack([V[F[f, 1]] - V[F[f, 0]], V[F[f, 2]] - V[F[f, 0]]], axis=1)
        Fdef = Dc @ np.linalg.inv(Dr)
        eps = 0.5 * (Fdef.T @ Fdef - np.eye(2))
        total += area[f] * membrane.strain_energy_density_check(young, nu, t, eps)
    assert E == pytest.approx(total, rel=1e-10)


def test_membrane_clamps_invalid_rest_triangles():
    V, F, rng = irregular_disc(2)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    rest[topo.FE[0, 0]] = 10.0  # breaks the triangle inequality of face 0
    P = membrane.prepare(F, topo.FE, rest, 1.0, 0.3, 0.02)
    assert P.clamped >= 1
    assert np.all(np.isfinite(P.K)) and np.all(P.rest_area > 0)
    assert fd_check(lambda X: membrane.energy(X, P), V, rng) < 1e-6


@pytest.mark.parametrize("form", bending.FORMS)
def test_bending_weights_stay_finite_on_broken_rest_triangles(form):
    """A rest triangle exactly on (or past) its triangle inequality has zero Heron area; the hinge
    weights 3D|ē|²/Ā_e must use the membrane's clamped triangle, or they reach 1e290 (an anisotropic
    spot grown around its circles diverged this way)."""
    V, F, rng = irregular_disc(3)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    interior = np.flatnonzero(topo.interior_edges)
    f = topo.EF[interior[0], 0]
    a, b, c = topo.FE[f]
    rest[c] = rest[a] + rest[b]  # degenerate: zero area before the clamp
    P = bending.prepare(topo, rest, np.zeros(len(V)), 1.0, 0.3, 0.02, form=form)
    ok = bending.prepare(topo, edge_lengths(V, topo.E), np.zeros(len(V)), 1.0, 0.3, 0.02, form=form)
    assert np.all(np.isfinite(P.weight)) and P.weight.max() < 1e4 * ok.weight.max()
    assert np.all(P.hinge_area > 0)
    E, _ = bending.energy(V, P)
    assert np.isfinite(E)
    assert fd_check(lambda X: bending.energy(X, P), V, rng) < 1e-5


@pytest.mark.parametrize("form", bending.FORMS)
@pytest.mark.parametrize("mesh", [irregular_sphere, irregular_disc])
def test_bending_gradient(form, mesh):
    V, F, rng = mesh()
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E) * (1 + 0.1 * rng.random(len(topo.E)))
    H = bending.mean_curvature(V, topo, rest) + 0.5 * rng.standard_normal(len(V))
    stiff = 1 + rng.random(len(V))
    P = bending.prepare(topo, rest, H, 1.0, 0.3, 0.1, form=form, stiffness=stiff)
    assert fd_check(lambda X: bending.energy(X, P), V, rng) < 1e-6


def test_hinge_matches_numpy():
    V, F, rng = irregular_sphere(3)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    P = bending.prepare(topo, rest, np.zeros(len(V)), 1.0, 0.3, 0.1)
    E, G = bending.energy(V, P)
    En, Gn = bending.hinge_energy_numpy(V, P)
    assert E == pytest.approx(En, rel=1e-12)
    np.testing.assert_allclose(G, Gn, atol=1e-12 * np.abs(G).max())


def test_bending_forms_agree_with_continuum_on_sphere():
    """Both forms measure 2D∫H² = 8πD on a unit sphere held flat at rest (H̄ = 0)."""
    m = trimesh.creation.icosphere(4)
    V, F = m.vertices, np.asarray(m.faces)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    assert bending.mean_curvature(V, topo, rest).mean() == pytest.approx(1.0, rel=2e-3)
    for form in bending.FORMS:
        P = bending.prepare(topo, rest, np.zeros(len(V)), 1.0, 0.0, 0.1, form=form)
        E, _ = bending.energy(V, P)
        assert E == pytest.approx(8 * np.pi * P.D, rel=0.02), form
        # at its own measured rest curvature the mean-curvature form is exactly at rest
    P = bending.prepare(topo, rest, bending.mean_curvature(V, topo, rest), 1.0, 0.0, 0.1, form="mean_curvature")
    assert bending.energy(V, P)[0] < 1e-20


def test_follower_pressure_gradient_and_direction():
    V, F, rng = irregular_sphere(4)
    load = pressure.follower_load(V, F, 0.7)
    X = V + 0.01 * rng.standard_normal(V.shape)
    assert fd_check(lambda Y: pressure.follower_energy(Y, load), X, rng) < 1e-6
    # moving outward along the normals lowers the energy of a positive pressure
    E_out, _ = pressure.follower_energy(V * 1.01, load)
    assert E_out < 0


def test_follower_pressure_weight_spares_the_weighted_out_vertices():
    """A leaf blade feels no stem pressure (growcli/simulate.py gives its vertices weight 0): the
    load is 0 there, unchanged elsewhere, and still the gradient of its energy."""
    V, F, rng = irregular_sphere(4)
    w = (np.arange(len(V)) % 3 != 0).astype(np.float64)
    full, part = pressure.follower_load(V, F, 0.7), pressure.follower_load(V, F, 0.7, weight=w)
    assert np.abs(part.force[w == 0]).max() == 0 and np.abs(full.force[w == 0]).max() > 0
    np.testing.assert_array_equal(part.force[w == 1], full.force[w == 1])
    X = V + 0.01 * rng.standard_normal(V.shape)
    assert fd_check(lambda Y: pressure.follower_energy(Y, part), X, rng) < 1e-6


def test_follower_compression_term():
    V, F, rng = irregular_disc(5)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    rest_long = rest.copy()
    rest_long[: len(rest) // 2] *= 1.2
    c = pressure.compression(V, topo.E, rest_long)
    assert c.max() > 0.1 and c.min() >= 0
    assert np.all(pressure.compression(V, topo.E, rest) == 0)
    base = pressure.follower_load(V, F, 0.0, 2.0, topo.E, rest)
    more = pressure.follower_load(V, F, 0.0, 2.0, topo.E, rest_long)
    assert np.abs(base.force).max() == 0 and np.abs(more.force).max() > 0


def test_balanced_follower_load_has_no_net_force_or_torque():
    """A free open sheet's load is balanced; what is left still pushes the compressed part out."""
    V, F, rng = irregular_disc(7)
    V = V + 0.05 * rng.standard_normal(V.shape)  # not flat, so the load has a torque too
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    rest[: len(rest) // 3] *= 1.2
    raw = pressure.follower_load(V, F, 0.3, 2.0, topo.E, rest)
    bal = pressure.follower_load(V, F, 0.3, 2.0, topo.E, rest, balanced=True)
    r = V - V.mean(axis=0)
    assert np.abs(raw.force.sum(axis=0)).max() > 1e-3  # there was something to remove
    assert np.abs(bal.force.sum(axis=0)).max() < 1e-12
    assert np.abs(np.cross(r, raw.force).sum(axis=0)).max() > 1e-3
    # no net force, so the torque is the same about every point
    assert np.abs(np.cross(r, bal.force).sum(axis=0)).max() < 1e-12
    # the compressed part is still pushed out more than the rest
    comp = pressure.compression(V, topo.E, rest) > 0
    n = pressure.vertex_area_normals(V, F)
    push = np.einsum("ij,ij->i", bal.force, n) / np.einsum("ij,ij->i", n, n)
    assert push[comp].mean() > push[~comp].mean()
    # the differential part is untouched: balancing a uniform load on a flat sheet leaves nothing
    Vf, Ff = disc(1.0, 0.2)
    flat = pressure.follower_load(Vf, Ff, 0.5, balanced=True)
    assert np.abs(flat.force).max() < 1e-12


def test_objective_balances_pressure_only_on_a_sheet_nothing_holds():
    from growcli.mechanics.constraints import Attachments

    V, F, _ = irregular_disc(9)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E)
    mat = Material(thickness=0.02, pressure=0.1)
    free = Objective(topo, rest, np.zeros(len(V)), mat)
    held = Objective(topo, rest, np.zeros(len(V)), mat, attachments=Attachments.build(len(V), [("pin", [0], None)]))
    assert free.free_sheet and not held.free_sheet
    Vb = V + np.array([0, 0, 0.1]) * (V[:, :1] ** 2)  # bent, so the raw load has a net force
    free.linearise(Vb)
    held.linearise(Vb)
    assert np.abs(free.follower.force.sum(axis=0)).max() < 1e-12
    assert np.abs(held.follower.force.sum(axis=0)).max() > 1e-4


def test_volume_pressure_gradient():
    V, F, rng = irregular_sphere(6)
    assert fd_check(lambda X: pressure.volume_energy(X, F, 0.3), V, rng) < 1e-7


def test_gravity_gradient_and_force():
    from growcli.mechanics.gravity import Gravity, gravity_energy, vertex_weights

    V, F, rng = irregular_disc(10)
    area = rng.uniform(0.5, 1.5, len(V))
    force = vertex_weights(area, Gravity(0.2, (0.3, -0.2, -1.0)))
    X0 = V + 0.01 * rng.standard_normal(V.shape)
    assert fd_check(lambda X: gravity_energy(X, X0, force, np.zeros_like(X)), V, rng) < 1e-7
    # the force on each vertex is its weight, w Ā_v along the unit direction
    assert np.allclose(np.linalg.norm(force, axis=1), 0.2 * area)
    assert np.allclose(force / np.linalg.norm(force, axis=1)[:, None], np.array([0.3, -0.2, -1.0]) / np.sqrt(1.13))


def test_objective_total_gradient_with_every_term():
    from growcli.mechanics.colliders import Plane, Sphere
    from growcli.mechanics.contact import SelfContact
    from growcli.mechanics.gravity import Gravity

    V, F, rng = irregular_sphere(7)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E) * 1.1
    H = bending.mean_curvature(V, topo, rest)
    contact = SelfContact(F, len(V), 0.4, 5.0, rings=2)
    obj = Objective(topo, rest, H, Material(pressure=0.1, compression_pressure=0.5, thickness=0.05,
                                            blocks={"gravity": Gravity(0.05, (0.0, 0.2, -1.0))}),
                    colliders=(Plane(point=[0, 0, -0.9], normal=[0, 0, 1]), Sphere(center=[0.9, 0, 0], radius=0.2)),
                    contact=contact)
    obj.linearise(V)
    assert obj.terms(V)["loads"] != 0.0
    assert fd_check(obj, V, rng) < 1e-6


def test_fast_atan2_accuracy():
    # the polynomial itself, on the reduced range
    t = np.linspace(-bending.TAN_PI_8, bending.TAN_PI_8, 100001)
    P = np.polynomial.Polynomial(bending.ATAN_P)(t * t)
    assert np.abs(t * P - np.arctan(t)).max() < 1e-15
    rng = np.random.default_rng(0)
    scale = rng.choice([1e-9, 1e-3, 1.0, 1e4], size=(2, 20000))
    y, x = rng.standard_normal((2, 20000)) * scale
    y[:4], x[:4] = [0, 0, 1, -1], [0, -1, 0, 0]
    import numba

    vec = numba.njit(lambda Y, X: [bending.fast_atan2(Y[i], X[i]) for i in range(len(Y))])
    got = np.array(vec(y, x))
    assert np.abs(got - np.arctan2(y, x)).max() < 2e-15
    assert np.isnan(bending.fast_atan2(np.nan, 1.0)) and np.isnan(bending.fast_atan2(1.0, np.nan))


def test_membrane_forms_invert_the_layout_as_lapack_does():
    """``prepare``'s compiled adjugate inverse against numpy's batched LAPACK one, on rest triangles
    from equilateral to the clamped slivers (a triangle-inequality breach is clamped first)."""
    V, F, rng = irregular_disc(3)
    topo = build_topology(F, len(V))
    rest = edge_lengths(V, topo.E) * (1.0 + 0.3 * rng.random(len(topo.E)))
    M, _, _, _ = membrane.layout_kernel(np.ascontiguousarray(rest[topo.FE]), membrane.MIN_REST_SLACK)
    ref = 0.5 * np.linalg.inv(M)
    got = membrane.half_inverse_kernel(M)
    assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max()
