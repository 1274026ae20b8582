"""One signal path for a process's whole life (issue 26): SIGINT or SIGTERM at any moment, from
process start to exit, ends `growcli run` with 0 (it had completed) or 130 / 143 with a state that
`--resume` continues to the uninterrupted run's bytes; batch variants stopped are `interrupted`."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from growcli.exitcodes import Exit

RECIPE = """\
name: sig
mesh: {shape: icosphere, radius: 1.0, edge: 0.5}
time: {duration: 0.3, step: 0.1, frames: {count: 3}}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
output: {formats: [ply, obj], lod: [0.5], preview: {size: 64}}
"""


def _growcli(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "growcli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **kw)


def _tree(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` and its bytes; a manifest holds times and command lines: its
    status and file list only."""
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file():
            data = p.read_bytes()
            if p.name == "manifest.json":
                m = json.loads(data)
                data = json.dumps([m["status"], m["final"], m["files"], [f["path"] for f in m["frames"]]]).encode()
            out[p.relative_to(root).as_posix()] = data
    return out


@pytest.mark.slow
def test_a_signal_at_any_moment_ends_done_or_resumable_to_the_same_bytes(tmp_path):
    recipe = tmp_path / "r.yaml"
    recipe.write_text(RECIPE)
    t0 = time.monotonic()
    ref = _growcli("run", str(recipe), "-o", str(tmp_path / "ref"), "--quiet")
    _, err = ref.communicate(timeout=300)
    life = time.monotonic() - t0  # the whole process, start-up to exit
    assert ref.returncode == Exit.OK, err
    want = _tree(tmp_path / "ref")
    rng = random.Random(26)
    ends = []
    for i in range(20):
        sig = (signal.SIGINT, signal.SIGTERM)[i % 2]
        at = rng.uniform(0.0, 1.1 * life)
        out = tmp_path / f"o{i}"
        p = _growcli("run", str(recipe), "-o", str(out), "--quiet")
        time.sleep(at)
        p.send_signal(sig)
        _, err = p.communicate(timeout=300)
        assert "Traceback" not in err and "internal error" not in err, (i, at, err)
        if p.returncode == -sig:
            # before the interpreter ran growcli's first line, the signal's default action holds:
            # nothing was written, and --resume starts afresh
            assert not out.exists(), (i, at)
        else:
            assert p.returncode in (Exit.OK, 128 + sig), (i, at, p.returncode, err)
        if p.returncode != Exit.OK:
            if out.exists():
                m = json.loads((out / "sig" / "manifest.json").read_text()) if (out / "sig" / "manifest.json").exists() else None
                assert m is None or m["status"] == "interrupted", (i, at, m)
            r = _growcli("run", str(recipe), "-o", str(out), "--quiet", "--resume")
            _, err = r.communicate(timeout=300)
            assert r.returncode == Exit.OK, (i, at, err)
        assert _tree(out) == want, (i, at, p.returncode)
        assert not (out / "sig.previous").exists()
        ends.append((round(at, 2), p.returncode))
    print("moment (s), exit code:", sorted(ends), f"(the uninterrupted process lived {life:.1f} s)")
    ends = [c for _, c in ends]
    assert Exit.OK in ends and any(c in (130, 143) for c in ends), ends  # both kinds of moment were met


BATCH = """\
name: tiny
mesh: {shape: icosphere, radius: 1.0, edge: 0.35}
time: {duration: 2.0, step: 0.1, frames: {every: 1.0}}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.9, growth: {d1: 1.6, d2: 1.6}}
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_batch_stopped_by_a_signal_marks_its_running_variant_interrupted(tmp_path, sig):
    recipe = tmp_path / "b.yaml"
    recipe.write_text(BATCH)
    out = tmp_path / "o"
    # its own process group, as a farm job or a terminal's foreground job has
    p = _growcli("batch", str(recipe), "--variants", "2", "-o", str(out), "--quiet", "--no-contact-sheet",
                 start_new_session=True)
    deadline = time.monotonic() + 240
    while not (out / "tiny" / "v0000" / "checkpoint.npz").exists():
        assert p.poll() is None and time.monotonic() < deadline, p.communicate()
        time.sleep(0.05)
    if sig == signal.SIGINT:
        os.killpg(p.pid, sig)  # Ctrl-C reaches the whole foreground group
    else:
        p.send_signal(sig)  # a scheduler signals the job's process
    _, err = p.communicate(timeout=120)
    assert p.returncode == 128 + sig, err
    m = json.loads((out / "tiny" / "v0000" / "manifest.json").read_text())
    assert m["status"] == "interrupted" and signal.Signals(sig).name in m["reason"], m
    again = _growcli("batch", str(recipe), "--variants", "2", "-o", str(out), "--quiet", "--no-contact-sheet")
    _, err = again.communicate(timeout=300)
    assert again.returncode == Exit.OK, err


# Deterministic moments, in-process (growcli.cli.main installs its handler and restores it).

TINY = RECIPE.replace("lod: [0.5], ", "")


def _ref(tmp_path: Path) -> dict[str, bytes]:
    from growcli.cli import main

    recipe = tmp_path / "r.yaml"
    recipe.write_text(TINY)
    assert main(["run", str(recipe), "-o", str(tmp_path / "ref"), "--quiet"]) == Exit.OK
    return _tree(tmp_path / "ref")


def _signal_self(sig):
    os.kill(os.getpid(), sig)


@pytest.mark.parametrize("moment", ["start-up", "last checkpoint", "final render", "manifest done"])
def test_a_signal_at_each_phase_is_honoured_and_resumes_to_the_same_bytes(tmp_path, monkeypatch, moment):
    from growcli import cli
    from growcli.output import state as io
    from growcli.output import preview
    from growcli.cli import main

    want = _ref(tmp_path)
    sig = signal.SIGTERM
    if moment == "start-up":  # before the command starts: noted, honoured before anything is written
        real_parser = cli.build_parser
        monkeypatch.setattr(cli, "build_parser", lambda: (_signal_self(sig), real_parser())[1])
    elif moment == "last checkpoint":  # after the last step's checkpoint, before the final writes
        real_save = io.save_checkpoint

        def save(path, arrays, meta):
            real_save(path, arrays, meta)
            if meta["step"] == 3:
                _signal_self(sig)
        monkeypatch.setattr(io, "save_checkpoint", save)
    elif moment == "final render":  # inside the final preview render
        real_render = preview.render
        monkeypatch.setattr(preview, "render", lambda *a, **k: (_signal_self(sig), real_render(*a, **k))[1])
    else:  # once the manifest says done: the run completed before the signal
        real_finish = io.Manifest.finish

        def finish(self, *a, **k):
            real_finish(self, *a, **k)
            _signal_self(sig)
        monkeypatch.setattr(io.Manifest, "finish", finish)
    recipe, out = tmp_path / "r.yaml", tmp_path / "o"
    code = main(["run", str(recipe), "-o", str(out), "--quiet"])
    monkeypatch.undo()
    if moment == "manifest done":
        assert code == Exit.OK
    else:
        assert code == 128 + sig
        if moment == "start-up":
            assert not out.exists()  # nothing written
        else:
            m = json.loads((out / "sig" / "manifest.json").read_text())
            assert m["status"] == "interrupted" and m["reason"].startswith("SIGTERM at step 3 of 3"), m
        assert main(["run", str(recipe), "-o", str(out), "--quiet", "--resume"]) == Exit.OK
    assert _tree(out) == want
