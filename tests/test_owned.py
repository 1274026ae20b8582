"""A run folder is owned (issue 26): one process at a time writes into it, a rerun moves only what an
earlier run wrote and refuses when anything else is there, and paths read from a manifest stay inside
its folder. Nothing is lost while a command reports success."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from growcli.cli import main
from growcli.exitcodes import Exit

TINY = """\
name: r
mesh: {shape: icosphere, radius: 1.0, edge: 0.5}
time: {duration: 0.2, step: 0.1, frames: {count: 2}}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
output: {preview: {size: 32}}
"""


def _recipe(tmp_path: Path, text: str = TINY) -> Path:
    p = tmp_path / "r.yaml"
    p.write_text(text)
    return p


def _tree(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` with its bytes (manifests hold times: by presence only)."""
    return {p.relative_to(root).as_posix(): (b"" if p.name == "manifest.json" else p.read_bytes())
            for p in sorted(root.rglob("*")) if p.is_file()}


def _run(recipe: Path, out: Path, *extra: str) -> int:
    return main(["run", str(recipe), "-o", str(out), "--quiet", *extra])


def _status(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


# A `growcli run` that holds its folder for a while: its first checkpoint waits for a file to go.
_HELD = """\
import sys, time
from pathlib import Path
from growcli.output import state as io
from growcli.cli import main
gate = Path(sys.argv[1])
real = io.save_checkpoint
def held(*a, **k):
    real(*a, **k)
    while gate.exists():
        time.sleep(0.05)
io.save_checkpoint = held
sys.exit(main(sys.argv[2:]))
"""


def test_a_second_run_into_a_held_folder_is_refused_and_the_first_completes(tmp_path, capsys):
    """A rerun, a resume and another seed, each tried while one run holds the folder (one held child
    for the three)."""
    recipe, out = _recipe(tmp_path), tmp_path / "o"
    gate = tmp_path / "gate"
    gate.touch()
    first = subprocess.Popen([sys.executable, "-c", _HELD, str(gate), "run", str(recipe), "-o", str(out), "--quiet",
                              "--seed", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / "r" / "checkpoint.npz").exists():
            assert first.poll() is None and time.monotonic() < deadline, first.communicate()
            time.sleep(0.05)
        for second in ([], ["--resume"], ["--seed", "2"]):
            capsys.readouterr()
            assert _run(recipe, out, *second) == Exit.USAGE, second
            err = capsys.readouterr().err
            assert f"{out / 'r'} is in use by growcli run (pid {first.pid} on host " in err, (second, err)
            assert "Traceback" not in err
    finally:
        gate.unlink()
        _, err = first.communicate(timeout=120)
    assert first.returncode == Exit.OK, err
    m = _status(out / "r")
    assert m["status"] == "done" and m["seed"] == 1
    assert not (out / "r.previous").exists()
    assert not (out / "r" / ".growcli.lock").exists()  # released with the run


def test_a_rerun_refuses_a_folder_holding_a_user_file(tmp_path, capsys):
    recipe, out = _recipe(tmp_path), tmp_path / "o"
    assert _run(recipe, out) == Exit.OK
    (out / "r" / "notes.txt").write_text("mine\n")
    (out / "r" / "frames" / "keep.txt").write_text("mine too\n")
    before = _tree(out)
    capsys.readouterr()
    for _ in range(2):
        assert _run(recipe, out) == Exit.USAGE
        err = capsys.readouterr().err
        assert "holds files no earlier run of 'r' wrote (frames/keep.txt, notes.txt)" in err, err
    assert _tree(out) == before


@pytest.mark.slow  # a batch (with its spawned worker) and reruns, 2.5 CPU-seconds
def test_a_batch_beside_a_run_is_never_deleted_by_a_rerun(tmp_path, capsys):
    recipe, out = _recipe(tmp_path), tmp_path / "o"
    assert _run(recipe, out) == Exit.OK
    assert main(["batch", str(recipe), "--variants", "2", "-o", str(out), "--quiet", "--no-contact-sheet"]) == Exit.OK
    before = _tree(out)
    assert {"r/batch.jsonl", "r/v0000/r.ply", "r/v0001/r.ply"} <= set(before)
    capsys.readouterr()
    for _ in range(2):
        assert _run(recipe, out) == Exit.USAGE
        assert "batch.jsonl" in capsys.readouterr().err
    assert _tree(out) == before


def test_a_previous_folder_holding_a_user_file_is_not_replaced(tmp_path, capsys):
    recipe, out = _recipe(tmp_path), tmp_path / "o"
    assert _run(recipe, out) == Exit.OK
    assert _run(recipe, out) == Exit.OK
    (out / "r.previous" / "notes.txt").write_text("mine\n")
    before = _tree(out)
    assert _run(recipe, out) == Exit.USAGE
    assert "r.previous holds files no earlier run of 'r' wrote (notes.txt)" in capsys.readouterr().err
    assert _tree(out) == before


def test_a_manifest_listing_a_path_outside_its_folder_is_refused(tmp_path, capsys):
    recipe, out = _recipe(tmp_path), tmp_path / "o"
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "precious.ply").write_bytes(b"precious")
    assert _run(recipe, out) == Exit.OK
    m = _status(out / "r")
    m["files"].append("../../victim/precious.ply")
    (out / "r" / "manifest.json").write_text(json.dumps(m))
    before = _tree(tmp_path)
    assert _run(recipe, out) == Exit.USAGE
    assert "'../../victim/precious.ply' leads outside" in capsys.readouterr().err
    assert _tree(tmp_path) == before


def test_render_refuses_a_manifest_path_outside_the_run_folder(tmp_path, capsys):
    recipe, out = _recipe(tmp_path), tmp_path / "o"
    victim = tmp_path / "victim"
    victim.mkdir()
    assert _run(recipe, out) == Exit.OK
    os.replace(out / "r" / "r.ply", victim / "precious.ply")  # a readable mesh out there
    for key in ("final", "frame"):
        m = _status(out / "r")
        if key == "final":
            m["final"] = "../../victim/precious.ply"
        else:
            m["final"], m["status"] = None, "running"
            m["frames"][-1]["path"] = "../../victim/precious.ply"
        (out / "r" / "manifest.json").write_text(json.dumps(m))
        capsys.readouterr()
        assert main(["render", str(out / "r")]) == Exit.USAGE
        err = capsys.readouterr().err
        assert "'../../victim/precious.ply' leads outside" in err and "Traceback" not in err, err
        assert sorted(p.name for p in victim.iterdir()) == ["precious.ply"]  # no precious.png beside it


def test_a_resume_with_nothing_to_resume_starts_afresh(tmp_path):
    recipe, out = _recipe(tmp_path), tmp_path / "o"
    assert _run(recipe, out, "--resume") == Exit.OK  # no folder at all
    want = _tree(out)
    (out / "r" / "checkpoint.npz").unlink()  # stopped before its first checkpoint
    m = _status(out / "r")
    m.update(status="interrupted", reason="SIGTERM at step 0 of 2; resume with --resume", final=None)
    (out / "r" / "manifest.json").write_text(json.dumps(m))
    assert _run(recipe, out, "--resume") == Exit.OK
    assert _tree(out) == want and _status(out / "r")["status"] == "done"


# --------------------------------------------------------------------------------------------
# Random sequences of commands and user writes into one folder
# --------------------------------------------------------------------------------------------

from hypothesis import HealthCheck, example, given, settings, strategies as st  # noqa: E402

_USER_PLACES = ["r/notes.txt", "r/frames/mine.txt", "r.previous/mine.txt", "mine.txt", "r/v0000/mine.txt"]
_OPS = st.one_of(st.just(("run",)), st.just(("resume",)), st.just(("batch",)),
                 st.tuples(st.just("user"), st.sampled_from(_USER_PLACES)))


def _snapshot(out: Path) -> dict[str, bytes]:
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()} \
        if out.exists() else {}


