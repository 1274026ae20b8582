"""Solver behaviour: both minimisers agree, stop rules are honest, constraints are exact."""

import numpy as np
import pytest

from growcli import growth
from growcli.mechanics.constraints import Attachments
from growcli.mechanics.objective import Material, Objective
from growcli.mechanics.solver import Preconditioner, SolverOptions, line_search, solve, stiffness_matrix
from growcli.mesh import vertex_normals
from growcli.primitives import disc
from growcli.surface import Surface
from growcli.streams import Streams


def centre_grown_disc(edge=0.12, factor=1.3, seed=0):
    """A flat disc whose centre grows: it must buckle into a bump (a non-trivial minimum)."""
    surf = Surface.from_mesh(*disc(1.0, edge))
    N = vertex_normals(surf.V, surf.F)
    w = np.exp(-np.sum(surf.V[:, :2] ** 2, axis=1) / 0.15)
    logM = growth.log_tensor(factor, factor, 0.0, growth.tangent_frames(N), N, weight=w)
    rest, H = growth.grow(surf.V, surf.F, surf.topo.E, surf.rest_len, surf.rest_H, logM, 1.0)
    V0 = growth.perturb(surf.V, N, 1e-4 * edge, np.random.default_rng(seed))
    return surf, rest, H, V0


def test_lbfgs_and_ncg_reach_the_same_minimum():
    # on the hinge energy: under the shell form the two end in different buckled states of this
    # disc, both minima (energies 6.0e-6 and 1.9e-5; the dense Hessian's lowest pencil eigenvalue is
    # +1.1e-4 at each), so no saddle test can bring them together: a multistable landscape
    surf, rest, H, V0 = centre_grown_disc()
    obj = Objective(surf.topo, rest, H, Material(thickness=0.02, bending="hinge"))
    reports = {}
    for method in ("lbfgs", "ncg"):
        V, rep = solve(obj, V0.copy(), SolverOptions(method=method, tol=1e-13, force_tol=1e-8, max_iterations=20000))
        reports[method] = rep
        assert rep.stop in ("force", "energy", "stalled")
        assert np.ptp(V[:, 2]) > 0.05  # it buckled out of plane
    assert reports["lbfgs"].energy == pytest.approx(reports["ncg"].energy, rel=1e-5)
    assert reports["lbfgs"].iterations < reports["ncg"].iterations


def test_stop_rules_are_reported():
    surf, rest, H, V0 = centre_grown_disc()
    obj = Objective(surf.topo, rest, H, Material())
    _, rep = solve(obj, V0, SolverOptions(max_iterations=3))
    assert rep.stop == "max_iterations" and rep.iterations == 3
    assert rep.max_force > 0 and np.isfinite(rep.energy)
    # already at equilibrium: no iteration at all
    rest_obj = Objective(surf.topo, surf.rest_len, surf.rest_H, Material())
    _, rep = solve(rest_obj, surf.V, SolverOptions())
    assert rep.stop == "force" and rep.iterations == 0


def test_solver_does_not_stall_at_machine_precision():
    """Asked for an impossible force tolerance, the solve still ends, on its own, at the minimum."""
    surf, rest, H, V0 = centre_grown_disc(edge=0.2)
    obj = Objective(surf.topo, rest, H, Material())
    V1, ref = solve(obj, V0.copy(), SolverOptions(tol=1e-14, force_tol=1e-9, max_iterations=20000))
    V2, rep = solve(obj, V1, SolverOptions(tol=0.0, force_tol=0.0, max_iterations=2000))
    assert rep.stop in ("energy", "stalled")
    assert rep.iterations < 2000
    assert rep.energy <= ref.energy * (1 + 1e-12)


def test_line_search_satisfies_strong_wolfe_on_a_quadratic():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((12, 12))
    A = A @ A.T + 12 * np.eye(12)
    b = rng.standard_normal(12)

    def fun(X):
        x = X.ravel()
        return 0.5 * x @ A @ x - b @ x, (A @ x - b).reshape(X.shape)

    X = np.zeros((4, 3))
    f0, G0 = fun(X)
    P = -G0 * 50.0  # badly scaled on purpose: the search must bracket and zoom
    res, evals = line_search(fun, X, f0, G0, P, c1=1e-4, c2=0.1)
    d0 = float(np.vdot(G0, P))
    assert res is not None and evals < 20
    assert res.f <= f0 + 1e-4 * res.alpha * d0
    assert abs(res.d) <= 0.1 * abs(d0)


