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


FLOOR = """\
name: floor
mesh: {shape: rectangle, width: 1.0, height: 1.0, edge: 0.2}
material:
  thickness: 0.01
  body_force: {force: [0, 0, -2.0e-4]}
time: {duration: 0.2, step: 0.1, frames: {every: 0.1}}
colliders: [{plane: {point: [0, 0, -0.05], normal: [0, 0, 1]}}]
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
    """Unpinned, the sheet falls onto the floor under the new force and rests there: the solver's
    drift limit on a net force, with no solver edit, treats it exactly as the built-in weight of the
    same size (the same vertices, bit for bit); an interrupted run resumes to the same bytes. (Its
    second step, already at rest, ends stalled, a warning, as the weight's twin run does.)"""
    import trimesh

    from growcli.cli import main

    path = tmp_path / "floor.yaml"
    path.write_text(FLOOR)
    bad = tmp_path / "bad.yaml"
    bad.write_text(FLOOR.replace("[0, 0, -2.0e-4]", "[0, -2.0e-4]"))
    assert _growcli("validate", str(path)).returncode == 0
    p = _growcli("validate", str(bad))
    assert p.returncode == 2 and f"{bad}:5" in p.stderr and "material.body_force.force" in p.stderr, p.stderr
    p = _growcli("validate", str(path), plugin=False)  # without the registry line, no such block
    assert p.returncode == 2 and "body_force" in p.stderr and "Traceback" not in p.stderr, p.stderr
    full, part, twin = tmp_path / "full", tmp_path / "part", tmp_path / "twin"
    p = _growcli("run", str(path), "-o", str(full), "--quiet")
    assert p.returncode == 0, p.stderr
    assert _growcli("run", str(path), "-o", str(part), "--quiet", kill=True).returncode == 130
    assert not (part / "floor" / "floor.ply").exists() and (part / "floor" / "checkpoint.npz").exists()
    p = _growcli("run", str(path), "-o", str(part), "--quiet", "--resume")
    assert p.returncode == 0, p.stderr
    for name in ("floor.ply", "frames/floor.0001.ply", "frames/floor.0002.ply"):
        assert (part / "floor" / name).read_bytes() == (full / "floor" / name).read_bytes(), name
    weighed = tmp_path / "weighed.yaml"
    weighed.write_text(FLOOR.replace("body_force: {force: [0, 0, -2.0e-4]}", "gravity: {weight: 2.0e-4}"))
    assert main(["run", str(weighed), "-o", str(twin), "--quiet"]) == 0
    for name in ("floor.ply", "frames/floor.0001.ply"):
        V, W = (np.asarray(trimesh.load(d / "floor" / name, process=False).vertices) for d in (full, twin))
        assert V.tobytes() == W.tobytes(), name
    assert np.abs(V[:, 2] + 0.05).max() < 1e-3  # fell 5 cm onto the floor and lies on it
