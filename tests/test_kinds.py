"""Tool kinds behind one interface (issue 25): a kind defined in one module (tests/ring_kind.py) and
registered with one line runs through ``growcli tools``, ``validate``, ``run``, its events, the
checkpoint and ``--resume``, byte-identical to an uninterrupted run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from growcli.output import meshfile
from growcli.output import state as io
from growcli import recipe as rc
from growcli.cli import main
from growcli.exitcodes import Exit
from growcli.tools import registry

from resume import interrupted_after_first_checkpoint
from ring_kind import RingKind

RING = """\
name: ringed
seed: 2
mesh: {shape: icosphere, radius: 1.0, edge: 0.35}
material: {thickness: 0.03, pressure: 0.0}
time: {duration: 0.6, step: 0.2, frames: {every: 0.2}}
tools:
  - ring: {name: band, height: 0.0, width: 0.7, growth: 1.5, stiffness: 2.0}
events:
  - {at: 0.4, stop: {tool: band}}
output: {formats: [ply], attributes: [], preview: false}
"""


@pytest.fixture
def ring():
    registry.register(RingKind())  # the one registry line (it rebuilds the recipe schema)
    yield
    registry.unregister("ring")


def _write(tmp_path, text=RING, name="r.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_a_registered_kind_is_in_the_schema_and_the_reference(ring, capsys):
    assert list(rc.TOOL_KINDS)[-1] == "ring"
    assert main(["tools"]) == 0
    out = capsys.readouterr().out
    assert "ring:" in out and "height" in out and "stiffness" in out


def test_validate_takes_the_kind_and_holds_it_to_its_schema(ring, tmp_path, capsys):
    assert main(["validate", str(_write(tmp_path))]) == 0
    bad = _write(tmp_path, RING.replace("width: 0.7", "width: -0.7"), "bad.yaml")
    assert main(["validate", str(bad)]) == Exit.USAGE
    err = capsys.readouterr().err
    assert f"{bad}:7:" in err and "tools.0.ring.width" in err, err
    # a kind's setup refusal is validate's too, at its field's line
    off = _write(tmp_path, RING.replace("height: 0.0", "height: 5.0"), "off.yaml")
    assert main(["validate", str(off)]) == Exit.USAGE
    assert f"{off}:7:" in capsys.readouterr().err
    # an event the kind does not take is refused by validate (the ring takes stop and start only)
    split = _write(tmp_path, RING.replace("stop: {tool: band}", "split: {tool: band, into: 2, spread: 0.1}"), "s.yaml")
    assert main(["validate", str(split)]) == Exit.USAGE
    assert "only spots can split, and 'band' is a ring" in capsys.readouterr().err


def test_an_unregistered_kind_is_unknown(tmp_path, capsys):
    assert "ring" not in rc.TOOL_KINDS
    assert main(["validate", str(_write(tmp_path))]) == Exit.USAGE
    assert "tools.0" in capsys.readouterr().err


def _band_radius(V: np.ndarray) -> float:
    return float(np.linalg.norm(V[np.abs(V[:, 2]) < 0.2][:, :2], axis=1).mean())


@pytest.mark.e2e  # three runs of a 3-step recipe: left out of make test-fast, as tests/conftest.py's files
def test_the_kind_runs_stops_on_its_event_and_resumes_byte_identical(ring, tmp_path, monkeypatch):
    p = _write(tmp_path)
    assert main(["run", str(p), "-o", str(tmp_path / "full"), "--quiet"]) == 0
    d = tmp_path / "full" / "ringed"
    m = json.loads((d / "manifest.json").read_text())
    assert m["status"] == "done"
    V, _, _ = meshfile.read_mesh(d / "ringed.ply")
    V1, _, _ = meshfile.read_mesh(d / "frames" / "ringed.0001.ply")
    V2, _, _ = meshfile.read_mesh(d / "frames" / "ringed.0002.ply")
    V3 = V
    # the band grew (1.5 per unit time on the band: its girth rises), then stopped at t = 0.4
    assert _band_radius(V1) > 1.02 and _band_radius(V2) > _band_radius(V1) + 0.01
    assert abs(_band_radius(V3) - _band_radius(V2)) < 0.5 * (_band_radius(V2) - _band_radius(V1))
    arrays, meta = io.load_checkpoint(d / "checkpoint.npz")
    assert meta["tools"]["rings"] == [{"name": "band", "enabled": False}]
    interrupted_after_first_checkpoint(p, tmp_path / "k", monkeypatch)
    assert main(["run", str(p), "-o", str(tmp_path / "k"), "--quiet", "--resume"]) == 0
    for name in ("ringed.ply", "frames/ringed.0001.ply", "frames/ringed.0002.ply", "frames/ringed.0003.ply"):
        assert (tmp_path / "k" / "ringed" / name).read_bytes() == (d / name).read_bytes(), name


def test_a_kinds_stiffness_is_the_tool_sets(ring, tmp_path):
    from growcli.scene import engine_config, new_scene as set_up

    recipe = rc.load_recipe(_write(tmp_path))
    surf, tools = set_up(recipe, engine_config(recipe))
    k = tools.stiffness(surf)
    band = np.abs(surf.V[:, 2]) <= 0.35
    assert k is not None and np.all(k[band] == 2.0) and np.all(k[~band] == 1.0)


def test_a_recipe_with_an_assembled_entry_pickles(ring, tmp_path):
    """growcli batch hands recipes to worker processes: the entry models built from the registry pickle."""
    import pickle

    recipe = rc.load_recipe(_write(tmp_path))
    again = pickle.loads(pickle.dumps(recipe))
    assert type(again.tools[0]).__name__ == "RingTool" and again.resolved() == recipe.resolved()
