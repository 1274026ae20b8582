"""Hostile paths and budgets (issue 26): every OS error at an input or output path is exit 2 (the
path is wrong) or 4 (the system refused), errno and path named, never "internal error"; inputs are
read with a byte budget; sizes are refused before they are built; validation catches what setup
would refuse."""

from __future__ import annotations

import errno
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest

from growcli import atomic
from growcli.cli import main
from growcli.exitcodes import Exit

from measured import run_many

SPHERE = """\
name: hostile
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 0.4, step: 0.1, frames: {count: 2}}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
"""

SECONDS = 20.0
PEAK_MIB = 64
LONG = "a" * 300  # past NAME_MAX (255) of every common file system


def _recipe(tmp_path: Path, text: str = SPHERE, name: str = "r.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _clean(r: dict) -> None:
    err = r["stderr"]
    assert "Traceback" not in err and "internal error" not in err, err
    assert r["seconds"] < SECONDS, r["seconds"]
    assert r["peak_kib"] - r["base_kib"] < PEAK_MIB * 1024, (r["peak_kib"], r["base_kib"])


def test_wrong_paths_are_usage_errors_naming_errno_and_path(tmp_path):
    recipe = _recipe(tmp_path)
    (tmp_path / "afile").write_text("a file\n")
    mesh = _recipe(tmp_path, SPHERE.replace("mesh: {shape: icosphere, radius: 1.0, edge: 0.3}",
                                            f"mesh: {{file: {LONG}.obj, edge: 0.3}}"), "m.yaml")
    cases = [
        (["run", str(recipe), "-o", str(tmp_path / "afile")], f"File exists (EEXIST) at {tmp_path / 'afile'}"),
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


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
@pytest.mark.parametrize("command", ["validate", "run", "batch"])
def test_a_device_as_recipe_stops_at_the_budget_while_reading(tmp_path, device, command):
    """Memory bounded by the kernel (RLIMIT_AS): a read that did not stop would die, not pass."""
    limit = 2 << 30  # the interpreter and its libraries map ~1.3 GiB of address space

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    argv = [command, device] + (["-o", str(tmp_path / "o")] if command != "validate" else [])
    t0 = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "growcli", *argv], capture_output=True, text=True, timeout=120,
                          preexec_fn=cap)
    assert done.returncode == Exit.USAGE, done.stderr
    assert f"{device}:1:1: the recipe is more than 1,048,576 bytes" in done.stderr, done.stderr
    assert "Traceback" not in done.stderr and time.monotonic() - t0 < 60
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