def test_attachments_hold_exactly():
    surf, rest, H, V0 = centre_grown_disc()
    rim = np.flatnonzero(surf.topo.boundary_vertices)
    pins, planes, lines = rim[0::3], rim[1::3], rim[2::3]
    n = np.array([0.3, 0.1, 1.0])
    d = np.array([1.0, -0.5, 0.2])
    att = Attachments.build(len(V0), [("pin", pins, None), ("plane", planes, n), ("line", lines, d)])
    obj = Objective(surf.topo, rest, H, Material(thickness=0.02), attachments=att)
    V, rep = solve(obj, V0.copy(), SolverOptions(max_iterations=3000))
    assert np.array_equal(V[pins], V0[pins])
    nn = n / np.linalg.norm(n)
    assert np.abs((V[planes] - V0[planes]) @ nn).max() < 1e-12
    dd = d / np.linalg.norm(d)
    off = V[lines] - V0[lines]
    assert np.abs(off - np.outer(off @ dd, dd)).max() < 1e-12
    assert np.abs(V[planes] - V0[planes]).max() > 1e-4  # but they did move where allowed


def test_attachment_validation():
    with pytest.raises(ValueError, match="out of range"):
        Attachments.build(3, [("pin", [5], None)])
    with pytest.raises(ValueError, match="non-zero direction"):
        Attachments.build(3, [("plane", [0], [0, 0, 0])])
    with pytest.raises(ValueError, match="unknown attachment"):
        Attachments.build(3, [("glue", [0], None)])
    both = Attachments.build(3, [("plane", [1], [0, 0, 1]), ("plane", [1], [1, 0, 0])])
    np.testing.assert_allclose(both.P[0], np.diag([0.0, 1.0, 0.0]), atol=1e-15)  # two planes: a line


def test_preconditioner_is_symmetric_positive_definite():
    surf, rest, H, _ = centre_grown_disc(edge=0.25)
    obj = Objective(surf.topo, rest, H, Material())
    A = stiffness_matrix(obj).toarray()
    assert np.allclose(A, A.T)
    assert np.linalg.eigvalsh(A).min() > 0
    R = np.random.default_rng(1).standard_normal((len(A), 3))
    X = Preconditioner(obj)(R)
    # a backward-stable solve: small residual relative to |A| |X| (A is nearly singular on purpose:
    # free-floating meshes have rigid modes, held only by a tiny diagonal)
    assert np.abs(A @ X - R).max() < 1e-10 * np.abs(A).max() * np.abs(X).max()


def test_compressed_flat_sheet_escapes_the_saddle():
    """Exactly flat and centre-grown, the sheet is an equilibrium that every stop rule accepts; the
    stability probe must find that it is a saddle and buckle it, deterministically."""
    surf, rest, H, _ = centre_grown_disc(factor=1.15)
    obj = Objective(surf.topo, rest, H, Material(thickness=0.02))
    flat, rep0 = solve(obj, surf.V.copy(), SolverOptions(escapes=0))
    assert np.abs(flat[:, 2]).max() == 0.0  # nothing breaks the symmetry
    bumped, rep1 = solve(obj, surf.V.copy(), SolverOptions(escapes=2), rng=np.random.default_rng(5))
    assert rep1.escapes >= 1
    assert rep1.energy < 0.5 * rep0.energy
    assert np.ptp(bumped[:, 2]) > 0.05
    again, _ = solve(obj, surf.V.copy(), SolverOptions(escapes=2), rng=np.random.default_rng(5))
    assert again.tobytes() == bumped.tobytes()
    # a stable shape is left exactly where the minimiser put it
    stable, rep2 = solve(obj, bumped, SolverOptions(escapes=2), rng=np.random.default_rng(5))
    assert rep2.escapes == 0


