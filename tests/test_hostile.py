"""Hostile input and faults (issue 13): every bad recipe is refused at its line by `growcli run` too,
in bounded time and memory, leaving nothing behind; what still goes wrong inside the engine is a
named failure; a solve that cannot move is not success; operating-system faults are said as such."""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from growcli import recipe as rc
from growcli.output import atomic
from growcli.cli import main
from growcli.exitcodes import Exit

from measured import run_cli, run_many

BAD = Path(__file__).resolve().parent / "bad_recipes"
CORPUS = sorted(BAD.glob("*.yaml"))
EXPECT = re.compile(r"# expect: (\d+):(\d+) (\S+) \| (.+)")

CPU_SECONDS = 20.0  # CPU time per refused input, whatever the load (they take well under a second)
PEAK_MIB = 64  # memory a refused input may add to the interpreter's (none builds anything large)

SPHERE = """\
name: hostile
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
time: {duration: 0.4, step: 0.1, frames: {count: 2}}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
"""


def test_the_corpus_is_large():
    assert len(CORPUS) >= 147  # 77 before issue 13's classes 1 and 2, 64 more since, 4 for issue 26


@pytest.fixture(scope="module")
def refused(tmp_path_factory):
    """Every corpus file through `growcli run` in one measured child: {path: result}."""
    out = tmp_path_factory.mktemp("hostile")
    commands = [["run", str(p), "-o", str(out / p.stem)] for p in CORPUS]
    results = run_many(commands)
    return out, {p: r for p, r in zip(CORPUS, results)}


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_run_refuses_each_bad_recipe_at_its_line(path, refused):
    out, results = refused
    r = results[path]
    assert r["code"] == Exit.USAGE, r
    err = r["stderr"]
    assert "Traceback" not in err and "internal error" not in err, err
    for line in path.read_text().splitlines():
        m = EXPECT.fullmatch(line.strip())
        if m is None:
            continue
        ln, col, field, text = m.groups()
        prefix = f"{path}:{ln}:{col}: " + ("" if field == "-" else f"{field}: ")
        text = text.replace("{dir}", str(BAD.resolve()))
        assert any(x.startswith(prefix) and text in x for x in err.splitlines()), f"want {prefix}…{text}\n{err}"
    assert not (out / path.stem).exists()  # nothing made, not even the output folder
    assert r["cpu_seconds"] < CPU_SECONDS, r["cpu_seconds"]
    assert r["peak_kib"] - r["base_kib"] < PEAK_MIB * 1024, (r["peak_kib"], r["base_kib"])


def test_validate_refuses_every_corpus_recipe_that_run_refuses(refused, capsys):
    out, results = refused
    for path in CORPUS:
        if results[path]["code"] == Exit.USAGE and not (out / path.stem).exists():  # refused before a step
            assert main(["validate", str(path)]) == Exit.USAGE, path
    assert "OK" not in capsys.readouterr().out


# Recipes that load (the schema holds them) but that `growcli run` refuses while it sets the scene
# up, before its first step; `growcli validate` must refuse them too, at the field's line:
# (name, the tools or other lines after SPHERE's mesh and time, line:col or "-", the message's words).
SETUP_REFUSED = [
    ("rigid_intensity", "tools:\n  - surface: {name: r, region: {all: true}, rigid: true,\n      intensity: 0.5}\n",
     "6:18: tools.0.surface.intensity", "a partial intensity on a rigid surface is not supported yet"),
    ("rigid_activation", "tools:\n  - surface: {name: r, region: {all: true}, rigid: true,\n"
     "      activation: {start: 0.1}}\n", "6:7: tools.0.surface.activation", "an activation curve on a rigid surface"),
    ("rigid_window", "tools:\n  - surface: {name: r, region: {all: true}, rigid: true, time_offset: 1.0}\n",
     "5:71: tools.0.surface.time_offset", "a time window (time_offset, pace) on a rigid surface"),
    ("vertex_out_of_range", "tools:\n  - spot: {name: s, at: {vertex: 99999}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}\n",
     "5:34: tools.0.spot.at.vertex", "vertex 99999 does not exist"),
    ("circle_too_large", "tools:\n  - curve: {name: c, around: {apex: [0, 0, 1], distance: 9.0}, radius: 0.2,\n"
     "      d_normal: 1.5}\n", "5:58: tools.0.curve.around.distance", "no geodesic circle of radius 9"),
    ("inside_a_collider", "colliders:\n  - sphere: {center: [0, 0, 1], radius: 0.3}\n",
     "5:5: colliders.0.sphere", "vertices of the initial mesh start inside it"),
]


