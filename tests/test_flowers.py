"""Flowers on plants (issue 23): a rules ``flower`` production ends a tip in a whorl of petals
(growcli/tools/petals.py), each a blade tied to the tip that curls out and back; the ``petal`` part
(growcli/parts.py) survives remeshing and ``--resume``; bad flower values are refused at their line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from growcli.cli import main
from growcli.geodesic import closest_points
from growcli.output import meshfile
from growcli.output import state as io
from growcli.parts import PARTS, vertex_parts
from growcli.tools.leaves import blade_mesh, budget_edge
from growcli.geodesic import radial_directions
from resume import interrupted_after_first_checkpoint

pytestmark = pytest.mark.e2e

# A lone tip: a pinned disc raises a stem, which ends in a flower of 5 petals at t = 0.4.
BUD = """\
name: bud
seed: 3
mesh: {{shape: disc, radius: 0.45, edge: 0.12}}
material: {{young: 1.0, poisson: 0.3, thickness: 0.02, pressure: 0.005}}
time: {{duration: 1.0, step: 0.25, frames: {{every: 0.5}}}}
contact: {{enabled: true, distance: 0.02, stiffness: 100}}
constraints:
  - pin: {{select: {{boundary: {{within: 0.05}}}}}}
tools:
  - spot: {{name: apex, at: {{point: [0, 0, 0]}}, radius: 0.3, kernel: smooth, growth: {{d1: 6, d2: 6}}, track: true}}
rules:
  productions:
    - match: apex
      time: {{min: 0.5}}
      flower: {{petals: {{min: 5, max: 5}}, distance: 0.12, angle: 50, length: {{min: 0.13, max: 0.15}}, width: 0.08,
               gap: 0.015, growth: 1.6, duration: 0.5, curl: {curl}, triangles: 60, thickness: 0.008}}
output: {{formats: [ply], attributes: [part, leaf_id]}}
"""


CURL = "{min: 26, max: 28}"  # 1/length per unit time, for the petals' half time unit of growth


def run_bud(tmp, curl: str = CURL, *extra) -> tuple:
    p = tmp / "bud.yaml"
    p.write_text(BUD.format(curl=curl))
    assert main(["run", str(p), "-o", str(tmp), "--quiet", *extra]) == 0
    d = tmp / "bud"
    arrays, meta = io.load_checkpoint(d / "checkpoint.npz")
    return d, arrays, meta


@pytest.fixture(scope="module")
def bud(tmp_path_factory):
    return run_bud(tmp_path_factory.mktemp("bud"))


def tilts(arrays, meta) -> dict[int, tuple[float, float]]:
    """Per petal, ``(base, tip)``: the degrees its first and last fifth lean out from up, away from
    the receptacle's centre (0: straight up, 90: straight out, > 90: out and down)."""
    V, lid, s = arrays["V"], np.rint(arrays["field.leaf_id"]), arrays["field.leaf_along"]
    ids = [p["id"] for p in meta["tools"]["petals"]]
    centre = V[np.isin(lid, ids) & (s < 0.05)].mean(axis=0)
    out = {}
    for k in ids:
        P, q = V[lid == k], s[lid == k]
        r = P[q < 0.05].mean(axis=0)[:2] - centre[:2]
        r /= np.linalg.norm(r)

        def lean(a, b):
            d = P[(q >= b[0]) & (q <= b[1])].mean(axis=0) - P[(q >= a[0]) & (q <= a[1])].mean(axis=0)
            return float(np.degrees(np.arctan2(d[:2] @ r, d[2])))

        out[k] = (lean((0.0, 0.05), (0.15, 0.25)), lean((0.75, 0.85), (0.95, 1.0)))
    return out


def test_a_flower_ends_the_tip_in_n_petals_tied_round_it(bud):
    d, arrays, meta = bud
    m = json.loads((d / "manifest.json").read_text())
    assert m["status"] == "done" and all(f["intersections"] == 0 for f in m["frames"])
    (rec,) = [r for r in m["extra"]["derivation"] if r["action"] == "flower"]
    assert rec["petals"] == [f"apex.petal{k}" for k in range(1, 6)] and 0.13 <= rec["length"] <= 0.15
    assert m["extra"]["tips"] == 0 and not meta["tools"]["spots"][0]["enabled"]  # the tip ended in it
    petals = meta["tools"]["petals"]
    assert [p["name"] for p in petals] == rec["petals"] and all(26 <= p["curl"] <= 28 for p in petals)
    V, F, lid, tied = arrays["V"], arrays["F"], np.rint(arrays["field.leaf_id"]), arrays["field.tied"].astype(bool)
    ids = [p["id"] for p in petals]
    assert sorted(set(lid.tolist()) - {0}) == sorted(ids)
    tip = V[lid == 0][np.argmax(V[lid == 0, 2])]
    stemF = F[(lid[F] == 0).all(axis=1)]
    for k in ids:  # each petal's base row is on the stem within the receptacle, about the tip
        base = V[(lid == k) & tied]
        assert len(base) >= 2 and np.linalg.norm(base - tip, axis=1).max() < 0.3
        f, w = closest_points(V, stemF, base)  # seated the gap (0.015) off the stem surface, held by its ties
        assert np.linalg.norm(base - np.einsum("pi,pij->pj", w, V[stemF[f]]), axis=1).max() < 0.025
        assert ((lid[F] == k).all(axis=1)).sum() >= 50  # a sheet, not a few facets
    # evenly round the tip: the petals' bases are 360/5 degrees apart seen from above
    az = sorted(np.degrees(np.arctan2(*(V[(lid == k) & tied].mean(axis=0)[:2] - tip[:2])[::-1])) % 360 for k in ids)
    gaps = np.diff([*az, az[0] + 360])
    assert np.all(np.abs(gaps - 72) < 25), gaps