def test_plane_attached_rim_converges_as_fast_as_a_free_one():
    """A rim held in its plane must still slide in it: the preconditioner must not stiffen plane
    (or line) vertices as it does pins, or every solve with a plane constraint crawls to the cap.
    Edge 0.08: at 0.12 (the bump ~3 edges wide) the held disc under the shell's tan(θ/2) normal
    buckles into a crease that keeps sharpening (54° at 3000 iterations, 72° at 20000, force 1e-4),
    an under-resolved buckle, not the preconditioner; the sin(θ/2) normal had stopped flat there."""
    surf, rest, H, V0 = centre_grown_disc(edge=0.08)
    rim = np.flatnonzero(surf.topo.boundary_vertices)
    held = Attachments.build(len(V0), [("plane", rim, [0.0, 0.0, 1.0])])
    options = SolverOptions(max_iterations=3000, escapes=0)
    reps = {}
    for name, att in (("free", Attachments.empty()), ("plane", held)):
        obj = Objective(surf.topo, rest, H, Material(thickness=0.02), attachments=att)
        V, reps[name] = solve(obj, V0.copy(), options)
    assert reps["plane"].stop in ("force", "energy"), reps["plane"]
    assert reps["plane"].iterations < 3 * reps["free"].iterations, (reps["free"].iterations, reps["plane"].iterations)
    assert np.abs(V[rim, :2] - V0[rim, :2]).max() > 1e-3  # the rim did slide in its plane


def test_a_factorisation_that_fails_is_a_linalg_error_not_a_crash():
    """An indefinite matrix and one with an empty column (on which cholespy corrupts the heap) are
    numerical failures the run names as such (growcli/run.py), never a ValueError or an abort."""
    import scipy.sparse as sp

    from growcli.cholesky import factor

    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        factor(sp.csc_matrix(np.array([[1.0, 2.0], [2.0, 1.0]])))
    with pytest.raises(np.linalg.LinAlgError, match="empty column"):
        factor(sp.csc_matrix((3, 3)))


def test_try_factor_returns_none_on_an_indefinite_matrix_and_writes_nothing(capfd):
    import scipy.sparse as sp

    from growcli.cholesky import try_factor

    assert try_factor(sp.csc_matrix(np.array([[1.0, 2.0], [2.0, 1.0]]))) is None
    f = try_factor(sp.csc_matrix(np.array([[2.0, 1.0], [1.0, 2.0]])))
    assert f is not None and np.allclose(f.solve(np.array([3.0, 3.0])), [1.0, 1.0])
    assert capfd.readouterr().err == ""


def test_the_supernodal_factor_solves_as_cholmod_does_and_keeps_its_analysis(capfd, monkeypatch):
    """PARDISO on a Newton matrix of the shell (``H + σ M``, the pattern it is used for): the same
    solution as cholespy's (the same backward error), bit-identical from a second factor, one symbolic analysis
    for refactors of one pattern (a new one for a new pattern), False on an indefinite matrix with
    nothing written, and the previous pattern's analysis still usable after it."""
    import copy

    import scipy.sparse as sp

    from growcli import cholesky
    from growcli.mechanics.solver import NewtonPreconditioner

    surf, rest, H, V0 = centre_grown_disc(edge=0.12)
    obj = Objective(surf.topo, rest, H, Material(thickness=0.02))
    factored = []
    real = cholesky.Supernodal.refactor
    monkeypatch.setattr(cholesky.Supernodal, "refactor", lambda self, A: real(self, A) and not factored.append(A))
    P = NewtonPreconditioner(obj)
    P.refresh(V0)
    assert P.hfactor is not None and P.blend is not None
    monkeypatch.undo()
    A = sp.csr_matrix(factored[-1])
    b = np.random.default_rng(3).normal(size=(A.shape[0], 2))
    ref = cholesky.factor(A).solve(b)
    s = cholesky.Supernodal()
    assert s.refactor(A) and s.analyses == 1
    x = s.solve(b)
    # backward errors (this matrix's condition number is ~1e8, so solutions agree only to ~1e-8)
    scale = abs(A).sum(axis=1).max() * np.abs(ref).max()
    err, err_ref = np.abs(A @ x - b).max() / scale, np.abs(A @ ref - b).max() / scale
    assert err <= max(10 * err_ref, 1e-14), (err, err_ref)
    assert np.abs(x - ref).max() <= 1e-6 * np.abs(ref).max()
    again = cholesky.Supernodal()
    assert again.refactor(A) and np.array_equal(again.solve(b), x)
    assert s.refactor(2.0 * A) and s.analyses == 1 and np.allclose(s.solve(b), 0.5 * x, rtol=1e-6, atol=0)
    indefinite = A - 1.5 * abs(A).max() * sp.identity(A.shape[0], format="csr")
    assert not s.refactor(indefinite) and s.analyses == 1
    with pytest.raises(np.linalg.LinAlgError):
        s.solve(b)
    assert s.refactor(A) and np.array_equal(s.solve(b), x)
    small = sp.csr_matrix(np.array([[2.0, 1.0], [1.0, 2.0]]))
    assert s.refactor(small) and s.analyses == 2 and np.allclose(s.solve(np.array([3.0, 3.0])), [1.0, 1.0])
    with pytest.raises(TypeError, match="cannot be copied"):
        copy.deepcopy(s)
    assert capfd.readouterr().err == ""


