"""A new energy term plugs in with one module and one registry line (tests/body_force.py): the
objective sums it, the solver asks it whether it follows the shape and whether its forces sum to
zero, and the recipe gets its block, through `validate`, `run`, the checkpoint and `--resume`."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import body_force
from fd import fd_gradient
from growcli.mechanics import registry
from growcli.mechanics.constraints import Attachments
from growcli.mechanics.objective import Material, Objective
from growcli.mechanics.solver import SolverOptions, net_load_unpinned, solve
from growcli.mesh import build_topology, edge_lengths
from growcli.primitives import rectangle

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def registered(monkeypatch):
    monkeypatch.setattr(registry, "TERMS", list(registry.TERMS))
    body_force.register()


def strip(length=1.0, width=0.1, edge=0.025):
    V, F = rectangle(length, width, edge)
    V[:, 0] += length / 2  # x in [0, length]
    topo = build_topology(F, len(V))
    return V, topo, edge_lengths(V, topo.E)


def test_the_new_term_is_summed_and_its_gradient_is_its_energys(registered):
    V, topo, rest = strip()
    mat = Material(thickness=0.01, blocks={"body_force": body_force.BodyForce((0.0, 1e-3, -2e-3))})
    obj = Objective(topo, rest, np.zeros(len(V)), mat)
    assert [t.name for t in obj.energy_terms] == ["membrane", "bending", "body_force"]
    obj.linearise(V)
    X = V + 0.01 * np.random.default_rng(0).standard_normal(V.shape)
    term = obj.energy_terms[-1]
    G = np.zeros_like(X)
    term.energy(X, G)
    assert np.abs(G - fd_gradient(lambda Y: term.energy(Y, None), X, 1e-6)).max() < 1e-9
    assert np.allclose(-G.sum(axis=0), 1e-3 * 0.1 * np.array([0.0, 1.0, -2.0]))  # force per area x area
    assert obj.terms(X)["loads"] == obj.terms(X)["body_force"]


def test_a_block_no_term_declares_is_refused():
    with pytest.raises(ValueError, match="body_force"):
        Material(blocks={"body_force": body_force.BodyForce((0.0, 0.0, 1.0))})


def test_the_solver_asks_the_term_about_its_net_force(registered):
    """A strip hanging from its pinned top under the new force stretches by ``f L² / (2 Y t)``, as
    under the weight; unpinned, the solver sees a net force it must limit the first step for."""
    L, t, f = 1.0, 0.01, 2e-5
    V, topo, rest = strip(L)
    mat = Material(thickness=t, blocks={"body_force": body_force.BodyForce((-f, 0.0, 0.0))})
    top = np.flatnonzero(V[:, 0] > L - 1e-9)
    held = Objective(topo, rest, np.zeros(len(V)), mat, attachments=Attachments.build(len(V), [("pin", top, None)]))
    free = Objective(topo, rest, np.zeros(len(V)), mat)
    assert net_load_unpinned(free) and not net_load_unpinned(held)
    X, rep = solve(held, V.copy(), SolverOptions(max_iterations=5000, force_tol=1e-12, tol=1e-15))
    assert rep.stop != "max_iterations"
    bottom = V[:, 0] < 1e-9
    assert float((V[bottom, 0] - X[bottom, 0]).mean()) == pytest.approx(f * L**2 / (2 * t), rel=0.01)


def test_a_term_that_follows_the_shape_gets_sub_steps(registered, monkeypatch):
    """Declaring ``follows_shape`` is all it takes for the solver to re-linearise the term per sub-step."""
    calls = []
    monkeypatch.setattr(body_force.BodyForceTerm, "linearise", lambda self, V: calls.append(V.copy()))
    V, topo, rest = strip()
    mat = Material(thickness=0.01, blocks={"body_force": body_force.BodyForce((0.0, 0.0, -1e-5))})
    pins = Attachments.build(len(V), [("pin", np.flatnonzero(V[:, 0] < 1e-9), None)])
    options = SolverOptions(substeps=3, escapes=0)
    solve(Objective(topo, rest, np.zeros(len(V)), mat, attachments=pins), V.copy(), options)
    assert len(calls) == 1  # a linear load: one linearisation
    monkeypatch.setattr(body_force.BodyForceTerm, "follows_shape", True)
    calls.clear()
    solve(Objective(topo, rest, np.zeros(len(V)), mat, attachments=pins), V.copy(), options)
    assert len(calls) == 3


DRAPE = """\
name: drape
mesh: {shape: rectangle, width: 1.6, height: 1.6, edge: 0.2}
material:
  thickness: 0.01
  body_force: {force: [0, 0, -2.0e-4]}
time: {duration: 0.4, step: 0.2, frames: {every: 0.2}}
solver: {perturbation: 1.0e-3, max_iterations: 6000}
colliders: [{box: {center: [0, 0, -0.31], size: [1.0, 1.0, 0.6]}}]
"""


def _growcli(*args, plugin=True, kill=False):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests")]))
    env.pop("GROWCLI_KILL_AFTER_CHECKPOINT", None)
    if kill:
        env["GROWCLI_KILL_AFTER_CHECKPOINT"] = "1"
    entry = [str(ROOT / "tests" / "body_force.py")] if plugin else ["-m", "growcli.cli"]
    return subprocess.run([sys.executable, *entry, *args], env=env, capture_output=True, text=True, cwd=ROOT)


@pytest.mark.slow
def test_the_new_term_runs_through_validate_run_checkpoint_and_resume(tmp_path):
    """Unpinned, the sheet falls onto the box under the new force and rests there (the solver's
    drift limit, as for the weight); an interrupted run resumes to the same bytes."""
    import trimesh

    path = tmp_path / "drape.yaml"
    path.write_text(DRAPE)
    bad = tmp_path / "bad.yaml"
    bad.write_text(DRAPE.replace("[0, 0, -2.0e-4]", "[0, -2.0e-4]"))
    assert _growcli("validate", str(path)).returncode == 0
    p = _growcli("validate", str(bad))
    assert p.returncode == 2 and f"{bad}:5" in p.stderr and "material.body_force.force" in p.stderr, p.stderr
    p = _growcli("validate", str(path), plugin=False)  # without the registry line, no such block
    assert p.returncode == 2 and "body_force" in p.stderr and "Traceback" not in p.stderr, p.stderr
    full, part = tmp_path / "full", tmp_path / "part"
    p = _growcli("run", str(path), "-o", str(full), "--quiet", "--strict")
    assert p.returncode == 0, p.stderr
    assert _growcli("run", str(path), "-o", str(part), "--quiet", kill=True).returncode == 130
    assert not (part / "drape" / "drape.ply").exists() and (part / "drape" / "checkpoint.npz").exists()
    p = _growcli("run", str(path), "-o", str(part), "--quiet", "--resume")
    assert p.returncode == 0, p.stderr
    for name in ("drape.ply", "frames/drape.0001.ply", "frames/drape.0002.ply"):
        assert (part / "drape" / name).read_bytes() == (full / "drape" / name).read_bytes(), name
    V = np.asarray(trimesh.load(full / "drape" / "drape.ply", process=False).vertices)
    centre = (np.abs(V[:, 0]) < 0.3) & (np.abs(V[:, 1]) < 0.3)
    assert np.abs(V[centre, 2] + 0.01).max() < 0.02  # fell onto the box top (z = -0.01) and rests there
    corners = (np.abs(V[:, 0]) > 0.7) & (np.abs(V[:, 1]) > 0.7)
    assert V[corners, 2].max() < -0.1  # and hangs over its edges