@pytest.mark.parametrize("name, lines, where, words", SETUP_REFUSED, ids=[c[0] for c in SETUP_REFUSED])
def test_validate_refuses_what_run_refuses_at_setup(tmp_path, capsys, name, lines, where, words):
    head = "\n".join(SPHERE.splitlines()[:3]) + "\n"
    path = tmp_path / f"{name}.yaml"
    path.write_text(head + lines)
    assert main(["run", str(path), "-o", str(tmp_path / "o"), "--quiet"]) == Exit.USAGE
    err = capsys.readouterr().err
    assert "Traceback" not in err and words in err, err
    assert not (tmp_path / "o").exists()  # refused before the first step: nothing made
    assert main(["validate", str(path)]) == Exit.USAGE
    out, err = capsys.readouterr()
    assert "OK" not in out and "Traceback" not in err, err
    assert err.startswith(f"{path}:{where}: ") and words in err, err


# Numbers given on the command line are held to the same ranges, reported under the override.
OVERRIDES = [
    ("material.pressure=1e308", "material.pressure: got the number 1e+308 (expected a pressure in"),
    ("material.thickness=1e-320", "material.thickness: got the number 9.99989e-321 (expected a length in"),
    ("tools.0.spot.at={point: [1e300, 0, 0]}", "tools.0.spot.at.point.0: got the number 1e+300 (expected a coordinate"),
    ('tools.0.spot.growth={d1: 1e300, d2: 1}', "tools.0.spot.growth.d1: got the number 1e+300 (expected a growth factor"),
    ("contact={enabled: true, rings: 100000}", "contact.rings: got the integer 100000 (expected <= 64)"),
    ("solver.max_iterations=1e9", "solver.max_iterations: got the number 1e+09 (expected an integer"),
    ("time.step=1e-300", "time.step: got the number 1e-300 (expected a time span in"),
]


def test_overrides_are_held_to_the_ranges(tmp_path):
    recipe = tmp_path / "r.yaml"
    recipe.write_text(SPHERE)
    commands = [["run", str(recipe), "-o", str(tmp_path / "o"), "--set", s] for s, _ in OVERRIDES]
    # a contact budget below what the initial mesh needs is refused at contact.rings, with the way out
    commands.append(["run", str(recipe), "-o", str(tmp_path / "o"), "--set", "contact.enabled=true",
                     "--set", "limits.max_ring_entries=10"])
    wants = [w for _, w in OVERRIDES]
    wants.append("contact.rings: 3 rings on the initial 162 vertices take about 10,368 contact neighbour entries")
    for r, want in zip(run_many(commands), wants):
        assert r["code"] == Exit.USAGE and want in r["stderr"], (r["argv"], r["stderr"])
        assert "Traceback" not in r["stderr"] and r["cpu_seconds"] < CPU_SECONDS
        assert r["peak_kib"] - r["base_kib"] < PEAK_MIB * 1024
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------------------------
# Every number has a range, and the docs' table is the schema's
# --------------------------------------------------------------------------------------------

# Numbers whose range is checked by their model's or their list's validator instead of their type
# (the corpus has a file for each: range_keys_time_huge, range_texture_range_huge, range_box_size_huge,
# range_texture_size_tiny).
_CHECKED_BY_MODEL = {"TextureChannel.range", "Keys.keys", "Box.size", "ImageProjection.size", "MaskImage.size",
                     "Texture.size"}