def domed_disc(bending=Material().bending):
    """A free disc with a uniform rest curvature far past the axisymmetric bifurcation (H̄R²/t =
    125) solved without the stability test: it sits on a shallow dome, a saddle."""
    surf = Surface.from_mesh(*disc(1.0, 0.1))
    obj = Objective(surf.topo, surf.rest_len, np.full(len(surf.V), -2.5), Material(thickness=0.02, bending=bending))
    V0 = growth.perturb(surf.V, vertex_normals(surf.V, surf.F), 1e-7, np.random.default_rng(1))
    V, rep = solve(obj, V0, SolverOptions(escapes=0, max_iterations=3000))
    assert rep.stop in ("force", "energy")
    return obj, V


def _dense_pencil_lowest(obj, V, rigid):
    """The lowest eigenvalues of the pencil (H, M) from a dense Hessian by central differences of
    the gradient, off the rigid motions: the reference for the iterative estimate."""
    import scipy.linalg as sl
    import scipy.sparse as sp

    n = len(V)
    h = 1e-6 * obj.edge_scale
    cols = []
    for j in range(3 * n):
        e = np.zeros(3 * n)
        e[j] = h
        cols.append(((obj(V + e.reshape(n, 3))[1] - obj(V - e.reshape(n, 3))[1]) / (2 * h)).ravel())
    Hd = np.array(cols).T
    Q = sl.null_space(rigid.T)  # the complement of the rigid motions
    Hq = Q.T @ (0.5 * (Hd + Hd.T)) @ Q
    Mq = Q.T @ sp.kron(Preconditioner(obj).matrix, sp.identity(3)).toarray() @ Q
    return sl.eigh(Hq, Mq, eigvals_only=True, subset_by_index=[0, 3])


def test_the_lowest_mode_estimate_finds_the_dome_a_saddle_and_the_cylinder_a_minimum():
    """LOBPCG's estimate is a Rayleigh quotient, so it can only lie above the true lowest
    eigenvalue: on the dome it must still come out negative, and on the cylinder the solver escapes
    to, the dense Hessian's lowest eigenvalue must be positive (a minimum) as the estimate says."""
    from growcli.mechanics import stability

    obj, dome = domed_disc()
    P = Preconditioner(obj)
    truth = _dense_pencil_lowest(obj, dome, stability.rigid_modes(dome, obj))
    assert truth[0] < -1e-4  # the dome is a saddle (-5.8e-4 when measured)
    mu, v, evals, history = stability.lowest_mode(obj, dome, obj(dome)[1], P, np.random.default_rng(3))
    assert truth[0] - 1e-9 <= mu < -stability.NOISE, (mu, truth, history)
    assert evals <= 20
    assert abs(np.linalg.norm(v) - 1.0) < 1e-12
    cyl, rep = solve(obj, dome, SolverOptions(), rng=np.random.default_rng(3))  # the default cap
    assert rep.escapes == 1 and rep.energy < 0.95 * obj(dome)[0]
    assert rep.lowest_curvature is not None and rep.lowest_curvature > stability.NOISE
    assert _dense_pencil_lowest(obj, cyl, stability.rigid_modes(cyl, obj))[0] > 0


def test_the_lowest_mode_estimate_finds_the_hinge_dome_a_saddle_too():
    """The same estimate on the flatter dome the hinge form settles on (the start block is built
    for either form's dome, growcli/mechanics/stability.py)."""
    from growcli.mechanics import stability

    obj, dome = domed_disc("hinge")
    truth = _dense_pencil_lowest(obj, dome, stability.rigid_modes(dome, obj))
    assert truth[0] < -1e-5
    mu, _, evals, history = stability.lowest_mode(obj, dome, obj(dome)[1], Preconditioner(obj),
                                                  np.random.default_rng(3))
    assert truth[0] - 1e-9 <= mu < -stability.NOISE and evals <= 20, (mu, truth, history)


