"""`growcli run` end to end: promised files, manifest schema, resume, determinism, failures."""

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from growcli.output import state as io

from growcli.output import meshfile

from growcli.output import atomic
from growcli.cli import main
from resume import interrupted_after_first_checkpoint

RECIPE = """\
name: tiny
seed: {seed}
mesh: {{shape: icosphere, radius: 1.0, edge: 0.35}}
material: {{thickness: 0.03, pressure: 0.01}}
time: {{duration: 0.8, step: 0.2, frames: {{every: 0.4}}}}
tools:
  - spot: {{name: tip, at: {{apex: [0, 0, 1]}}, radius: 0.9, kernel: smooth, growth: {{d1: 1.6, d2: 1.6}}}}
events:
  - {{at: 0.4, split: {{tool: tip, into: 2, spread: 0.3}}}}
output: {{formats: [ply, obj, glb, stl], attributes: [growth, strain, age, rest_ratio], lod: [0.5],
          preview: {{size: 64}}}}
"""


def write_recipe(tmp_path, seed=3, **subs):
    text = RECIPE.format(seed=seed)
    for k, v in subs.items():
        text = text.replace(k, v)
    p = tmp_path / f"tiny{seed}.yaml"
    p.write_text(text)
    return p


def run(recipe, out, *extra):
    return main(["run", str(recipe), "-o", str(out), "--quiet", *extra])


def mesh_bytes(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.suffix in (".ply", ".obj", ".glb", ".stl", ".png")}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    recipe = write_recipe(tmp)
    assert run(recipe, tmp / "out") == 0
    return recipe, tmp / "out" / "tiny"


def test_run_writes_every_promised_file(finished):
    _, d = finished
    for name in ["manifest.json", "tiny.ply", "tiny.obj", "tiny.glb", "tiny.stl", "tiny.png", "tiny_LOD1.ply",
                 "frames/tiny.0001.ply", "frames/tiny.0002.ply", "checkpoint.npz"]:
        assert (d / name).is_file(), name
    V, F, attrs = meshfile.read_mesh(d / "tiny.ply")
    assert set(attrs) == {"growth", "strain", "age", "rest_ratio"}
    # age is the time since each point was made: 0.8 for the initial vertices, less for later ones
    assert attrs["age"].max() == pytest.approx(0.8) and attrs["age"].min() >= 0.0
    assert np.unique(np.round(attrs["age"], 6)).size > 1
    assert attrs["growth"].max() > 0.1  # the spot grew
    assert np.linalg.norm(V, axis=1).max() > 1.1


def test_manifest_is_valid_and_complete(finished):
    recipe, d = finished
    m = json.loads((d / "manifest.json").read_text())
    assert io.validate_manifest(m) == []
    assert m["status"] == "done" and m["final"] == "tiny.ply" and m["seed"] == 3
    import hashlib

    assert m["recipe_sha256"] == hashlib.sha256(recipe.read_bytes()).hexdigest()
    assert [f["index"] for f in m["frames"]] == [1, 2]
    assert [f["time"] for f in m["frames"]] == pytest.approx([0.4, 0.8])
    for f in m["frames"]:
        assert f["iterations"] > 0 and f["vertices"] > 0 and f["stop"] in ("force", "energy", "stalled", "max_iterations")
        assert f["intersections"] == 0 and f["min_angle_deg"] > 20 and 5 <= f["max_valence"] <= 9
    assert m["parameters"]["mesh"]["edge"] == 0.35
    (split,) = m["extra"]["events"]  # the recipe's one event fired once, as recorded
    assert split["event"] == "split" and split["tool"] == "tip" and split["t"] == pytest.approx(0.4)
    assert len(split["children"]) == 2


def test_same_seed_identical_other_seed_differs(finished, tmp_path):
    recipe, d = finished
    assert run(recipe, tmp_path / "again") == 0
    assert mesh_bytes(tmp_path / "again" / "tiny") == mesh_bytes(d)
    other = write_recipe(tmp_path, seed=4)
    assert run(other, tmp_path / "other") == 0
    assert (tmp_path / "other" / "tiny" / "tiny.ply").read_bytes() != (d / "tiny.ply").read_bytes()


