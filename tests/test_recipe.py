"""The recipe layer: YAML reading, schema, overrides, diagnostics, and the CLI's parsing."""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
import sys
import tempfile
import types
import typing
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from growcli import __version__, recipe as R
from growcli.recipe import schema as _schema
from growcli.schema import blocks as _blocks, sections as _sections, tool_parts as _tool_parts, yamltree as _yamltree
from growcli.cli import main, parse_frames_spec
from growcli.recipe import Diagnostic, Recipe, RecipeError, load_recipe

ROOT = Path(__file__).resolve().parent.parent
BAD = Path(__file__).resolve().parent / "bad_recipes"
DEMO = ROOT / "recipes" / "demo.yaml"
# What every line a failed validation prints must look like (DESIGN §3).
DIAG_LINE = re.compile(
    r'^(?P<file>.+?)(?::(?P<line>\d+):(?P<col>\d+))?: (?:(?P<path>(?:[^\s:"]|"(?:[^"\\]|\\.)*")+): )?(?P<msg>.+)$'
)

# Every section and every tool kind, valid.
FULL = """\
name: full.test-1
seed: 42
description: everything at once
mesh: {shape: icosphere, radius: 1.0, edge: 0.2}
material:
  young: 2
  poisson: 0.25
  thickness: 1e-2
  bending: mean_curvature
  pressure: -0.1
  pressure_mode: volume
  compression_pressure: .5
  plasticity: {threshold: 0.05, rate: 0.2}
  curvature_plasticity: 0.1
time: {duration: 2, step: 0.1, frames: {count: 3}}
solver: {method: ncg, tolerance: 1E-7, force_tolerance: 1e-5, max_iterations: 100, substeps: 2, perturbation: 0}
remesh: {enabled: true, split_ratio: 1.5, collapse_ratio: 0.6, every: 2}
growth: {d1: 1.1, d2: 1.0, angle: 30}
tools:
  - spot:
      name: tip
      at: {apex: [0, 0, 1]}
      radius: 0.5
      kernel: smooth
      growth: {d1: 1.3, d2: 1.2, angle: 45}
      activation: {keys: [[0, 0], [0.5, 1], [1.5, 1]], interpolation: smooth}
      twist: 15
  - curve:
      name: belt
      points: [{point: [1, 0, 0]}, {vertex: 3}, {apex: [0, 1, 0]}]
      closed: true
      radius: 0.1
      d_tangent: 1.2
      d_normal: 1.05
      normalize: {factor: 0.5}
      intensity: [1, 0.5, 1]
      time_offset: [0]
      pace: [1, 2]
  - curve: {name: cap, around: {apex: [0, 0, -1], distance: 0.3, arc: 180, heading: 90, plane: vertical}, radius: 0.05}
  - surface: {name: band, region: {height: {min: -0.2, max: 0.2}}, growth: {d1: 1.1, d2: 1.1}, pace: 0.5, time_offset: 0.2}
  - surface: {name: ribs, region: {sector: {width: 5, repeat: 8}}, rigid: true, stiffness: 10, enabled: false}
constraints:
  - pin: {select: {apex: [0, 0, -1]}}
  - plane: {select: {near: {at: {vertex: 0}, radius: 0.2}}, normal: [0, 0, 1]}
  - line: {select: {vertices: [1, 2]}, direction: [1, 0, 0]}
  - pin: {select: {sphere: {center: [0, 0, 0], radius: 0.1}}}
  - pin: {select: {box: {center: [0, 0, 0], size: [1, 1, 1]}}}
  - pin: {select: {all: true}}
colliders:
  - plane: {point: [0, 0, -2], normal: [0, 0, 1]}
  - sphere: {center: [3, 0, 0], radius: 0.5}
  - box: {center: [0, 3, 0], size: [1, 2, 3]}
  - capsule: {a: [0, 0, 3], b: [1, 0, 3], radius: 0.2}
contact: {enabled: true, stiffness: 5, rings: 2}
events:
  - {at: 0.5, split: {tool: tip, into: 3, spread: 0.2}}
  - {at: 1.0, stop: {tool: tip.2}}
  - {at: 1.0, start: {tool: ribs}}
  - {at: 2, split: {tool: tip.3, into: 2, spread: 0.1}}
limits: {max_vertices: 5000, max_seconds: 60}
output:
  formats: [ply, obj, glb, stl]
  attributes: [growth, strain, age, rest_ratio]
  lod: [0.5, 0.25]
  preview: {format: exr, size: 64, every_frame: true}
"""