def test_a_stable_shape_is_kept_exactly_and_the_test_draws_from_its_own_stream():
    """The stability test leaves a minimum's bits alone; it draws only from the generator it is
    given (the run's ``stability`` stream, growcli/streams.py), the same draws for the same seed,
    so no other consumer's stream depends on what the test found."""
    surf, rest, H, _ = centre_grown_disc(factor=1.15)
    obj = Objective(surf.topo, rest, H, Material(thickness=0.02))
    bumped, rep = solve(obj, surf.V.copy(), SolverOptions(escapes=2), rng=np.random.default_rng(5))
    assert rep.escapes >= 1
    again_bumped, _ = solve(obj, surf.V.copy(), SolverOptions(escapes=2), rng=np.random.default_rng(5))
    assert again_bumped.tobytes() == bumped.tobytes()  # same stream, same escape
    quiet, _ = solve(obj, bumped, SolverOptions(escapes=0))
    used, fresh = np.random.default_rng(7), np.random.default_rng(7)
    again, rep2 = solve(obj, bumped, SolverOptions(escapes=2), rng=used)
    assert rep2.escapes == 0 and rep2.lowest_curvature > 0
    assert again.tobytes() == quiet.tobytes()
    assert used.standard_normal(4).tobytes() != fresh.standard_normal(4).tobytes()  # the test drew from it
    # the run's streams: the solver's stability draws leave the perturbation stream where it was
    run, other = Streams(3), Streams(3)
    solve(obj, surf.V.copy(), SolverOptions(escapes=2), rng=run("stability"))
    assert run("perturbation").standard_normal(4).tobytes() == other("perturbation").standard_normal(4).tobytes()
    d = rep2.as_dict()
    assert d["lowest_curvature"] == rep2.lowest_curvature and 0 < d["probe_seconds"] < d["seconds"]


def test_the_stability_test_can_be_skipped_except_on_a_flat_sheet():
    """``test=False`` (the run's steps that do not end a frame) skips the test on a curved shape,
    keeping its bits; a flat compressed sheet is tested anyway. The generator is the run's
    ``stability`` stream, which nothing else reads (growcli/streams.py), so a skipped test shifts no
    other draw."""
    from growcli.mechanics.stability import is_flat

    surf, rest, H, _ = centre_grown_disc(factor=1.15)
    obj = Objective(surf.topo, rest, H, Material(thickness=0.02))
    assert is_flat(surf.V)
    flat, rep = solve(obj, surf.V.copy(), SolverOptions(escapes=2), rng=np.random.default_rng(5), test=False)
    assert rep.escapes >= 1 and not is_flat(flat)  # the flat saddle is left all the same
    tested, untested = np.random.default_rng(7), np.random.default_rng(7)
    a, rep_a = solve(obj, flat, SolverOptions(escapes=2), rng=tested)
    b, rep_b = solve(obj, flat, SolverOptions(escapes=2), rng=untested, test=False)
    assert rep_a.lowest_curvature > 0 and rep_b.lowest_curvature is None and rep_b.probe_seconds == 0.0
    assert a.tobytes() == b.tobytes()


DISC = """\
name: disc
seed: {seed}
mesh: {{shape: disc, radius: 1.0, edge: 0.1}}
material: {{young: 1.0, poisson: 0.3, thickness: 0.008{form}}}
time: {{duration: 1.0, step: 0.25}}
solver: {{max_iterations: 3000}}
tools:
  - surface: {{name: all, region: {{all: true}}, bend: 1.0}}
output: {{formats: [ply]}}
"""