def _bounded(annotation) -> bool:
    """Whether a number type carries a finite lower and upper bound (or a Quantity check)."""
    from typing import Annotated, get_args, get_origin

    import annotated_types as at
    from pydantic.functional_validators import AfterValidator

    lo = hi = False
    while get_origin(annotation) is Annotated:
        args = get_args(annotation)
        for m in args[1:]:
            if isinstance(m, AfterValidator) and isinstance(m.func, rc.Quantity):
                return True
            for c in getattr(m, "metadata", [m]):
                lo |= isinstance(c, (at.Ge, at.Gt))
                hi |= isinstance(c, (at.Le, at.Lt))
        annotation = args[0]
    return lo and hi


def _numbers(annotation):
    """The number types inside a field's annotation (through unions, lists, Annotated)."""
    from typing import Annotated, Union, get_args, get_origin
    import types

    origin = get_origin(annotation)
    if origin is Annotated:
        base = get_args(annotation)[0]
        if base in (int, float):
            yield annotation
        else:
            yield from _numbers(base)
    elif annotation in (int, float):
        yield annotation
    elif origin in (Union, types.UnionType, list):
        for a in get_args(annotation):
            yield from _numbers(a)


def test_every_number_of_the_schema_has_a_finite_range():
    from pydantic import BaseModel

    from growcli import recipe as R
    from growcli.recipe import schema
    from growcli.schema import blocks, sections, tool_parts

    models = [m for mod in (blocks, sections, tool_parts, schema) for m in vars(mod).values()
              if isinstance(m, type) and issubclass(m, BaseModel) and m.__module__ == mod.__name__]
    models += [body for _, body in R.TOOL_KINDS.values()]  # each kind's body, beside its behaviour
    unbounded = []
    for m in models:
        for name, f in m.model_fields.items():
            if f"{m.__name__}.{name}" in _CHECKED_BY_MODEL or name == "seed":
                continue
            meta = f.metadata
            from typing import Annotated

            ann = Annotated[(f.annotation, *meta)] if meta else f.annotation
            if any(not _bounded(t) for t in _numbers(ann)):
                unbounded.append(f"{m.__name__}.{name}")
    assert not unbounded, unbounded


def test_the_docs_ranges_table_is_the_schema_s():
    docs = (Path(__file__).resolve().parent.parent / "docs" / "recipes.md").read_text()
    section = docs[docs.index("## Ranges"):docs.index("## Reading rules")]
    rows = {m[1]: (float(m[2]), float(m[3])) for m in re.finditer(r"^\| ([a-z ]+) \| \[([-0-9.e+]+), ([-0-9.e+]+)\] \|",
                                                                 section, re.M)}
    assert rows == {q.name: (q.lo, q.hi) for q in rc.QUANTITIES.values()}


def test_shipped_recipes_sit_inside_the_ranges():
    for p in sorted((Path(__file__).resolve().parent.parent / "recipes").glob("*.yaml")):
        rc.load_recipe(p)


# --------------------------------------------------------------------------------------------
# The engine: named failures, stalls, budgets
# --------------------------------------------------------------------------------------------


def _recipe(tmp_path: Path, text: str = SPHERE) -> Path:
    p = tmp_path / "r.yaml"
    p.write_text(text)
    return p


def test_a_numerical_failure_inside_the_engine_is_a_named_failure(tmp_path, monkeypatch, capsys):
    import growcli.run as run

    real = run.step

    def singular_at_step_2(surf, logM, dt, cfg, rng, index, **kw):
        if index == 1:
            raise np.linalg.LinAlgError("Singular matrix")
        return real(surf, logM, dt, cfg, rng, index, **kw)

    monkeypatch.setattr(run, "step", singular_at_step_2)
    assert main(["run", str(_recipe(tmp_path)), "-o", str(tmp_path / "o"), "--quiet"]) == Exit.FAILED
    err = capsys.readouterr().err
    assert "hostile failed: diverged at step 2 of 4 (t=0.2): LinAlgError: Singular matrix" in err, err
    assert "internal error" not in err
    m = json.loads((tmp_path / "o" / "hostile" / "manifest.json").read_text())
    assert m["status"] == "failed" and m["reason"].startswith("diverged at step 2 of 4 (t=0.2): LinAlgError")