def write(tmp_path: Path, text: str, name: str = "r.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def diagnostics(path: Path, *overrides: str, seed=None) -> list[Diagnostic]:
    with pytest.raises(RecipeError) as e:
        load_recipe(path, overrides, seed=seed)
    return e.value.diagnostics


# --------------------------------------------------------------------------------------------
# The bad-recipe corpus: each file states its expected diagnostics in `# expect:` lines
# --------------------------------------------------------------------------------------------

EXPECT = re.compile(r"# expect: (\d+):(\d+) (\S+) \| (.+)")
CORPUS = sorted(BAD.glob("*.yaml"))


def test_corpus_has_at_least_30_distinct_mistakes():
    assert len(CORPUS) >= 30
    for f in CORPUS:
        assert EXPECT.search(f.read_text()), f"{f.name} has no '# expect:' line"


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_bad_recipe(path: Path, capsys):
    expected = [EXPECT.fullmatch(line.strip()) for line in path.read_text().splitlines() if line.startswith("# expect:")]
    assert all(expected), "malformed expect line"
    assert main(["validate", str(path)]) == 2
    out, err = capsys.readouterr()
    assert "OK" not in out and "Traceback" not in err
    lines = err.splitlines()
    # Exactly the expected diagnostics: nothing spurious.
    assert len(lines) == len(expected), err
    for m in expected:
        line, col, field, text = m.groups()
        text = text.replace("{dir}", str(BAD.resolve()))
        prefix = f"{path}:{line}:{col}: " + ("" if field == "-" else f"{field}: ")
        assert any(ln.startswith(prefix) and text in ln for ln in lines), f"want {prefix}…{text}\ngot:\n{err}"
    for ln in lines:
        assert DIAG_LINE.match(ln), ln


def test_all_errors_reported_in_file_order():
    diags = diagnostics(BAD / "many_errors.yaml")
    assert [d.path for d in diags] == ["mesh.radius", "material.thickness", "time.step", "output.formats.0"]
    assert [d.line for d in diags] == sorted(d.line for d in diags)


# --------------------------------------------------------------------------------------------
# YAML reading
# --------------------------------------------------------------------------------------------


def _scalar(text: str):
    node = yaml.compose(f"v: {text}", Loader=_yamltree.PositionLoader)
    return _yamltree.scalar(node.value[0][1])


@pytest.mark.parametrize(
    "text, value",
    [
        ("1e-3", 1e-3), ("1E5", 1e5), (".5", 0.5), ("-2.", -2.0), ("+1.5e+2", 150.0), ("3", 3),
        ("0o17", 15), ("0x1f", 31), ("-7", -7), ("true", True), ("False", False), ("~", None),
        ("null", None), ("", None), ("yes", "yes"), ("no", "no"), ("on", "on"), ("off", "off"),
        ("y", "y"), ("n", "n"), ("1_000", "1_000"), ("1:30", "1:30"), ("2024-01-01", "2024-01-01"),
        ('"1"', "1"), ("!!float 2", 2.0), ("!!str 2", "2"),
    ],
)
def test_yaml_1_2_scalars(text, value):
    got = _scalar(text)
    assert got == value and type(got) is type(value)


def test_yaml_inf_nan_are_floats():
    assert _scalar(".inf") == float("inf") and _scalar("-.inf") == float("-inf")
    assert _scalar(".nan") != _scalar(".nan")


def test_exponent_floats_validate(tmp_path):
    r = load_recipe(write(tmp_path, "name: a\nmesh: {shape: disc, edge: 1e-1}\ntime: {duration: 1E0, step: .5}\nsolver: {tolerance: 1e-3}\n"))
    assert r.solver.tolerance == 1e-3 and r.mesh.edge == 0.1 and r.time.step == 0.5


def test_aliases_work_and_merge_keys_are_rejected(tmp_path):
    r = load_recipe(write(tmp_path, "name: a\nmesh: {shape: disc, edge: &e 0.2}\ntime: {duration: 1, step: 0.5}\nremesh: {edge: *e}\n"))
    assert r.remesh.edge == 0.2
    base = "name: a\nmesh: {shape: disc, edge: 0.2}\ntime: {duration: 1, step: 0.5}\n"
    d = diagnostics(write(tmp_path, base + "solver: &s {method: ncg}\nremesh:\n  <<: *s\n"))
    assert len(d) == 1 and d[0].path == "remesh.<<" and "merge keys" in d[0].message and d[0].line == 6


def test_recursive_alias_is_an_error(tmp_path):
    d = diagnostics(write(tmp_path, "name: a\nmesh: {shape: disc, edge: 0.2}\ntime: {duration: 1, step: 0.5}\ndescription: &x [*x]\n"))
    assert any("recursive alias" in x.message for x in d)


def test_duplicate_keys_report_both_lines(tmp_path):
    d = diagnostics(write(tmp_path, "name: a\nmesh: {shape: disc, edge: 0.2}\nname: b\ntime: {duration: 1, step: 0.5}\n"))
    assert [(x.line, x.col, x.path) for x in d] == [(3, 1, "name")]
    assert "first defined at line 1" in d[0].message


def test_unreadable_and_non_utf8_files(tmp_path):
    d = diagnostics(tmp_path / "nope.yaml")
    assert d[0].line is None and "cannot read" in d[0].message
    p = tmp_path / "latin.yaml"
    p.write_bytes(b"name: a\ndescription: caf\xe9\n")
    d = diagnostics(p)
    assert (d[0].line, d[0].col) == (2, 17) and "UTF-8" in d[0].message


def test_control_character(tmp_path):
    d = diagnostics(write(tmp_path, "name: a\ndescription: x\x07y\n"))
    assert (d[0].line, d[0].col) == (2, 15) and "control character" in d[0].message


def test_bom_is_accepted(tmp_path):
    p = tmp_path / "bom.yaml"
    p.write_bytes(b"\xef\xbb\xbf" + DEMO.read_bytes())
    assert load_recipe(p).name == "demo"


# --------------------------------------------------------------------------------------------
# Valid recipes, defaults, derived values
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", sorted((ROOT / "recipes").glob("*.yaml")), ids=lambda p: p.stem)
def test_shipped_recipes_validate(path, capsys):
    assert main(["validate", str(path)]) == 0
    assert capsys.readouterr().out == f"OK {path}\n"


def test_full_recipe(tmp_path):
    r = load_recipe(write(tmp_path, FULL))
    assert r.name == "full.test-1" and r.seed == 42
    assert r.material.young == 2.0 and isinstance(r.material.young, float)
    assert r.material.plasticity == R.Plasticity(threshold=0.05, rate=0.2)
    assert r.time.n_steps == 20 and r.time.frame_steps() == (7, 13, 20)
    assert r.remesh.edge == 0.2 and r.contact.distance == pytest.approx(0.1)
    assert isinstance(r.growth, R.TensorGrowth) and r.growth.angle == 30
    kinds = [R.tool_kind(t) for t in r.tools]
    assert kinds == ["spot", "curve", "curve", "surface", "surface"]
    assert r.tool_names() == ["tip", "belt", "cap", "band", "ribs"]
    spot, belt, cap = (R.tool_body(t) for t in r.tools[:3])
    assert isinstance(spot.at, R.ApexSel) and isinstance(spot.activation, R.Keys)
    assert belt.closed is True and cap.closed is False  # cap: a 180° arc
    assert isinstance(belt.points[0], R.PointSel) and isinstance(belt.points[1], R.VertexSel)
    assert [R.event_action(e) for e in r.events] == ["split", "stop", "start", "split"]
    assert r.output.preview == R.Preview(enabled=True, format="exr", size=64, every_frame=True)
    assert r.source == tmp_path / "r.yaml"


def test_defaults_of_a_minimal_recipe(tmp_path):
    r = load_recipe(write(tmp_path, "name: m\nmesh: {shape: disc, edge: 0.1}\ntime: {duration: 3, step: 1}\n"))
    assert r.seed == 0 and r.mesh.radius == 1.0
    assert r.time.frames == R.FramesEvery(every=3.0) and r.time.frame_steps() == (3,)
    assert r.material == R.Material() and r.solver == R.Solver() and r.limits == R.Limits()
    assert r.remesh.edge == 0.1 and r.remesh.split_ratio == pytest.approx(4 / 3)
    assert r.output.formats == ["ply"] and r.output.preview.enabled is False
    assert r.contact.enabled is False and r.tools == [] and r.events == []


def test_frame_steps():
    t = R.Time(duration=2.0, step=0.1, frames={"every": 0.5})
    assert t.frame_steps() == (5, 10, 15, 20)
    assert t.frame_times() == pytest.approx((0.5, 1.0, 1.5, 2.0))
    assert R.Time(duration=1.0, step=0.1, frames={"every": 0.3}).frame_steps() == (3, 6, 9)
    assert R.Time(duration=1.0, step=0.1, frames={"count": 3}).frame_steps() == (3, 7, 10)
    # Distinct steps even where round-half-even would collide (2.5 and 3.5 of 7 steps).
    steps = R.Time(duration=7, step=1, frames={"count": 2}).frame_steps()
    assert steps == (4, 7)
    for n in range(1, 30):
        for c in range(1, n + 1):
            s = R.Time(duration=n, step=1, frames={"count": c}).frame_steps()
            assert len(set(s)) == c and s[-1] == n and s == tuple(sorted(s))


def test_preview_shorthand(tmp_path):
    base = "name: m\nmesh: {shape: disc, edge: 0.1}\ntime: {duration: 1, step: 1}\n"
    assert load_recipe(write(tmp_path, base + "output: {preview: true}\n")).output.preview == R.Preview()
    assert load_recipe(write(tmp_path, base + "output: {preview: false}\n")).output.preview == R.Preview(enabled=False)


def test_mesh_file_relative_to_recipe(tmp_path):
    (tmp_path / "meshes").mkdir()
    mesh = tmp_path / "meshes" / "tri.ply"
    mesh.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                    "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    sub = tmp_path / "recipes"
    sub.mkdir()
    r = load_recipe(write(sub, "name: f\nmesh: {file: ../meshes/tri.ply, edge: 0.1}\ntime: {duration: 1, step: 1}\n"))
    assert r.mesh.file == mesh.resolve() and r.mesh.file.is_absolute()


def test_split_children_are_tools_for_later_events(tmp_path):
    base = ("name: s\nmesh: {shape: icosphere, edge: 0.2}\ntime: {duration: 1, step: 0.1}\n"
            "tools:\n  - spot: {name: a, at: {vertex: 0}, radius: 0.3, growth: {d1: 1.1, d2: 1.1}}\n")
    ok = base + "events:\n  - {at: 0.5, stop: {tool: a.1}}\n  - {at: 0.2, split: {tool: a, into: 2, spread: 0.1}}\n"
    assert len(load_recipe(write(tmp_path, ok)).events) == 2  # time order, not list order
    early = base + "events:\n  - {at: 0.1, stop: {tool: a.1}}\n  - {at: 0.2, split: {tool: a, into: 2, spread: 0.1}}\n"
    d = diagnostics(write(tmp_path, early))
    assert [(x.line, x.path) for x in d] == [(7, "events.0.stop.tool")] and "unknown tool 'a.1'" in d[0].message


def test_tool_with_other_errors_still_counts_as_defined(tmp_path):
    text = ("name: s\nmesh: {shape: icosphere, edge: 0.2}\ntime: {duration: 1, step: 0.1}\n"
            "tools:\n  - spot: {name: a, at: {vertex: 0}, radius: -1, growth: {d1: 1.1, d2: 1.1}}\n"
            "events:\n  - {at: 0.5, stop: {tool: a}}\n")
    assert [x.path for x in diagnostics(write(tmp_path, text))] == ["tools.0.spot.radius"]


def test_activation_after_the_end(tmp_path):
    text = ("name: s\nmesh: {shape: icosphere, edge: 0.2}\ntime: {duration: 1, step: 0.1}\n"
            "tools:\n  - spot: {name: a, at: {vertex: 0}, radius: 1, growth: {d1: 1.1, d2: 1.1}, activation: {start: 2}}\n")
    d = diagnostics(write(tmp_path, text))
    assert [x.path for x in d] == ["tools.0.spot.activation.start"] and "after the end of the run" in d[0].message


# --------------------------------------------------------------------------------------------
# resolved(), sha256
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("text", [FULL, DEMO.read_text()], ids=["full", "demo"])
def test_resolved_round_trip(tmp_path, text):
    r = load_recipe(write(tmp_path, text))
    res = r.resolved()
    assert json.loads(json.dumps(res)) == res  # JSON-ready
    again = Recipe.model_validate(res, context={"base_dir": tmp_path})
    assert again.resolved() == res
    # The dump is itself a recipe that the loader reads back to the same parameters.
    r2 = load_recipe(write(tmp_path, yaml.safe_dump(res, sort_keys=False), "resolved.yaml"))
    assert r2.resolved() == res
    # Defaults are filled in, not left out.
    assert res["remesh"]["edge"] == r.mesh.edge and res["tools"][0]["spot"]["enabled"] is True
    assert res["rules"] is None and "texture" not in json.dumps(res)


def test_sha256_is_of_the_file_bytes(tmp_path):
    p = write(tmp_path, DEMO.read_text() + "# a comment changes the hash\n")
    r = load_recipe(p)
    assert r.sha256 == hashlib.sha256(p.read_bytes()).hexdigest()
    assert r.sha256 != load_recipe(DEMO).sha256
    o = load_recipe(p, ["mesh.edge=0.2"], seed=5)
    assert o.sha256 == r.sha256 and o.overrides == ("mesh.edge=0.2", "seed=5")


# --------------------------------------------------------------------------------------------
# --set and --seed
# --------------------------------------------------------------------------------------------


def test_set_scalars_lists_and_mappings():
    r = load_recipe(DEMO, ["mesh.edge=0.2", "output.formats=[ply,obj]", "time.frames={count: 4}",
                           "tools.0.spot.radius=0.3", "solver.method=ncg", "description="])
    assert r.mesh.edge == 0.2 and r.remesh.edge == 0.2
    assert r.output.formats == ["ply", "obj"] and r.time.frames == R.FramesCount(count=4)
    assert R.tool_body(r.tools[0]).radius == 0.3 and r.solver.method == "ncg" and r.description is None


def test_set_creates_missing_sections(tmp_path):
    p = write(tmp_path, "name: m\nmesh: {shape: disc, edge: 0.1}\ntime: {duration: 1, step: 1}\n")
    r = load_recipe(p, ["contact.enabled=true", "growth.uniform=1.2"])
    assert r.contact.enabled is True and r.growth == R.UniformGrowth(uniform=1.2)


def test_set_errors_name_the_override():
    d = diagnostics(DEMO, "mesh.edge=abc")
    assert [str(x) for x in d] == ["--set mesh.edge=abc: mesh.edge: got the string 'abc' (expected a number)"]
    d = diagnostics(DEMO, "mesh.edgee=1")
    assert str(d[0]).startswith("--set mesh.edgee=1: mesh.edgee: unknown key 'edgee' (did you mean 'edge'?")
    d = diagnostics(DEMO, "nosuch.deep.key=1")
    assert str(d[0]).startswith("--set nosuch.deep.key=1: nosuch: unknown key 'nosuch'")
    d = diagnostics(DEMO, "output.formats=[ply, fbx]")
    assert str(d[0]).startswith("--set output.formats=[ply, fbx]: output.formats.1: got the string 'fbx'")


@pytest.mark.parametrize(
    "override, words",
    [
        ("mesh.edge", "expected key.path=value"),
        ("=1", "is not a key path"),
        ("mesh..edge=1", "is not a key path"),
        ("tools.5.spot.radius=1", "item 5 does not exist (tools has 1 item)"),
        ("tools.x=1", "tools is a list (expected an item number"),
        ("name.first=x", "name is the string 'demo', not a mapping or list"),
        ("mesh.edge=[1, 2", "cannot read the value"),
        ("mesh={shape: disc, edge: 0.1, edge: 0.2}", "duplicate key 'edge'"),
        ("rules=[]", "got a list of 0 items (expected a mapping)"),
    ],
)
def test_bad_overrides(override, words):
    d = diagnostics(DEMO, override)
    assert len(d) == 1 and d[0].file == f"--set {override}" and d[0].line is None
    assert words in d[0].message


def test_a_mesh_path_in_a_symlink_loop_is_a_recipe_error(tmp_path, capsys):
    (tmp_path / "a.ply").symlink_to(tmp_path / "b.ply")
    (tmp_path / "b.ply").symlink_to(tmp_path / "a.ply")
    r = tmp_path / "r.yaml"
    r.write_text("name: x\nmesh: {file: a.ply, edge: 0.2}\ntime: {duration: 1.0, step: 0.1}\n")
    assert main(["validate", str(r)]) == 2
    err = capsys.readouterr().err
    assert f"{r}:2:14: mesh.file: cannot resolve" in err and "symlink loop" in err and "internal" not in err


def test_a_recipe_over_the_size_limit_is_refused_unread(tmp_path, capsys):
    r = tmp_path / "big.yaml"
    r.write_text(DEMO.read_text() + "# " + "x" * R.MAX_RECIPE_BYTES + "\n")
    assert main(["validate", str(r)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{r}:1:1: the recipe is ") and f"(at most {R.MAX_RECIPE_BYTES:,}" in err


def test_an_override_nested_too_deeply_is_refused():
    d = diagnostics(DEMO, "seed=" + "[" * 3000 + "1" + "]" * 3000)
    assert len(d) == 1 and d[0].message == "the value is nested more than 32 levels deep"


def test_messages_quote_a_bounded_excerpt_of_huge_input(capsys):
    key = "k" * 100_000
    assert main(["validate", str(DEMO), "--set", f"{key}=1"]) == 2
    err = capsys.readouterr().err
    assert "unknown key" in err and len(err) < 2000 and "Traceback" not in err


def test_override_replaces_positions_of_the_old_value():
    # The file's mesh is replaced whole: an error inside the new one is the override's, not the file's.
    d = diagnostics(DEMO, "mesh={shape: disc, radius: -1, edge: 0.1}")
    assert [(x.file, x.path) for x in d] == [("--set mesh={shape: disc, radius: -1, edge: 0.1}", "mesh.radius")]


def test_override_errors_after_file_errors_in_given_order(tmp_path):
    p = write(tmp_path, "name: m\nmesh: {shape: disc, edge: 0.1}\ntime: {duration: 1, step: 1}\nseed: x\n")
    d = diagnostics(p, "solver.substeps=0", "mesh.radius=no")
    assert [x.path for x in d] == ["seed", "solver.substeps", "mesh.radius"]


def test_seed_override():
    assert load_recipe(DEMO, seed=9).seed == 9
    assert load_recipe(DEMO, ["seed=3"], seed=4).seed == 4
    d = diagnostics(DEMO, seed=-1)
    assert [str(x) for x in d] == ["--seed -1: seed: got the integer -1 (expected >= 0)"]


def test_validate_with_set(capsys):
    assert main(["validate", "--set", "mesh.edge=0.3", str(DEMO)]) == 0
    assert main(["validate", "--set", "mesh.edge=-1", str(DEMO)]) == 2
    assert "--set mesh.edge=-1: mesh.edge: got the integer -1 (expected > 0)" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# --frames
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "spec, frames",
    [
        ("5", (5,)),
        ("1-5", (1, 2, 3, 4, 5)),
        ("1-10x3", (1, 4, 7, 10)),
        ("1-100x2", tuple(range(1, 100, 2))),
        ("1,3,9-12", (1, 3, 9, 10, 11, 12)),
        (" 3 , 1,2-2 ", (1, 2, 3)),
        ("4-4x5", (4,)),
    ],
)
def test_frames_spec(spec, frames):
    assert parse_frames_spec(spec) == frames


@pytest.mark.parametrize(
    "spec, words",
    [("", "empty"), ("0", "numbered from 1"), ("5-3", "ends before it starts"), ("1-9x0", "step must be"),
     ("a", "not a frame"), ("1-", "not a frame"), ("1,,2", "not a frame"), ("5x2", "not a frame"),
     ("-3", "not a frame"), ("1.5", "not a frame"), ("1-9999999", "go up to")],
)
def test_bad_frames_spec(spec, words):
    with pytest.raises(ValueError, match=re.escape(words)):
        parse_frames_spec(spec)


# --------------------------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------------------------


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"growcli {__version__}"


def test_python_dash_m():
    p = subprocess.run([sys.executable, "-m", "growcli", "validate", str(DEMO), str(BAD / "bad_lod.yaml")],
                       capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert p.returncode == 2 and f"OK {DEMO}" in p.stdout
    assert "output.lod.1: got the number 1.5" in p.stderr and "Traceback" not in p.stderr


@pytest.mark.parametrize("argv", [[], ["bogus"], ["validate"], ["run"], ["run", "r.yaml", "--log-format", "xml"],
                                  ["run", "r.yaml", "--seed", "abc"], ["validate", "--nope", "r.yaml"]])
def test_usage_errors(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "usage:" in err and "Traceback" not in err


def test_help(capsys):
    assert main(["run", "--help"]) == 0
    out = capsys.readouterr().out
    for opt in ("-o DIR", "--seed N", "--set KEY.PATH=VALUE", "--frames SPEC", "--quiet", "--log-format", "--resume"):
        assert opt in out


def test_validate_many_files(tmp_path, capsys):
    assert main(["validate", str(DEMO), str(BAD / "poisson_half.yaml"), str(tmp_path / "missing.yaml")]) == 2
    out, err = capsys.readouterr()
    assert out == f"OK {DEMO}\n"
    assert "poisson_half.yaml:4:33: material.poisson" in err and f"{tmp_path / 'missing.yaml'}: cannot read" in err


@pytest.fixture
def fake_engine(monkeypatch):
    """A stand-in growcli.run recording what the CLI hands it."""
    calls = []
    mod = types.ModuleType("growcli.run")

    def run_recipe(recipe, args):
        calls.append((recipe, args))
        return mod.code

    mod.run_recipe, mod.code = run_recipe, 0
    monkeypatch.setitem(sys.modules, "growcli.run", mod)
    return mod, calls


def test_run_dispatches_to_the_engine(fake_engine, tmp_path):
    mod, calls = fake_engine
    argv = ["run", str(DEMO), "-o", str(tmp_path), "--seed", "5", "--set", "mesh.edge=0.2", "--frames", "1-3x2",
            "--quiet", "--log-format", "json", "--resume"]
    assert main(argv) == 0
    (recipe, args), = calls
    assert recipe.seed == 5 and recipe.mesh.edge == 0.2 and recipe.overrides == ("mesh.edge=0.2", "seed=5")
    assert args.frames == (1, 3) and args.output == str(tmp_path)
    assert args.quiet and args.resume and args.log_format == "json"
    mod.code = 1
    assert main(["run", str(DEMO)]) == 1  # a failed run's exit code passes through


def test_run_stops_before_the_engine_on_bad_input(fake_engine, capsys):
    _, calls = fake_engine
    assert main(["run", str(BAD / "bad_lod.yaml")]) == 2
    assert main(["run", str(DEMO), "--frames", "2-x"]) == 2
    assert main(["run", str(DEMO), "--frames", "7"]) == 2  # the demo makes 6 frames
    err = capsys.readouterr().err
    assert "output.lod.1" in err and "--frames 2-x:" in err and "frame 7 is past the last frame (the recipe makes 6)" in err
    assert calls == []


def test_internal_errors_are_reported_not_raised(fake_engine, monkeypatch, capsys):
    mod, _ = fake_engine

    def broken(recipe, args):
        raise RuntimeError("boom")

    mod.run_recipe = broken
    monkeypatch.delenv("GROWCLI_DEBUG", raising=False)
    assert main(["run", str(DEMO)]) == 1
    err = capsys.readouterr().err
    assert "internal error: RuntimeError: boom" in err and "Traceback" not in err
    monkeypatch.setenv("GROWCLI_DEBUG", "1")
    with pytest.raises(RuntimeError, match="boom"):
        main(["run", str(DEMO)])


# --------------------------------------------------------------------------------------------
# Docs cover the schema
# --------------------------------------------------------------------------------------------


def _schema_models() -> list[type[BaseModel]]:
    """Every model of the recipe schema: the building blocks', the recipe's and each tool kind's body."""
    models = [m for mod in (_blocks, _sections, _tool_parts, _schema) for m in vars(mod).values()
              if isinstance(m, type) and issubclass(m, BaseModel) and m.__module__ == mod.__name__]
    return models + [body for _, body in R.TOOL_KINDS.values()]


def _doc_sections(text: str) -> list[tuple[int, str, list[str], list[str]]]:
    """The headings of a markdown page outside code fences: (level, title, own lines up to the next
    heading, full lines up to the next heading of the same or a higher level)."""
    lines, fenced, heads = text.splitlines(), False, []
    for i, line in enumerate(lines):
        fenced ^= line.startswith("```")
        if not fenced and (m := re.match(r"(#+) (.+)", line)):
            heads.append((i, len(m[1]), m[2].strip()))
    out = []
    for k, (i, level, title) in enumerate(heads):
        own = heads[k + 1][0] if k + 1 < len(heads) else len(lines)
        full = next((j for j, lv, _ in heads[k + 1:] if lv <= level), len(lines))
        out.append((level, title, lines[i:own], lines[i:full]))
    return out


def _anchor(title: str) -> str:
    return re.sub(r"[^a-z0-9 _-]", "", title.lower()).replace(" ", "-")


def _models_in(annotation) -> list[type[BaseModel]]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for a in typing.get_args(annotation) for m in _models_in(a)]


def _undocumented_fields(docs: str) -> list[str]:
    """Every recipe field, from the schema reached from ``Recipe``, named (backticked) where its
    block is documented: the section a field's table row links to in its type cell
    (``[texture](#texture)``) and that row, else the subsection named after the field with its parents' own text (a `spot` under
    `tools`, whose intro lists the fields every tool has), else the parent block's own section."""
    secs = _doc_sections(docs)
    by_anchor = {_anchor(t): k for k, (_, t, _, _) in enumerate(secs)}

    def link(chunks: list[list[str]], field: str) -> tuple[str, str] | None:
        """The first table row whose first cell names ``field``, and the section its type cell
        links to: (the row, the anchor), or None."""
        ln = next((ln for c in chunks for ln in c if re.match(rf"\|[^|]*`{field}`", ln)), "||")
        m = re.search(r"\]\(#([a-z0-9_-]+)\)", ln.split("|")[2])
        return (ln, m[1]) if m else None

    def child(chunks_at: list[int], field: str) -> int | None:
        for k in chunks_at:
            level = secs[k][0]
            for j in range(k + 1, len(secs)):
                if secs[j][0] <= level:
                    break
                if secs[j][0] == level + 1 and secs[j][1].lower() == field:
                    return j
        return None

    missing, seen = [], set()
    top = by_anchor["top-level"]
    stack: list[tuple[type[BaseModel], str, list[int], list[list[str]]]] = [(Recipe, "", [top], [secs[top][2]])]
    while stack:
        model, path, heads, chunks = stack.pop()
        if (model, path) in seen:
            continue
        seen.add((model, path))
        for field, info in model.model_fields.items():
            where = f"{path}.{field}".lstrip(".")
            if not any(f"`{field}`" in ln for c in chunks for ln in c):
                missing.append(f"{where} ({model.__name__}, in {' / '.join(secs[k][1] for k in heads)})")
            subs = _models_in(info.annotation)
            if not subs or where.count(".") > 10:
                continue
            linked = link(chunks, field)
            if linked and linked[1] in by_anchor:
                k = by_anchor[linked[1]]
                nxt = ([k], [secs[k][3], [linked[0]]])
            elif (k := child(heads, field)) is not None:
                nxt = ([k, *heads], [secs[k][3], *(secs[h][2] for h in heads)])
            else:
                nxt = (heads, chunks)
            stack.extend((m, where, *nxt) for m in subs)
    return sorted(set(missing))


def test_docs_name_every_field_in_its_own_section():
    docs = (ROOT / "docs" / "recipes.md").read_text()
    missing = _undocumented_fields(docs)
    assert not missing, "\n".join(missing)
    mesh = next(s[3] for s in _doc_sections(docs) if s[1] == "mesh")
    assert all(any(f"`{shape}`" in ln for ln in mesh) for shape in R.SHAPES)


def test_the_docs_check_finds_a_field_documented_only_elsewhere():
    """The check can fail: `track` named only in the curve section is not a spot's field documented."""
    docs = (ROOT / "docs" / "recipes.md").read_text()
    spot = docs[docs.index("### spot"):docs.index("### curve")]
    moved = docs.replace(spot, spot.replace("`track`", "`trak`")).replace("### curve\n", "### curve\n\n`track`\n")
    assert any(m.startswith("tools.spot.track ") for m in _undocumented_fields(moved)), _undocumented_fields(moved)


# --------------------------------------------------------------------------------------------
# Property: mutated recipes give 0 or 2, never an exception, and well-formed diagnostics
# --------------------------------------------------------------------------------------------

# demo's mesh coarser: a mutant that loads is also set up by validate (its mesh built, its tools resolved)
BASES = [yaml.safe_load(FULL), {**yaml.safe_load(DEMO.read_text()), "mesh": {"shape": "icosphere", "radius": 1.0,
                                                                          "edge": 0.3}}]

junk = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats() | st.text(max_size=8)
    | st.sampled_from(["yes", "1e-3", "-1", "0", "spot", "tip", "ply", "", "[", "{a: 1}"]),
    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=6), c, max_size=3),
    max_leaves=6,
)


def _paths(x, prefix=()):
    yield prefix
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _paths(v, prefix + (i,))


def _mutate(tree, path, op, value, key):
    import copy

    tree = copy.deepcopy(tree)
    if not path:
        return value if op == "replace" else tree
    parent = tree
    for k in path[:-1]:
        parent = parent[k]
    last = path[-1]
    if op == "delete":
        del parent[last]
    elif op == "replace":
        parent[last] = value
    elif op == "rename" and isinstance(parent, dict):
        parent[f"{last}{key}"] = parent.pop(last)
    elif op == "insert" and isinstance(parent[last], dict):
        parent[last][key] = value
    elif op == "wrap":
        parent[last] = [parent[last]]
    return tree


def _check_validate(path: Path):
    from growcli.exitcodes import SetupError
    from growcli.scene import check_setup

    try:
        recipe = load_recipe(path)
        ok = True
    except RecipeError as e:  # the only exception allowed
        ok = False
        assert e.diagnostics
        for d in e.diagnostics:
            assert d.file == str(path) and d.message
            assert d.line is None or (d.line >= 1 and d.col >= 1)
            assert DIAG_LINE.match(str(d)), str(d)
    if ok:
        try:  # what run refuses before its first step (a selector past the mesh, ...)
            check_setup(recipe)
        except SetupError as e:
            ok = False
            assert DIAG_LINE.match(str(R.setup_diagnostic(recipe, str(e)))), str(e)
    assert main(["validate", str(path)]) == (0 if ok else 2)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    base=st.sampled_from(range(len(BASES))),
    data=st.data(),
    op=st.sampled_from(["delete", "replace", "rename", "insert", "wrap"]),
    value=junk,
    key=st.text(min_size=1, max_size=4),
)
def test_mutated_trees_never_crash(base, data, op, value, key):
    tree = BASES[base]
    path = data.draw(st.sampled_from(list(_paths(tree))))
    mutated = _mutate(tree, path, op, value, key)
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "m.yaml"
        p.write_text(yaml.safe_dump(mutated, sort_keys=False, allow_unicode=True))
        _check_validate(p)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    base=st.sampled_from([FULL, DEMO.read_text().replace("edge: 0.1}", "edge: 0.3}")]),  # coarse: BASES
    data=st.data(),
    insert=st.lists(st.sampled_from(list("\t :-[]{},'\"#&*!%@`|>?\n0e.\x00é") + ["yes", "  "]), max_size=4).map("".join),
    cut=st.integers(0, 12),
)
def test_mutated_text_never_crashes(base, data, insert, cut):
    at = data.draw(st.integers(0, len(base)))
    text = base[:at] + insert + base[at + cut:]
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "m.yaml"
        p.write_text(text)
        _check_validate(p)