def test_killed_then_resumed_equals_uninterrupted(finished, tmp_path, monkeypatch):
    recipe, d = finished
    interrupted_after_first_checkpoint(recipe, tmp_path / "k", monkeypatch)
    part = tmp_path / "k" / "tiny"
    m = json.loads((part / "manifest.json").read_text())
    assert m["status"] == "interrupted" and "SIGINT" in m["reason"] and io.validate_manifest(m) == []
    assert not (part / "tiny.ply").exists()
    assert run(recipe, tmp_path / "k", "--resume") == 0
    assert mesh_bytes(part) == mesh_bytes(d)
    m = json.loads((part / "manifest.json").read_text())
    assert m["status"] == "done" and [f["index"] for f in m["frames"]] == [1, 2]


def test_resume_removes_the_killed_writes_temporaries_and_only_those(finished, tmp_path, monkeypatch):
    import tempfile

    recipe, d = finished
    interrupted_after_first_checkpoint(recipe, tmp_path / "k", monkeypatch)
    part = tmp_path / "k" / "tiny"
    # What a SIGKILL inside atomic_write leaves: its temporary, named as atomic_write names it.
    for final in (part / "frames" / "tiny.0002.ply", part / "checkpoint.npz", part / "tiny.png"):
        fd, _ = tempfile.mkstemp(prefix=f".{final.name}.", suffix=f".tmp{final.suffix}", dir=final.parent)
        os.close(fd)
    assert len(list(part.rglob(".*.tmp*"))) == 3
    assert run(recipe, tmp_path / "k", "--resume") == 0

    def listing(folder):
        return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))

    assert listing(part) == listing(d)
    (part / ".notes.tmp").write_text("not growcli's")  # a look-alike the user made stays
    assert atomic.remove_temps(part) == [] and (part / ".notes.tmp").exists()


def test_resume_refuses_a_changed_recipe_or_a_finished_run(finished, tmp_path, capsys):
    recipe, d = finished
    assert run(recipe, d.parent, "--resume") == 2
    assert "already complete" in capsys.readouterr().err
    changed = write_recipe(tmp_path, **{"edge: 0.35": "edge: 0.4"})
    assert run(changed, d.parent, "--resume") == 2


def test_vertex_budget_fails_cleanly_keeping_frames(tmp_path, capsys):
    recipe = write_recipe(tmp_path, **{"output:": "limits: {max_vertices: 100}\noutput:"})
    assert run(recipe, tmp_path / "o") == 1
    m = json.loads((tmp_path / "o" / "tiny" / "manifest.json").read_text())
    assert m["status"] == "failed" and "vertex budget" in m["reason"]
    assert "vertex budget" in capsys.readouterr().err


def test_frames_option_writes_only_those_frames(tmp_path):
    recipe = write_recipe(tmp_path)
    assert run(recipe, tmp_path / "f", "--frames", "2") == 0
    d = tmp_path / "f" / "tiny"
    assert not (d / "frames" / "tiny.0001.ply").exists() and (d / "frames" / "tiny.0002.ply").exists()


def test_rerun_sets_the_earlier_run_aside(finished, tmp_path):
    recipe, _ = finished
    assert run(recipe, tmp_path / "r") == 0
    first = (tmp_path / "r" / "tiny" / "tiny.ply").read_bytes()
    assert run(recipe, tmp_path / "r") == 0
    assert (tmp_path / "r" / "tiny.previous" / "tiny.ply").read_bytes() == first


@pytest.mark.parametrize("where", ["tiny", "tiny.previous"])
def test_a_folder_that_is_not_an_earlier_run_is_never_moved_or_deleted(tmp_path, capsys, where):
    recipe = write_recipe(tmp_path)
    out = tmp_path / "o"
    assert run(recipe, out) == 0  # a real earlier run in o/tiny
    mine = out / where
    if where == "tiny":
        shutil.rmtree(mine)
    mine.mkdir()
    (mine / "notes.txt").write_text("the user's own")
    before = sorted(str(p.relative_to(out)) for p in out.rglob("*"))
    assert run(recipe, out) == 2
    err = capsys.readouterr().err
    assert f"{mine} is not an earlier growcli run of 'tiny'" in err and "Traceback" not in err
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*")) == before
    assert (mine / "notes.txt").read_text() == "the user's own"


