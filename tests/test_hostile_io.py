"""Hostile paths and budgets (issue 26): every OS error at an input or output path is exit 2 (the
path is wrong) or 4 (the system refused), errno and path named, never "internal error"; inputs are
read with a byte budget; sizes are refused before they are built; validation catches what setup
would refuse."""

from __future__ import annotations

import errno
import json
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from growcli.output import atomic
from growcli.cli import main
from growcli.exitcodes import Exit

from measured import run_many
from test_hostile import CPU_SECONDS, PEAK_MIB, SPHERE  # the corpus's recipe and bounds
LONG = "a" * 300  # past NAME_MAX (255) of every common file system


def _recipe(tmp_path: Path, text: str = SPHERE, name: str = "r.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _clean(r: dict) -> None:
    err = r["stderr"]
    assert "Traceback" not in err and "internal error" not in err, err
    assert r["cpu_seconds"] < CPU_SECONDS, r["cpu_seconds"]
    assert r["peak_kib"] - r["base_kib"] < PEAK_MIB * 1024, (r["peak_kib"], r["base_kib"])


def test_wrong_paths_are_usage_errors_naming_errno_and_path(tmp_path):
    recipe = _recipe(tmp_path)
    (tmp_path / "afile").write_text("a file\n")
    mesh = _recipe(tmp_path, SPHERE.replace("mesh: {shape: icosphere, radius: 1.0, edge: 0.3}",
                                            f"mesh: {{file: {LONG}.obj, edge: 0.3}}"), "m.yaml")
    cases = [
        (["run", str(recipe), "-o", str(tmp_path / "afile")], f"Not a directory (ENOTDIR) at {tmp_path / 'afile'}"),
        (["run", str(recipe), "-o", str(tmp_path / "afile" / "sub")], f"(ENOTDIR) at {tmp_path / 'afile' / 'sub'}"),
        (["run", str(recipe), "-o", str(tmp_path / LONG)], f"File name too long (ENAMETOOLONG) at {tmp_path / LONG}"),
        (["run", str(mesh), "-o", str(tmp_path / "o")], f"{mesh}:2:14: mesh.file: mesh file: File name too long "
                                                          f"(ENAMETOOLONG) at {tmp_path / LONG}.obj"),
        (["validate", str(tmp_path / LONG)], "cannot read the recipe: File name too long (ENAMETOOLONG)"),
        (["validate", str(tmp_path)], f"cannot read the recipe: Is a directory (EISDIR) at {tmp_path}"),
        (["batch", str(recipe), "-o", str(tmp_path / "afile")], f"(ENOTDIR) at {tmp_path / 'afile'}"),
    ]
    for r, (argv, want) in zip(run_many([a for a, _ in cases]), cases):
        assert r["code"] == Exit.USAGE and want in r["stderr"], (argv[:2], r["stderr"])
        _clean(r)
    assert not (tmp_path / "o").exists()
    assert (tmp_path / "afile").read_text() == "a file\n"


def test_a_texture_name_too_long_is_refused_at_its_field(tmp_path):
    from growcli.recipe import RecipeError, load_recipe

    text = SPHERE.replace("growth: {d1: 1.5, d2: 1.5}}", "growth: {d1: 1.5, d2: 1.5}}\n"
                          f"  - surface: {{name: s, region: {{all: true}}, texture: {{file: {LONG}.png, channels: {{d1: r, d2: r}}}}}}")
    with pytest.raises(RecipeError) as e:
        load_recipe(_recipe(tmp_path, text))
    msg = str(e.value)
    assert "(ENAMETOOLONG) at " in msg and "internal error" not in msg, msg


def test_a_full_disk_names_the_path(tmp_path, monkeypatch, capsys):
    """A write() that meets the full disk raises ENOSPC without a file name: the path is added."""
    out = tmp_path / "o"
    real = os.fsync

    def full(fd):
        if os.readlink(f"/proc/self/fd/{fd}").startswith(str(out / "hostile" / "frames")):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)

    monkeypatch.setattr(os, "fsync", full)
    assert main(["run", str(_recipe(tmp_path)), "-o", str(out), "--quiet"]) == Exit.SYSTEM
    err = capsys.readouterr().err
    assert f"the disk is full (ENOSPC) at {out / 'hostile' / 'frames' / 'hostile.0001.ply'}" in err, err
    assert [p for p in out.rglob(".*") if atomic.is_temp(p)] == []