@pytest.mark.slow  # 100 random overrides, 6 CPU-seconds; the fast loop keeps test_bad_overrides' fixed cases
@settings(max_examples=100, deadline=None)
@given(
    key=st.sampled_from([p for p in _paths(BASES[1]) if p]).map(lambda p: ".".join(map(str, p)))
    | st.text(alphabet="abcdefgimnorst.0123_", min_size=1, max_size=12),
    value=st.text(max_size=10) | junk.map(lambda v: yaml.safe_dump(v, default_flow_style=True).strip().removesuffix("...").strip()),
)
def test_random_overrides_never_crash(key, value):
    text = f"{key}={value}"
    try:
        load_recipe(DEMO, [text])
    except RecipeError as e:
        assert all(d.line is None or d.file == str(DEMO) for d in e.diagnostics)
    assert main(["validate", "--set", text, str(DEMO)]) in (0, 2)


def test_step_count_is_bounded(tmp_path):
    d = diagnostics(write(tmp_path, "name: m\nmesh: {shape: disc, edge: 0.1}\ntime: {duration: 1e4, step: 1e-3}\n"))
    assert [(x.line, x.path) for x in d] == [(3, "time.step")] and "more than 1,000,000" in d[0].message


def test_tools_command_lists_every_field_from_the_schema(capsys):
    from growcli import recipe as rc

    assert main(["tools"]) == 0
    out = capsys.readouterr().out
    for kind, model in (("spot", rc.Spot), ("curve", rc.Curve), ("surface", rc.Surface)):
        assert f"{kind}:" in out
        for name in model.model_fields:
            assert f"  {name} " in out, (kind, name)
    assert 'kernel       gaussian | smooth | linear | constant  [default "gaussian"]' in out
    assert "radius       number (> 0)  [required]" in out