def test_a_bug_is_still_an_internal_error(tmp_path, monkeypatch, capsys):
    import growcli.run as run

    monkeypatch.setattr(run, "step", lambda *a, **k: (_ for _ in ()).throw(TypeError("a bug")))
    assert main(["run", str(_recipe(tmp_path)), "-o", str(tmp_path / "o"), "--quiet"]) == Exit.FAILED
    assert "internal error: TypeError: a bug" in capsys.readouterr().err


def test_a_solve_that_stalls_is_not_plain_success(tmp_path, monkeypatch, capsys):
    import growcli.run as run

    real = run.step

    def stalling(*a, **k):
        surf, rep = real(*a, **k)
        return surf, dataclasses.replace(rep, solve=dataclasses.replace(rep.solve, stop="stalled"))

    monkeypatch.setattr(run, "step", stalling)
    assert main(["run", str(_recipe(tmp_path)), "-o", str(tmp_path / "o"), "--quiet"]) == Exit.OK
    err = capsys.readouterr().err
    assert "frame 1 (t=0.2): 2 steps stalled" in err and "not an equilibrium" in err
    m = json.loads((tmp_path / "o" / "hostile" / "manifest.json").read_text())
    assert m["status"] == "done_with_warnings"
    assert [w for w in m["extra"]["warnings"] if "stalled" in w] == [
        "frame 1 (t=0.2): 2 steps stalled (no step lowered the energy before the solver's tolerances were met): "
        "not an equilibrium",
        "frame 2 (t=0.4): 2 steps stalled (no step lowered the energy before the solver's tolerances were met): "
        "not an equilibrium"]
    assert main(["run", str(_recipe(tmp_path)), "-o", str(tmp_path / "s"), "--quiet", "--strict"]) == Exit.FAILED


def test_a_mesh_grown_past_the_contact_budget_stops_before_the_table_is_built(tmp_path, capsys):
    # 162 vertices at 3 rings take 10,368 entries; growth and remeshing add vertices past 10,400
    text = SPHERE.replace("growth: {d1: 1.5, d2: 1.5}", "growth: {d1: 6, d2: 6}") + \
        "contact: {enabled: true}\nlimits: {max_ring_entries: 10400}\n"
    assert main(["run", str(_recipe(tmp_path, text)), "-o", str(tmp_path / "o"), "--quiet"]) == Exit.FAILED
    err = capsys.readouterr().err
    assert re.search(r"contact budget exceeded: 3 rings on 1\d\d vertices take about 1\d,\d{3} neighbour entries "
                     r"to build > limits.max_ring_entries = 10,400", err), err
    assert json.loads((tmp_path / "o" / "hostile" / "manifest.json").read_text())["status"] == "failed"


SPLIT_FOREVER = """\
name: forever
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
time: {duration: 3.0, step: 0.1}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 3, d2: 3}}
rules:
  limits: {max_depth: 64, max_tools: 256}
  productions:
    - {match: tip, split: {into: 16, spread: 0.01, keep: true}}
limits: {max_vertices: 20000}
"""


def test_stacked_split_forever_growth_ends_in_a_budget_or_a_named_failure(tmp_path):
    """Sixteen laterals per step stacked on one apex, at the largest rule budget: it used to end in
    "internal error: LinAlgError: Singular matrix"."""
    done, rss = run_cli("run", str(_recipe(tmp_path, SPLIT_FOREVER)), "-o", str(tmp_path / "o"), "--quiet",
                        timeout=300)
    assert done.returncode == Exit.FAILED, done.stderr
    assert "internal error" not in done.stderr and "Traceback" not in done.stderr
    reason = json.loads((tmp_path / "o" / "forever" / "manifest.json").read_text())["reason"]
    assert reason.startswith("diverged at step") or "max_tools" in reason, reason
    assert done.cpu_seconds < 120 and 0 < rss < 600 * 1024, (done.cpu_seconds, rss)  # measured: 13 s, 250 MiB