def test_a_device_as_recipe_stops_at_the_budget_while_reading(tmp_path):
    """Memory bounded by the kernel (RLIMIT_AS): a read that did not stop would die, not pass. The
    six commands share one capped child (one interpreter start, not six)."""
    limit = 2 << 30  # the interpreter and its libraries map ~1.3 GiB of address space

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    commands = [[command, device] + (["-o", str(tmp_path / "o")] if command != "validate" else [])
                for device in ("/dev/zero", "/dev/urandom") for command in ("validate", "run", "batch")]
    for argv, r in zip(commands, run_many(commands, preexec_fn=cap)):
        device = argv[1]
        assert r["code"] == Exit.USAGE, (argv, r["stderr"])
        assert f"{device}:1:1: the recipe is over its size limit (at most 1,048,576 bytes" in r["stderr"], r
        _clean(r)
    assert not (tmp_path / "o").exists()


def test_a_fifo_recipe_is_read_once_with_the_budget(tmp_path):
    fifo = tmp_path / "r.fifo"
    os.mkfifo(fifo)
    child = subprocess.Popen([sys.executable, "-m", "growcli", "batch", str(fifo), "--dry-run"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    with open(fifo, "w") as f:  # a writer that gives the recipe once, then closes
        f.write(SPHERE)
    out, err = child.communicate(timeout=120)
    assert child.returncode == Exit.OK, err
    assert "batch hostile: 1 variants" in out



# --------------------------------------------------------------------------------------------
# Budgets before allocation
# --------------------------------------------------------------------------------------------

LEAFY = SPHERE + """\
rules:
  productions:
    - {match: tip, leaf: {distance: 0.3, length: 3, width: 3}}
limits: {max_vertices: 250}
"""


def test_a_blade_that_would_overflow_the_vertex_budget_is_refused_before_it_is_built(tmp_path, capsys):
    """Validation passes it (121 vertices alone, under 250), the mesh it joins does not (162 + 121)."""
    out = tmp_path / "o"
    assert main(["run", str(_recipe(tmp_path, LEAFY)), "-o", str(out), "--quiet"]) == Exit.FAILED
    err = capsys.readouterr().err
    assert "rules.productions.0.leaf on 'tip' at t=0.1: a blade of 3 x 3 at edge 0.3 takes up to 121 vertices, " \
           "over limits.max_vertices = 250 with the 162 already there" in err, err
    m = json.loads((out / "hostile" / "manifest.json").read_text())
    assert m["status"] == "failed" and "limits.max_vertices = 250" in m["reason"]


def test_the_time_budget_is_checked_inside_the_solver_loop(tmp_path, monkeypatch, capsys):
    """Every energy evaluation made to cost 0.25 s of a simulated clock: one step's solve alone would
    take minutes of it; a 2 s budget stops the run within one iteration of running out, inside the
    solve. The clock is the one the budget reads (time.perf_counter), advanced by the evaluations
    only, so the check counts evaluations and holds whatever the machine's load."""
    from growcli.mechanics.objective import Objective

    real = Objective.__call__
    clock = {"t": 1000.0, "evaluations": 0, "over": None}
    deadline = clock["t"] + 2

    def costly(self, X):
        clock["t"] += 0.25  # exact in binary: the ninth evaluation is the first past the deadline
        clock["evaluations"] += 1
        if clock["over"] is None and clock["t"] > deadline:
            clock["over"] = clock["evaluations"]  # the budget ran out at this evaluation
        return real(self, X)

    monkeypatch.setattr(Objective, "__call__", costly)
    monkeypatch.setattr(time, "perf_counter", lambda: clock["t"])
    text = SPHERE.replace("time: {duration: 0.4, step: 0.1, frames: {count: 2}}", "time: {duration: 0.1, step: 0.1}")
    text += "solver: {tolerance: 1e-16, force_tolerance: 1e-16, max_iterations: 100000, substeps: 1}\n"
    text += "limits: {max_seconds: 2}\n"
    assert main(["run", str(_recipe(tmp_path, text)), "-o", str(tmp_path / "o"), "--quiet"]) == Exit.FAILED
    monkeypatch.undo()
    err = capsys.readouterr().err
    assert re.search(r"time budget exceeded inside the solve \(limits.max_seconds\), at iteration \d+, at step 1 of 1 "
                     r"\(t=0.1\)", err), err
    # 8 evaluations spend the budget; after that, at most the rest of one iteration's line search
    assert clock["over"] == 9 and clock["evaluations"] - clock["over"] <= 30, clock


def test_remeshing_stops_at_its_budgets_between_passes():
    from growcli.mesh import OverBudget, edge_lengths
    from growcli.primitives import make_primitive
    from growcli.remeshing.remesh import remesh
    from growcli.mesh import build_topology

    V, F = make_primitive("icosphere", radius=1.0, edge=0.5)
    E = build_topology(F, len(V)).E
    rest = edge_lengths(V, E)
    H = np.zeros(len(V))
    with pytest.raises(OverBudget, match=r"time budget exceeded inside remeshing \(limits.max_seconds\), before pass 1"):
        remesh(V, F, rest, H, 0.05, deadline=time.perf_counter() - 1.0)
    with pytest.raises(OverBudget, match=r"vertex budget exceeded inside remeshing: \d[\d,]* vertices before pass "):
        remesh(V, F, rest, H, 0.05, max_vertices=100)
    assert len(remesh(V, F, rest, H, 0.5, max_vertices=10_000).V) > 0  # within budget: as before


def test_a_lod_that_keeps_no_triangle_of_the_final_mesh_fails_before_any_final_file(tmp_path, capsys):
    """A file mesh's size is known only at setup, the final mesh's only at the end: refused there,
    before the final meshes are written (no final mesh beside a failed manifest)."""
    from growcli.output import meshfile
    from growcli.primitives import make_primitive

    V, F = make_primitive("icosphere", radius=1.0, edge=0.9)  # 20 triangles
    meshfile.write_mesh(tmp_path / "ball.ply", V, F)
    text = ("name: lod\nmesh: {file: ball.ply, edge: 0.9}\ntime: {duration: 0.1, step: 0.1}\n"
            "remesh: {enabled: false}\noutput: {lod: [0.5, 0.1]}\n")
    out = tmp_path / "o"
    assert main(["run", str(_recipe(tmp_path, text)), "-o", str(out), "--quiet"]) == Exit.FAILED
    err = capsys.readouterr().err
    assert "output.lod.1: on the final mesh: 0.1 of 20 triangles keeps 2, fewer than the 4 a mesh needs" in err, err
    assert "internal error" not in err
    assert sorted(p.name for p in (out / "lod").iterdir()) == ["checkpoint.npz", "frames", "manifest.json"]


def test_a_vanishing_leaf_blade_is_no_internal_error_and_its_stalls_are_reported(tmp_path, capsys):
    """A 1e-6 blade: its faces are flat to round-off, which the heat method once refused with a
    LinAlgError (then a named divergence, the next test); they now drop out of it
    (growcli/geodesic.py), and what the blade does to the run is reported, not passed as success.
    Since seat keeps a base row's spacing (growcli/tools/leaves.py) the speck's base points stay
    1e-6 apart instead of landing on one point, and a factorisation refuses the mesh at step 2: a
    named divergence (before: 1 then 2 stalled steps, done_with_warnings)."""
    text = SPHERE + "rules:\n  productions:\n    - {match: tip, leaf: {distance: 0.3, length: 1e-6, width: 1e-6}}\n"
    out = tmp_path / "o"
    main(["run", str(_recipe(tmp_path, text)), "-o", str(out), "--quiet"])
    err = capsys.readouterr().err
    m = json.loads((out / "hostile" / "manifest.json").read_text())
    assert "internal error" not in err, err
    # measured: diverged at step 2 of 4, the LinAlgError named, the mesh said to have degenerated
    assert m["status"] == "failed" and "diverged at step 2" in err and "LinAlgError" in err, (m["status"], err)
    assert "degenerated" in m["reason"], m["reason"]


def test_a_linalg_error_in_the_growth_field_is_a_named_divergence(tmp_path, monkeypatch):
    """A factorisation the growth field cannot make (the heat method's) ends the run as a divergence
    named with its step and cause, not an internal error."""
    import growcli.geodesic

    def refuse(*a, **k):
        raise np.linalg.LinAlgError("Cholesky factorisation: Matrix is not positive definite!")

    text = SPHERE + "rules:\n  productions:\n    - {match: tip, leaf: {distance: 0.3, length: 0.2, width: 0.1}}\n"
    out = tmp_path / "o"
    monkeypatch.setattr(growcli.geodesic.HeatSolver, "__init__", refuse)
    assert main(["run", str(_recipe(tmp_path, text)), "-o", str(out), "--quiet"]) == Exit.FAILED
    reason = json.loads((out / "hostile" / "manifest.json").read_text())["reason"]
    assert re.match(r"diverged at step \d+ of 4 \(t=0\.\d\): LinAlgError: ", reason), reason