def principal_curvatures(V, F):
    """``(κ1, κ2)``, ``|κ1| ≥ |κ2|``: the area-weighted means over the interior faces of each face's
    principal curvatures (the eigenvalues of its mid-edge second fundamental form,
    growcli/mechanics/shell.py, in an orthonormal frame of the current face), ordered by size per
    face. Unlike a quadratic fitted to the whole sheet it holds on a sheet that curls past a
    shallow shape."""
    from growcli.mechanics import shell
    from growcli.mesh import build_topology

    topo = build_topology(F, len(V))
    q = shell.second_form(V, topo)
    T = V[topo.F]
    e1 = T[:, 1] - T[:, 0]
    n = np.cross(e1, T[:, 2] - T[:, 0])
    area = 0.5 * np.linalg.norm(n, axis=1)
    x = e1 / np.linalg.norm(e1, axis=1)[:, None]
    y = np.cross(n / (2 * area)[:, None], x)
    P = np.stack([np.einsum("tia,ta->ti", T - T[:, :1], x), np.einsum("tia,ta->ti", T - T[:, :1], y)], axis=-1)
    k = np.linalg.eigvalsh(shell.form_tensor(P, q))
    k = np.take_along_axis(k, np.argsort(-np.abs(k), axis=1), axis=1)
    interior = ~topo.boundary_edges[topo.FE].any(axis=1)
    w = area * interior
    return tuple(float(c) for c in (w @ k) / w.sum())


@pytest.mark.parametrize("form,seed", [("", 1), ("", 2), (", bending: hinge", 1)])
def test_a_free_disc_bent_past_its_bifurcation_ends_a_cylinder_not_a_dome(tmp_path, form, seed):
    """Issue 21: a uniform isotropic ``bend`` on a free disc (H̄R²/t = 125) asks for the same
    curvature in every direction, which a flat rest metric allows only as a shallow dome; past the
    axisymmetric bifurcation the dome is a saddle and the disc rolls into a cylinder (principal
    curvature ratio < 0.2). Before the stability test it ended a dome. H̄ = 1 (t = 0.008) keeps the
    cylinder's curvature, (1 + ν) H̄ = 1.3 under the shell form, from wrapping the unit disc (at
    H̄ = 2.5 it asked for a tube of radius 0.31, and self-contact is off)."""
    import json

    from growcli.output import meshfile
    from growcli.cli import main

    recipe = tmp_path / "disc.yaml"
    recipe.write_text(DISC.format(form=form, seed=seed))
    assert main(["run", str(recipe), "-o", str(tmp_path), "--quiet"]) == 0
    k1, k2 = principal_curvatures(*meshfile.read_mesh(tmp_path / "disc" / "disc.ply")[:2])
    # rolled, not a dome, and well curved (the hinge form's cylinder is at ~0.67 H̄, tests/test_bend.py)
    assert abs(k2 / k1) < 0.2 and abs(k1) > 0.5, (k1, k2)
    frames = json.loads((tmp_path / "disc" / "manifest.json").read_text())["frames"]
    assert sum(f["escapes"] for f in frames) >= 1


def test_which_bodies_get_the_drift_limited_first_trial():
    """Only a body whose forces need not sum to zero and whose translation no pin holds: there the
    net force comes back through the preconditioner's translation mode ~1e9 too long."""
    from growcli.mechanics.gravity import Gravity
    from growcli.mechanics.solver import net_load_unpinned
    from growcli.primitives import icosphere

    sheet = Surface.from_mesh(*disc(1.0, 0.3))
    ball = Surface.from_mesh(*icosphere(1.0, 0.5))

    def body(surf, attach=(), **material):
        att = Attachments.build(len(surf.V), list(attach)) if attach else Attachments.empty()
        return Objective(surf.topo, surf.rest_len, surf.rest_H, Material(**material), attachments=att)

    pin = ("pin", [0], None)
    plane = ("plane", [0, 1], [0.0, 0.0, 1.0])
    assert not net_load_unpinned(body(sheet))  # internal forces only
    assert not net_load_unpinned(body(ball, pressure=0.01))  # a closed mesh's pressure sums to zero
    assert not net_load_unpinned(body(sheet, pressure=0.01))  # a free sheet's load is balanced
    assert net_load_unpinned(body(ball, pressure=0.01, compression_pressure=1.0))
    assert net_load_unpinned(body(sheet, [plane], pressure=0.01))  # held by a plane only: not balanced
    assert net_load_unpinned(body(sheet, [plane], blocks={"gravity": Gravity(1e-4)}))
    assert not net_load_unpinned(body(sheet, [pin], blocks={"gravity": Gravity(1e-4)}))  # the pin holds it
    assert not net_load_unpinned(body(sheet, [pin, plane], pressure=0.01))