def _listed(snapshot: dict[str, bytes], folder: str) -> set[str]:
    """The files the run in ``folder`` of a snapshot says it wrote (its manifest included)."""
    try:
        m = json.loads(snapshot[f"{folder}/manifest.json"])
    except (KeyError, ValueError):
        return set()
    return {f"{folder}/{x}" for x in [*m.get("files", []), "manifest.json"]}


@pytest.mark.slow
# 3 random sequences besides the 3 explicit ones below (each sequence is up to 5 runs and batches;
# tests/test_owned.py's deterministic tests above cover each refusal and each move on its own)
@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(ops=st.lists(_OPS, min_size=2, max_size=5))
@example(ops=[("run",), ("batch",), ("run",), ("run",)])  # the issue's: a batch's files deleted by reruns
@example(ops=[("run",), ("user", "r/notes.txt"), ("run",), ("run",)])  # a user's notes deleted by a rerun
@example(ops=[("user", "r/v0000/mine.txt"), ("batch",)])  # a user's file where a batch puts its variant
def test_no_file_is_lost_without_a_refusal(tmp_path_factory, ops):
    """After each command: a refusal (exit 2) changed nothing; otherwise every file a user wrote
    is there with its bytes, and every other file is still there, except an earlier run's own
    files, which a rerun moves to r.previous (bytes kept) and a later rerun replaces there."""
    tmp = tmp_path_factory.mktemp("seq")
    recipe = tmp / "r.yaml"
    recipe.write_text(TINY.replace("output: {preview: {size: 32}}\n", ""))
    out = tmp / "o"
    users: dict[str, bytes] = {}
    for n, op in enumerate(ops):
        before = _snapshot(out)
        if op[0] == "user":
            p = out / op[1]
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(f"user {n}\n".encode())
            users[op[1]] = p.read_bytes()
            continue
        if op[0] == "batch":
            code = main(["batch", str(recipe), "--variants", "1", "-o", str(out), "--quiet", "--no-contact-sheet"])
        else:
            code = _run(recipe, out, *(["--resume"] if op[0] == "resume" else []))
        after = _snapshot(out)
        # a batch whose variant folder holds a user's file refuses that variant and says some failed
        assert code in (Exit.OK, Exit.USAGE) or (op[0] == "batch" and code == Exit.SOME_FAILED), (ops, n, code)
        if code == Exit.USAGE:
            assert after == before, (ops, n)
            continue
        for rel, data in users.items():
            assert after.get(rel) == data, (ops, n, rel)
        rerun = op[0] == "run" and "r/manifest.json" in before  # a rerun over an earlier run
        moved = _listed(before, "r") if rerun else set()
        replaced = _listed(before, "r.previous") if rerun else set()
        for rel, data in before.items():
            if rel in users or rel in replaced:
                continue
            if rel in moved:  # set aside, bytes kept
                prev = "r.previous/" + rel[len("r/"):]
                assert rel.endswith("manifest.json") or after.get(prev) == data, (ops, n, rel)
            else:
                assert rel in after, (ops, n, rel)