def test_a_recipe_file_name_that_is_not_utf8_runs_and_resumes(tmp_path):
    src = write_recipe(tmp_path)
    odd = Path(os.fsdecode(os.fsencode(str(tmp_path)) + b"/odd\xffname.yaml"))
    odd.write_bytes(src.read_bytes())
    assert run(odd, tmp_path / "o") == 0
    m = json.loads((tmp_path / "o" / "tiny" / "manifest.json").read_text(encoding="utf-8"))
    assert m["recipe_path"].endswith("odd\ufffdname.yaml") and m["status"] == "done"
    # A real process: Python's own stderr escapes what the file name cannot encode.
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "growcli", "run", str(odd), "-o", str(tmp_path / "o"), "--resume"]
    done = subprocess.run(cmd, capture_output=True)
    assert done.returncode == 2 and b"already complete" in done.stderr and b"Traceback" not in done.stderr


def test_a_mesh_over_the_vertex_budget_is_refused_before_it_is_built(tmp_path):
    """edge 0.0015 on a unit sphere is 6.5M vertices: refused at its line, in bounded time and memory."""
    from measured import run_cli

    recipe = write_recipe(tmp_path, **{"edge: 0.35": "edge: 0.0015"})
    done, rss = run_cli("run", str(recipe), "-o", str(tmp_path / "o"))
    assert done.returncode == 2 and done.cpu_seconds < 60, done.cpu_seconds  # CPU time: the same under load
    assert f"{recipe}:3:45: mesh.edge: edge 0.0015 makes 6,448,092 vertices" in done.stderr
    assert "limits.max_vertices" in done.stderr and "Traceback" not in done.stderr
    assert 0 < rss < 400 * 1024  # KiB: no mesh was built (6.4 M vertices would be gigabytes)
    assert not (tmp_path / "o").exists()