CUT = """\
name: cut
seed: 1
mesh: {shape: icosphere, radius: 1.0, edge: 0.15}
material: {young: 1.0, poisson: 0.3, thickness: 0.02, pressure: 0.01}
time: {duration: 1.0, step: 1.0}
solver: {max_iterations: 7}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.7, kernel: smooth, growth: {d1: 2.2, d2: 2.2, angle: 0}}
output: {formats: [ply]}
"""


def test_a_step_whose_solve_caps_is_redone_in_growth_sub_steps(tmp_path):
    """One step of strong growth on a 7-iteration cap: solved whole, a solve caps; cut into 2
    sub-steps of half the growth each, none does. The cut step grows its reference state as
    the whole step does (each sub-step takes its share of dt at the same rates, on the step's start
    shape), and the manifest says it was cut and not capped."""
    import json
    from dataclasses import replace as dc_replace

    from growcli import recipe as rc
    from growcli.cli import main
    from growcli.scene import apply_constraints, engine_config, initial_surface
    from growcli.simulate import step
    from growcli.tools.toolset import ToolSet

    path = tmp_path / "cut.yaml"
    path.write_text(CUT)
    recipe = rc.load_recipe(path)
    tools, surf = ToolSet.from_recipe(recipe, apply_constraints(recipe, initial_surface(recipe)))
    logM, dK = tools.growth_field(surf, 0.0, 1.0)
    cfg = dc_replace(engine_config(recipe), remesh=None)  # the same edges before and after
    whole, rep0 = step(surf, logM, 1.0, dc_replace(cfg, max_cuts=0), Streams(1), dK=dK)
    assert rep0.solve.stop == "max_iterations" and rep0.cuts == 0 and rep0.substeps == 1
    cut, rep = step(surf, logM, 1.0, cfg, Streams(1), dK=dK)
    assert rep.solve.stop != "max_iterations" and rep.cuts == 1 and rep.substeps == 2, rep
    assert rep.solve.iterations > rep0.solve.iterations  # the failed attempts' work is counted
    grown = cut.rest_len / surf.rest_len
    assert grown.max() > 2.0  # the spot's growth, applied
    # the same growth over the same dt: an edge's factor is the mean of its tips' expansions, which
    # is not multiplicative in dt where the tips grow at different rates (the spot's border: 0.6 %
    # there), so the halves' product matches the whole to 1e-2, and to the bit where nothing grows
    np.testing.assert_allclose(cut.rest_len, whole.rest_len, rtol=1e-2)
    still = np.isclose(whole.rest_len, surf.rest_len, rtol=0, atol=0)
    assert still.any() and (cut.rest_len[still] == surf.rest_len[still]).all()
    assert main(["run", str(path), "-o", str(tmp_path), "--quiet"]) == 0
    m = json.loads((tmp_path / "cut" / "manifest.json").read_text())
    assert m["status"] == "done"
    assert [(f["cut_steps"], f["capped_steps"]) for f in m["frames"]] == [(1, 0)]


FIRST_RIM = """\
name: first_rim
mesh: {shape: disc, radius: 1.0, edge: 0.08}
time: {duration: 1.0, step: 0.1}
tools:
  - surface: {name: rim, region: {boundary: {within: 0.2}}, growth: {d1: 1.3, d2: 1.3}}
output: {formats: [ply]}
"""


