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

import held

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
    from growcli.cli import main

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
    # one seeded moment in each twelfth of 1.2 lives: every phase of the process is met, the last
    # twelfth after it exited (20 uniform draws cost more and left a fifth of the life without one).
    # On a loaded machine a child can outlive the reference by more than a fifth: then the moments
    # go on, a tenth of a life apart, until one lands after its child exited (12 more at most)
    n = 12
    for i in range(2 * n):
        if i >= n and Exit.OK in [c for _, c in ends]:
            break
        sig = (signal.SIGINT, signal.SIGTERM)[i % 2]
        at = (i + rng.random()) / n * 1.2 * life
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
            # the resume in this process: the same growcli.cli.main as the child's, without an
            # interpreter's start-up and imports each time
            assert main(["run", str(recipe), "-o", str(out), "--quiet", "--resume"]) == Exit.OK, (i, at)
        assert _tree(out) == want, (i, at, p.returncode)
        assert not (out / "sig.previous").exists()
        ends.append((round(at, 2), p.returncode))
    print("moment (s), exit code:", sorted(ends), f"(the uninterrupted process lived {life:.1f} s)")
    ends = [c for _, c in ends]
    assert Exit.OK in ends and any(c in (130, 143) for c in ends), ends  # both kinds of moment were met


BATCH = """\
name: tiny
mesh: {shape: icosphere, radius: 1.0, edge: 0.35}
time: {duration: 0.6, step: 0.1, frames: {every: 0.2}}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.9, growth: {d1: 1.6, d2: 1.6}}
"""


@pytest.mark.slow  # four interpreters each (a batch and its spawned worker, twice): 10 CPU-seconds
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_batch_stopped_by_a_signal_marks_its_running_variant_interrupted(tmp_path, sig):
    recipe = tmp_path / "b.yaml"
    recipe.write_text(BATCH)
    out = tmp_path / "o"
    # its own process group, as a farm job or a terminal's foreground job has; variant 0's worker
    # holds after its first checkpoint (step 2 of 6) until the signal reaches it
    p = held.start("batch", str(recipe), "--variants", "2", "-o", str(out), "--quiet", "--no-contact-sheet",
                   at=os.path.join("v0000", "checkpoint.npz"), start_new_session=True)
    if sig == signal.SIGINT:
        os.killpg(p.pid, sig)  # Ctrl-C reaches the whole foreground group
    else:
        p.send_signal(sig)  # a scheduler signals the job's process
    _, err = p.communicate(timeout=120)
    assert p.returncode == 128 + sig, err.decode()
    m = json.loads((out / "tiny" / "v0000" / "manifest.json").read_text())
    assert m["status"] == "interrupted" and signal.Signals(sig).name in m["reason"], m
    again = _growcli("batch", str(recipe), "--variants", "2", "-o", str(out), "--quiet", "--no-contact-sheet")
    _, err = again.communicate(timeout=300)
    assert again.returncode == Exit.OK, err


# Deterministic moments, in-process (growcli.cli.main installs its handler and restores it).

TINY = RECIPE.replace("lod: [0.5], ", "")


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> tuple[Path, dict[str, bytes]]:
    """The TINY recipe and the files its uninterrupted run writes (one run for the module)."""
    from growcli.cli import main

    tmp = tmp_path_factory.mktemp("tiny")
    recipe = tmp / "r.yaml"
    recipe.write_text(TINY)
    assert main(["run", str(recipe), "-o", str(tmp / "ref"), "--quiet"]) == Exit.OK
    return recipe, _tree(tmp / "ref")


def _signal_self(sig):
    os.kill(os.getpid(), sig)


@pytest.fixture
def caller_sigterm():
    """The test process's own SIGTERM handler while the test lasts (pytest's is the default, which
    would end the session): the signals growcli hands on when its command ends, in order."""
    got: list[int] = []

    def note(signum, frame):
        got.append(signum)
    previous = signal.signal(signal.SIGTERM, note)
    yield got, note
    signal.signal(signal.SIGTERM, previous)


@pytest.mark.parametrize("moment", ["start-up", "last checkpoint", "final render", "manifest done"])
def test_a_signal_at_each_phase_is_honoured_and_resumes_to_the_same_bytes(tmp_path, monkeypatch, moment,
                                                                         caller_sigterm, tiny):
    from growcli import cli
    from growcli.output import state as io
    from growcli.output import preview
    from growcli.cli import main

    recipe, want = tiny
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
    out = tmp_path / "o"
    got, note = caller_sigterm
    code = main(["run", str(recipe), "-o", str(out), "--quiet"])
    monkeypatch.undo()
    # the run had the signal; once it returned, the caller's handler is back and had it too
    assert got == [sig] and signal.getsignal(sig) is note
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


def test_ctrl_c_to_a_process_running_growcli_in_process_still_interrupts_it(tmp_path, monkeypatch, tiny):
    """pytest (or any caller of ``main``) keeps its Ctrl-C: the run stops at its safe point and
    leaves a resumable folder, then the KeyboardInterrupt reaches the caller, not a return code."""
    from growcli.output import state as io
    from growcli.cli import main

    (recipe, want), out = tiny, tmp_path / "o"
    real_save = io.save_checkpoint

    def save(path, arrays, meta):
        real_save(path, arrays, meta)
        if meta["step"] == 1:
            _signal_self(signal.SIGINT)
    monkeypatch.setattr(io, "save_checkpoint", save)
    # Python's own SIGINT handler, as pytest run from a terminal has it (a job a shell started in
    # the background inherits SIGINT ignored)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            main(["run", str(recipe), "-o", str(out), "--quiet"])
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back, not left installed
    finally:
        signal.signal(signal.SIGINT, previous)
    m = json.loads((out / "sig" / "manifest.json").read_text())
    assert m["status"] == "interrupted" and m["reason"].startswith("SIGINT at step 1 of 3"), m
    monkeypatch.undo()
    assert main(["run", str(recipe), "-o", str(out), "--quiet", "--resume"]) == Exit.OK  # nothing pending any more
    assert _tree(out) == want


def test_a_signal_the_caller_ignores_stays_ignored(monkeypatch):
    from growcli import cli

    real_parser = cli.build_parser
    monkeypatch.setattr(cli, "build_parser", lambda: (_signal_self(signal.SIGTERM), real_parser())[1])
    previous = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        assert cli.main(["tools"]) == 128 + signal.SIGTERM  # the command had it; the process lives on
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGTERM, previous)