# --------------------------------------------------------------------------------------------
# Operating-system faults
# --------------------------------------------------------------------------------------------


def _fail_under(monkeypatch, root: Path, name: str, code: int):
    """Make ``os.<name>`` raise ``OSError(code)`` for paths under ``root`` (the rest of the
    process, numba's cache included, is left alone)."""
    real = getattr(os, name)

    def failing(*args, **kw):
        if any(str(a).startswith(str(root)) for a in args[:2]):
            raise OSError(code, os.strerror(code), str(args[0]))
        return real(*args, **kw)

    monkeypatch.setattr(os, name, failing)


def _leftovers(folder: Path) -> list[Path]:
    return [p for p in folder.rglob(".*") if atomic.is_temp(p)] if folder.exists() else []


def test_a_full_disk_is_reported_as_such(tmp_path, monkeypatch, capsys):
    out = tmp_path / "o"
    recipe = _recipe(tmp_path)
    _fail_under(monkeypatch, out / "hostile" / "frames", "replace", errno.ENOSPC)  # the first frame's write
    assert main(["run", str(recipe), "-o", str(out), "--quiet"]) == Exit.SYSTEM
    err = capsys.readouterr().err
    assert "growcli run: hostile: the disk is full (ENOSPC) at " in err and "internal error" not in err, err
    assert _leftovers(out) == []
    m = json.loads((out / "hostile" / "manifest.json").read_text())
    assert m["status"] == "failed" and m["reason"].startswith("at step 2: the disk is full (ENOSPC)")


def test_a_full_disk_that_takes_the_manifest_too_is_still_reported(tmp_path, monkeypatch, capsys):
    out = tmp_path / "o"
    recipe = _recipe(tmp_path)
    assert main(["run", str(recipe), "-o", str(out), "--quiet"]) == Exit.OK
    _fail_under(monkeypatch, out, "replace", errno.ENOSPC)
    assert main(["run", str(recipe), "-o", str(tmp_path / "p"), "--quiet"]) == Exit.OK  # elsewhere: fine
    monkeypatch.undo()
    _fail_under(monkeypatch, tmp_path / "q", "replace", errno.ENOSPC)
    assert main(["run", str(recipe), "-o", str(tmp_path / "q"), "--quiet"]) == Exit.SYSTEM
    err = capsys.readouterr().err
    assert "the disk is full (ENOSPC)" in err and "internal error" not in err
    assert _leftovers(tmp_path / "q") == []


def test_a_full_disk_at_the_final_write_marks_the_manifest_failed(tmp_path, monkeypatch, capsys):
    """The final mesh is the run's largest write: a full disk there must not leave `running`."""
    out = tmp_path / "o"
    _fail_under(monkeypatch, out / "hostile" / "hostile.", "replace", errno.ENOSPC)  # not frames/, not the manifest
    assert main(["run", str(_recipe(tmp_path)), "-o", str(out), "--quiet"]) == Exit.SYSTEM
    assert "the disk is full (ENOSPC)" in capsys.readouterr().err
    m = json.loads((out / "hostile" / "manifest.json").read_text())
    assert m["status"] == "failed" and "the disk is full (ENOSPC)" in m["reason"], m["reason"]
    assert _leftovers(out) == []


def test_an_output_path_gone_mid_run_is_a_usage_error_naming_errno_and_path(tmp_path, monkeypatch, capsys):
    """A folder removed under a run (ENOENT at an output path) is the path's fault, not growcli's:
    exit 2 naming the errno and the path, never "internal error" (issue 26)."""
    out = tmp_path / "o"
    _fail_under(monkeypatch, out / "hostile" / "frames", "replace", errno.ENOENT)
    assert main(["run", str(_recipe(tmp_path)), "-o", str(out), "--quiet"]) == Exit.USAGE
    err = capsys.readouterr().err
    assert f"No such file or directory (ENOENT) at {out / 'hostile' / 'frames'}" in err and "internal error" not in err
    m = json.loads((out / "hostile" / "manifest.json").read_text())
    assert m["status"] == "failed" and m["reason"].startswith("at step 2: No such file or directory (ENOENT) at ")