def test_a_step_whose_solve_crosses_folds_is_cut_and_a_kept_crossing_is_warned(tmp_path, monkeypatch):
    """With contact on, a solve that leaves more intersecting triangle pairs than its step started
    with fails the step as a cap does. The counter is replaced by one that reports 3 pairs after
    the whole step's solve only (the cut is then kept), or after every solve (the whole step is
    kept, counted in ``crossed_steps`` and warned): the control flow, not the counting, on test."""
    import json
    from dataclasses import replace as dc_replace

    from growcli import recipe as rc
    from growcli.cli import main
    from growcli.mechanics import contact
    from growcli.scene import apply_constraints, engine_config, initial_surface
    from growcli.simulate import step
    from growcli.tools.toolset import ToolSet

    path = tmp_path / "cut.yaml"
    path.write_text(CUT.replace("max_iterations: 7", "max_iterations: 2000") + "contact: {enabled: true}\n")
    recipe = rc.load_recipe(path)
    tools, surf = ToolSet.from_recipe(recipe, apply_constraints(recipe, initial_surface(recipe)))
    logM, dK = tools.growth_field(surf, 0.0, 1.0)
    cfg = dc_replace(engine_config(recipe), remesh=None)
    calls = []

    def once(V, F):  # the step's start, then 3 after the whole step's solve, then none
        calls.append(len(calls))
        return 3 if len(calls) == 2 else 0

    monkeypatch.setattr(contact, "count_intersections", once)
    _, rep = step(surf, logM, 1.0, cfg, Streams(1), dK=dK)
    assert len(calls) == 4 and rep.cuts == 1 and rep.substeps == 2 and rep.crossed == 0, rep
    def always(V, F):  # none at the start of the first step, 3 after every solve
        calls.append(len(calls))
        return 3 if len(calls) > 1 else 0

    calls.clear()
    monkeypatch.setattr(contact, "count_intersections", always)
    _, rep = step(surf, logM, 1.0, cfg, Streams(1), dK=dK)
    assert rep.cuts == 1 and rep.substeps == 1 and rep.crossed == 3, rep  # the half step crossed too
    calls.clear()
    assert main(["run", str(path), "-o", str(tmp_path), "--quiet"]) == 0
    m = json.loads((tmp_path / "cut" / "manifest.json").read_text())
    assert m["status"] == "done_with_warnings" and m["frames"][-1]["crossed_steps"] == 1
    assert any("passed folds through each other" in w for w in m["extra"]["warnings"])


@pytest.mark.slow
def test_a_first_try_rim_growth_disc_ends_done_on_defaults(tmp_path):
    """A new user's first recipe, written from docs/recipes.md alone: a flat disc grown in a band
    along its rim, every solver field left at its default. The flat state is a saddle the
    stability test finds (the escape), and the buckled rim settles within the default cap (before
    issue 21 one step of this recipe ended on the then 500-iteration cap)."""
    import json

    from growcli.output import meshfile
    from growcli.cli import main

    recipe = tmp_path / "first_rim.yaml"
    recipe.write_text(FIRST_RIM)
    assert main(["run", str(recipe), "-o", str(tmp_path), "--quiet", "--strict"]) == 0
    m = json.loads((tmp_path / "first_rim" / "manifest.json").read_text())
    assert m["status"] == "done"
    (frame,) = m["frames"]
    assert frame["capped_steps"] == 0 and frame["intersections"] == 0 and frame["escapes"] >= 1
    V = meshfile.read_mesh(tmp_path / "first_rim" / "first_rim.ply")[0]
    assert np.ptp(V[:, 2]) > 0.2  # the rim left the plane


def test_newton_initial_hessian_reaches_the_lbfgs_minimum_in_fewer_iterations():
    """``lbfgs_newton`` on the shell: a buckled equilibrium at the force tolerance (``lbfgs`` started
    there has nothing to do), in fewer iterations than ``lbfgs``; capped solves still report
    ``max_iterations``. (This disc is multistable under the shell, see above: the two need not end
    in the same buckled state.) Edge 0.08: at 0.12 (the bump ~3 edges wide) both methods stop on the
    energy rule at 4-5x the force tolerance under the shell's tan(θ/2) normal; at 0.08 lbfgs_newton
    reaches it in 208 iterations, lbfgs 495."""
    from growcli.mechanics.solver import NewtonPreconditioner

    surf, rest, H, V0 = centre_grown_disc(edge=0.08)
    obj = Objective(surf.topo, rest, H, Material(thickness=0.02))
    opts = dict(tol=1e-13, force_tol=1e-7, max_iterations=20000, escapes=0)
    _, ref = solve(obj, V0.copy(), SolverOptions(method="lbfgs", **opts))
    V, rep = solve(obj, V0.copy(), SolverOptions(method="lbfgs_newton", **opts))
    assert rep.stop == "force" and np.ptp(V[:, 2]) > 0.05
    assert rep.iterations < ref.iterations
    _, again = solve(obj, V, SolverOptions(method="lbfgs", **opts))
    assert again.stop == "force" and again.iterations == 0
    _, capped = solve(obj, V0.copy(), SolverOptions(method="lbfgs_newton", max_iterations=2))
    assert capped.stop == "max_iterations" and capped.iterations == 2
    P = NewtonPreconditioner(obj)
    P.refresh(V)
    assert P.hfactor is not None and P.blend is not None