def test_json_log_format(tmp_path, capsys):
    recipe = write_recipe(tmp_path)
    assert main(["run", str(recipe), "-o", str(tmp_path / "j"), "--log-format", "json"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().err.strip().splitlines()]
    kinds = [x["event"] for x in lines]
    assert kinds.count("step") == 4 and kinds.count("frame") == 2 and kinds[-1] == "done"


def test_sigkilled_process_resumes_byte_identical(finished, tmp_path):
    """A real kill: the run process gets SIGKILL right after its first checkpoint, then --resume."""
    import signal
    import subprocess
    import sys

    import held

    recipe, d = finished
    args = ["run", str(recipe), "--quiet", "-o", str(tmp_path / "killed")]
    proc = held.start(*args, at="checkpoint.npz", env={"OMP_NUM_THREADS": "1"})
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    part = tmp_path / "killed" / "tiny"
    assert not (part / "tiny.ply").exists()
    done = subprocess.run([sys.executable, "-m", "growcli", *args, "--resume"], env={**os.environ, "OMP_NUM_THREADS": "1"},
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert mesh_bytes(part) == mesh_bytes(d)


def test_engine_error_marks_the_manifest_failed(tmp_path, monkeypatch):
    import growcli.run as run_mod

    def broken_step(*a, **k):
        raise FloatingPointError("simulated engine fault")

    monkeypatch.setattr(run_mod, "step", broken_step)
    monkeypatch.delenv("GROWCLI_DEBUG", raising=False)
    assert run(write_recipe(tmp_path), tmp_path / "e") == 1  # the CLI reports an internal error
    m = json.loads((tmp_path / "e" / "tiny" / "manifest.json").read_text())
    assert m["status"] == "failed" and "simulated engine fault" in m["reason"]


def test_a_painted_value_gone_bad_mid_run_fails_the_run_with_its_reason(tmp_path, monkeypatch, capsys):
    """A procedural field can only fail mid-run at a vertex remeshing made (setup checks the
    initial mesh at every step): the run fails with the field's message, not an internal error."""
    from growcli.tools.toolset import ToolSet

    def bad(self, surface, t, dt):
        raise ValueError("tools.0.surface.field.d1: d1 is -1 at vertex 7")

    monkeypatch.setattr(ToolSet, "growth_field", bad)
    assert run(write_recipe(tmp_path), tmp_path / "b") == 1
    m = json.loads((tmp_path / "b" / "tiny" / "manifest.json").read_text())
    assert m["status"] == "failed" and m["reason"].endswith("d1 is -1 at vertex 7")
    assert "internal error" not in capsys.readouterr().err


CONSTRAINED = """\
name: sheet
seed: 2
mesh: {shape: disc, radius: 1.0, edge: 0.2}
material: {thickness: 0.02, pressure: -0.002}
time: {duration: 0.6, step: 0.2}
tools:
  - spot: {name: c, at: {point: [0, 0, 0]}, radius: 0.8, kernel: smooth, growth: {d1: 1.5, d2: 1.5}}
constraints:
  - pin: {select: {boundary: {within: 0.05}}}
  - plane: {select: {vertex: 0}, normal: [1, 0, 0]}
colliders:
  - sphere: {center: [0, 0, -0.55], radius: 0.5}
contact: {enabled: true}
remesh: {enabled: false}
"""


def test_constraints_colliders_and_contact_from_a_recipe(tmp_path):
    """Pinned rim holds, the centre vertex stays in its plane, nothing ends inside the collider."""
    from growcli.primitives import disc

    p = tmp_path / "sheet.yaml"
    p.write_text(CONSTRAINED)
    assert run(p, tmp_path / "c") == 0
    V, F, _ = meshfile.read_mesh(tmp_path / "c" / "sheet" / "sheet.ply")
    V0, _ = disc(1.0, 0.2)
    rim = np.linalg.norm(V0[:, :2], axis=1) > 1.0 - 0.05 - 1e-9
    np.testing.assert_allclose(V[rim], V0[rim], atol=1e-6)  # float32 PLY precision
    assert abs(V[0, 0] - V0[0, 0]) < 1e-6
    assert np.linalg.norm(V - [0, 0, -0.55], axis=1).min() >= 0.5 - 1e-6
    assert np.ptp(V[:, 2]) > 0.02  # the pinned, grown sheet had to leave the plane


def test_a_mesh_starting_inside_a_collider_is_refused(tmp_path, capsys):
    p = tmp_path / "inside.yaml"
    p.write_text(CONSTRAINED.replace("sphere: {center: [0, 0, -0.55], radius: 0.5}",
                                     "capsule: {a: [0, 0, -1], b: [0, 0, 1], radius: 0.3}"))
    assert run(p, tmp_path / "i") == 2
    err = capsys.readouterr().err
    assert "colliders.0.capsule:" in err and "start inside it" in err and "Traceback" not in err
    assert not (tmp_path / "i" / "sheet").exists()  # refused before anything was written


FREE_CAP = """\
name: sheet
seed: {seed}
mesh: {{file: cap.ply, edge: 0.2}}
material: {{thickness: 0.02, pressure: 0.002}}
time: {{duration: 0.6, step: 0.2}}
tools:
  - spot: {{name: c, at: {{point: [0, 0, 1]}}, radius: 0.8, kernel: smooth, growth: {{d1: 1.5, d2: 1.5}}}}
"""


def test_pressure_on_a_free_open_sheet_is_balanced(tmp_path):
    """Nothing holds the sheet, so its follower load is balanced (growcli/mechanics/pressure.py):
    the growing dome settles where it is instead of being carried away by the net force (unbalanced,
    the load's net force on this cap, p times its projected area, blows the run up).

    The sheet is a spherical cap (57 degrees of a unit sphere) inflated from inside with a growing
    spot at its pole: a curved shell under internal pressure has one equilibrium, so the result does
    not hang on round-off (a flat disc has mirror buckles and self-intersecting lower states, and its
    solve picked one by the last bits of a kernel). Two seeds, so two perturbations, must agree."""
    from growcli.output.meshfile import write_mesh
    from growcli.mechanics.contact import count_intersections
    from growcli.primitives import disc

    V, F = disc(1.0, 0.2)
    theta, phi = np.linalg.norm(V[:, :2], axis=1), np.arctan2(V[:, 1], V[:, 0])
    C = np.c_[np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)]
    write_mesh(tmp_path / "cap.ply", C, F)
    finals = []
    for seed in (2, 5):
        p = tmp_path / f"free{seed}.yaml"
        p.write_text(FREE_CAP.format(seed=seed))
        assert run(p, tmp_path / f"f{seed}") == 0
        m = json.loads((tmp_path / f"f{seed}" / "sheet" / "manifest.json").read_text())
        assert m["status"] == "done"
        W, G, _ = meshfile.read_mesh(tmp_path / f"f{seed}" / "sheet" / "sheet.ply")
        assert np.abs(W.mean(axis=0) - C.mean(axis=0)).max() < 0.2  # the cap (radius 1) has not drifted
        assert W[:, 2].max() > 1.0 + 0.05  # and the grown pole has bulged out
        assert count_intersections(W, G) == 0
        finals.append((W.mean(axis=0), W[:, 2].max(), m["frames"][-1]["energy"]))
    (c2, top2, e2), (c5, top5, e5) = finals
    assert np.abs(c2 - c5).max() < 1e-4 and abs(top2 - top5) < 1e-4 and abs(e2 - e5) <= 1e-6 * abs(e2)


def test_steps_that_end_on_the_iteration_cap_are_reported_not_plain_success(tmp_path, capsys):
    recipe = write_recipe(tmp_path, **{"output:": "solver: {max_iterations: 3}\noutput:"})
    assert run(recipe, tmp_path / "c") == 0
    m = json.loads((tmp_path / "c" / "tiny" / "manifest.json").read_text())
    assert m["status"] == "done_with_warnings" and not io.validate_manifest(m)
    assert [f["capped_steps"] for f in m["frames"]] == [2, 2]  # two steps per frame, each capped
    assert len(m["extra"]["warnings"]) == 2 and "iteration cap" in m["extra"]["warnings"][0]
    assert "warning: tiny: frame 1 (t=0.4): 2 steps ended on the iteration cap" in capsys.readouterr().err
    assert run(recipe, tmp_path / "s", "--strict") == 1
    assert "--strict: the run ended with 2 warnings" in capsys.readouterr().err
    plain = write_recipe(tmp_path, seed=4)
    assert run(plain, tmp_path / "p", "--strict") == 0
    assert json.loads((tmp_path / "p" / "tiny" / "manifest.json").read_text())["status"] == "done"


def test_an_interrupt_that_lands_inside_a_compiled_kernel_ends_as_an_interrupt(finished, tmp_path, monkeypatch, capsys):
    """CPython reports a signal handler's exception raised as a jitted function returns as
    ``SystemError: ... returned a result with an exception set`` (context: the interrupt)."""
    import growcli.run as run_mod

    recipe, d = finished
    real, calls = run_mod.step, []

    def interrupted_in_a_kernel(*a, **k):
        calls.append(1)
        if len(calls) == 3:  # in the first step after frame 1's checkpoint
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt:
                raise SystemError("CPUDispatcher(<function _rasterize>) returned a result with an exception set")
        return real(*a, **k)

    monkeypatch.setattr(run_mod, "step", interrupted_in_a_kernel)
    assert run(recipe, tmp_path / "k") == 130
    err = capsys.readouterr().err
    assert "internal error" not in err and "interrupted by SIGINT" in err
    part = tmp_path / "k" / "tiny"
    m = json.loads((part / "manifest.json").read_text())
    assert m["status"] == "interrupted" and "SIGINT at step 3" in m["reason"]
    monkeypatch.setattr(run_mod, "step", real)
    assert run(recipe, tmp_path / "k", "--resume") == 0
    assert mesh_bytes(part) == mesh_bytes(d)


def test_any_command_interrupted_inside_a_kernel_exits_as_an_interrupt(monkeypatch, capsys):
    from growcli import cli

    def tools_interrupted(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise SystemError("returned a result with an exception set")

    monkeypatch.setitem(cli.COMMANDS, "tools", tools_interrupted)
    assert main(["tools"]) == 130
    err = capsys.readouterr().err
    assert "growcli: interrupted" in err and "internal error" not in err