def test_the_curl_turns_each_petal_out_and_back(bud, tmp_path):
    """With ``curl`` each petal's tip leans out > 60 deg from up and > 60 deg further out than its
    base (it turns out and back; its base hinges in on its tied row by about half the turn, from the
    ~55 deg it is born at); without it the petal stays within 20 deg of straight."""
    _, arrays, meta = bud
    for k, (base, tip) in tilts(arrays, meta).items():
        assert tip > 60 and tip - base > 60, (k, base, tip)
    _, a0, m0 = run_bud(tmp_path, "0")
    for k, (base, tip) in tilts(a0, m0).items():
        assert abs(tip - base) < 20, (k, base, tip)


def test_petal_parts_survive_remeshing_and_resume(bud, tmp_path, monkeypatch):
    """The written ``part`` is 2 exactly on the petals' vertices, after the remesh has reworked them
    (their face counts are no longer their birth meshes'), each face inside one blade; a run killed
    after its first checkpoint (the flower already made) and resumed writes the same bytes."""
    d, arrays, meta = bud
    V, F, attrs = meshfile.read_mesh(d / "bud.ply")
    lid = np.rint(arrays["field.leaf_id"])
    ids = [p["id"] for p in meta["tools"]["petals"]]
    np.testing.assert_array_equal(attrs["part"], np.where(np.isin(lid, ids), PARTS.index("petal"), 0))
    assert len(V) == len(lid) and np.array_equal(arrays["field.leaf_id"], lid)  # ids stay exact
    assert (lid[F] == lid[F][:, :1]).all()  # no face joins two blades or a blade and the stem
    (rec,) = [r for r in json.loads((d / "manifest.json").read_text())["extra"]["derivation"] if r["action"] == "flower"]
    born = len(blade_mesh(rec["length"], 0.08, budget_edge(rec["length"], 0.08, 0.0, 60, "obovate"),
                          outline="obovate")[1])
    assert any(int((lid[F[:, 0]] == k).sum()) != born for k in ids)  # the remesh reworked the petals
    p = tmp_path / "bud.yaml"
    p.write_text(BUD.format(curl=CURL))
    interrupted_after_first_checkpoint(p, tmp_path / "k", monkeypatch)
    _, mk = io.load_checkpoint(tmp_path / "k" / "bud" / "checkpoint.npz")
    assert [q["id"] for q in mk["tools"]["petals"]] == ids  # the checkpoint mid-way already holds the flower
    assert main(["run", str(p), "-o", str(tmp_path / "k"), "--quiet", "--resume"]) == 0
    for name in ("bud.ply", "frames/bud.0001.ply", "frames/bud.0002.ply"):
        assert (tmp_path / "k" / "bud" / name).read_bytes() == (d / name).read_bytes(), name


def test_part_codes_tell_petals_from_leaves():
    part = vertex_parts({"leaf_id": np.array([0, 1, 1, 2, 3.0])}, 5, petals=[2, 3])
    np.testing.assert_array_equal(part, [0, 1, 1, 2, 2])
    assert PARTS[:2] == ("stem", "leaf") and PARTS[2] == "petal"


def test_an_obovate_petal_is_widest_past_its_middle():
    V, F, base, v, s = blade_mesh(0.2, 0.1, 0.01, across=True, along=True, outline="obovate")
    rows = sorted(set(np.round(s, 9).tolist()))
    width = [np.ptp(V[np.isclose(s, q), 1]) for q in rows]
    widest = rows[int(np.argmax(width))]
    assert 0.6 <= widest <= 0.8 and width[0] < 0.3 * max(width)  # a narrow claw, broad towards the tip
    Vl, _, _, _, sl = blade_mesh(0.2, 0.1, 0.01, across=True, along=True)
    lrows = sorted(set(np.round(sl, 9).tolist()))
    assert lrows[int(np.argmax([np.ptp(Vl[np.isclose(sl, q), 1]) for q in lrows]))] < 0.6  # a leaf: below


def test_the_curl_runs_along_the_petal():
    """The curl's direction (the gradient of ``leaf_along``, as growcli/tools/petals.py takes it)
    runs from a petal's base to its tip: +x on a flat blade."""
    V, F, _, _, s = blade_mesh(0.2, 0.1, 0.02, across=True, along=True, outline="obovate")
    d = radial_directions(V, F, s)
    inner = (s > 0.1) & (s < 0.9)
    assert (d[inner, 0] > 0.9).all()


@pytest.mark.parametrize("old, new, needle", [
    ("petals: {min: 5, max: 5}", "petals: {min: 0, max: 3}", "petals.min"),
    ("petals: {min: 5, max: 5}", "petals: {min: 6, max: 4}", "petals.max"),
    ("length: {min: 0.13, max: 0.15}", "length: {min: 0.2, max: 0.1}", "length.max"),
    ("curl: 8", "curl: 99", "curl"),
    ("width: 0.08", "width: -0.1", "width"),
    ("curl: 8", "curl: 8, outline: round", "outline"),
])
def test_bad_flower_values_name_their_line_and_exit_2(tmp_path, capsys, old, new, needle):
    body = BUD.format(curl="8")
    assert old in body
    body = body.replace(old, new, 1)
    line = next(i for i, ln in enumerate(body.splitlines(), 1) if new in ln)
    p = tmp_path / "bad.yaml"
    p.write_text(body)
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and f"bad.yaml:{line}:" in err and f"rules.productions.0.flower.{needle}" in err, err