@pytest.mark.parametrize("code, words", [(errno.EROFS, "the file system is read-only (EROFS)"),
                                         (errno.EACCES, "permission denied (EACCES)")])
def test_a_read_only_or_forbidden_output_folder_is_reported_as_such(tmp_path, monkeypatch, capsys, code, words):
    out = tmp_path / "o"
    _fail_under(monkeypatch, out, "mkdir", code)
    assert main(["run", str(_recipe(tmp_path)), "-o", str(out), "--quiet"]) == Exit.SYSTEM
    err = capsys.readouterr().err
    assert f"growcli run: hostile: {words} at {out}" in err and "internal error" not in err, err
    assert not out.exists()


def _without_root_file_access() -> None:
    """In a child about to exec: drop the capabilities that let root write through file modes
    (CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH) from its bounding set, so the program it runs as root
    meets a folder's mode as anyone would (prctl PR_CAPBSET_DROP; root holds CAP_SETPCAP for it)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (1, 2):  # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH
        if libc.prctl(24, cap, 0, 0, 0) != 0:  # PR_CAPBSET_DROP
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP) failed")


def test_a_chmod_read_only_folder_is_reported_as_such(tmp_path):
    """A real read-only folder (chmod 555). Root writes through a folder's mode, so as root (CI's
    containers) the child runs without that power: the test checks on every machine, never skips."""
    out = tmp_path / "o"
    out.mkdir()
    out.chmod(0o555)
    try:
        done, _ = run_cli("run", str(_recipe(tmp_path)), "-o", str(out), "--quiet",
                          preexec_fn=_without_root_file_access if os.geteuid() == 0 else None)
    finally:
        out.chmod(0o755)
    assert done.returncode == Exit.SYSTEM and "permission denied (EACCES)" in done.stderr, done.stderr
    assert list(out.iterdir()) == []


def test_other_commands_report_system_faults_too(tmp_path, monkeypatch, capsys):
    _fail_under(monkeypatch, tmp_path / "pics", "mkdir", errno.EROFS)
    mesh = tmp_path / "m.ply"
    from growcli.output import meshfile
    from growcli.primitives import make_primitive

    V, F = make_primitive("icosphere", radius=1.0, edge=0.5)
    meshfile.write_mesh(mesh, V, F)
    code = main(["render", str(mesh), "-o", str(tmp_path / "pics" / "x.png")])
    err = capsys.readouterr().err
    assert code in (Exit.SYSTEM, Exit.USAGE) and "internal error" not in err, err
    assert "read-only" in err.lower()


@pytest.mark.parametrize("first", ["1e6 0 0", "nan 0 0", "1e300 0 0"])
def test_a_mesh_file_beyond_the_scene_extent_is_refused_at_setup(tmp_path, capsys, first):
    obj = f"v {first}\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"
    (tmp_path / "far.obj").write_text(obj)
    (tmp_path / "r.yaml").write_text("name: far\nmesh: {file: far.obj, edge: 0.5}\ntime: {duration: 0.1, step: 0.1}\n")
    assert main(["run", str(tmp_path / "r.yaml"), "-o", str(tmp_path / "o"), "--quiet"]) == Exit.USAGE
    err = capsys.readouterr().err
    assert "internal error" not in err and "Traceback" not in err, err
    assert f"{tmp_path / 'r.yaml'}: mesh" in err, err
    if first == "1e6 0 0":  # the others the mesh reader refuses itself
        assert "coordinates up to 1e+06 in size, beyond the scene extent of 10000 model units" in err, err
    elif first == "1e300 0 0":  # its face areas overflow: the message says so, not "area near zero"
        assert "coordinates up to 1e+300 in size overflow the face areas; scale the mesh" in err, err
        assert "near zero" not in err, err
    else:
        assert "non-finite coordinate" in err, err
    assert not (tmp_path / "o").exists()