# --------------------------------------------------------------------------------------------
# Every enumerated choice offers the closest one
# --------------------------------------------------------------------------------------------


def _literal_fields():
    import typing

    models = _schema_models()
    for m in models:
        for name, f in m.model_fields.items():
            tp = f.annotation
            while typing.get_origin(tp) in (typing.Annotated, typing.Union, types.UnionType, list):
                args = [a for a in typing.get_args(tp) if a is not type(None)]
                tp = args[0]
            if typing.get_origin(tp) is typing.Literal and all(isinstance(a, str) for a in typing.get_args(tp)):
                yield m, name, list(typing.get_args(tp))


LITERALS = list(_literal_fields())


def test_there_are_enumerated_fields_to_check():
    assert len(LITERALS) >= 10 and any(name == "kernel" for _, name, _ in LITERALS)


@pytest.mark.parametrize("model, name, choices", LITERALS, ids=[f"{m.__name__}.{n}" for m, n, _ in LITERALS])
def test_every_enumerated_choice_says_did_you_mean(model, name, choices):
    from pydantic import ValidationError

    from growcli.recipe.messages import message_text

    choice = max(choices, key=len)
    typo = choice[:-1] if len(choice) > 3 else choice + "x"  # one letter off
    annotation = model.model_fields[name].annotation
    value = [typo] if "list" in str(annotation) else typo
    with pytest.raises(ValidationError) as e:
        model.model_validate({name: value})
    errs = [x for x in e.value.errors(include_url=False) if x["type"] == "literal_error" and x["input"] == typo]
    assert errs, e.value
    assert f"did you mean {choice!r}?" in message_text(errs[0])[0]
