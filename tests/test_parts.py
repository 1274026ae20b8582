"""Parts as data (issue 23): ``part`` and ``leaf_id`` per vertex, through PLY, GLB and USD, with one
GLB primitive and one USD ``GeomSubset`` per part, each with its part's material (growcli/parts.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from growcli.output import meshfile
from growcli.output import state as io
from growcli.cli import main
from growcli.output.meshfile import PART_LOOKS
from growcli.parts import PARTS, face_parts, vertex_parts

pytestmark = pytest.mark.e2e

# A sphere whose tracked apex leaves one blade at its first check, then ends in a flower of three
# petals at t = 0.5: a stem part, a leaf part and a petal part.
RECIPE = """\
name: leafy
seed: 1
mesh: {shape: icosphere, radius: 0.5, edge: 0.14}
material: {thickness: 0.02, pressure: 0.0}
time: {duration: 1.0, step: 0.25, frames: {every: 0.5}}
contact: {enabled: true, distance: 0.03, stiffness: 40}
constraints:
  - pin: {select: {apex: [0, 0, -1]}}
tools:
  - spot: {name: apex, at: {apex: [0, 0, 1]}, radius: 0.4, kernel: smooth, growth: {d1: 3, d2: 3}, track: true}
rules:
  productions:
    - {match: apex, age: {min: 0.2}, leaf: {distance: 0.35, angle: 65, length: 0.3, width: 0.15, gap: 0.015,
                                            growth: 1.5, duration: 1.0}}
    - {match: apex, time: {min: 0.5}, weight: 1000, flower: {petals: {min: 3, max: 3}, distance: 0.15, length: 0.12,
                                                           width: 0.07, gap: 0.015, growth: 1.3, triangles: 50}}
output: {formats: [ply, glb], attributes: [leaf_id, part], lod: [0.5]}
"""


def test_part_codes_follow_leaf_id():
    F = np.array([[0, 1, 2], [3, 4, 5]])
    part = vertex_parts({"leaf_id": np.array([0, 0, 0, 2, 2, 2.0])}, 6)
    np.testing.assert_array_equal(part, [0, 0, 0, 1, 1, 1])
    np.testing.assert_array_equal(face_parts(part, F), [0, 1])
    np.testing.assert_array_equal(vertex_parts({}, 3), [0, 0, 0])  # no blades: all stem
    assert PARTS == ("stem", "leaf", "petal") and len(PART_LOOKS) == len(PARTS)


@pytest.fixture(scope="module")
def leafy(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("parts")
    (tmp / "leafy.yaml").write_text(RECIPE)
    assert main(["run", str(tmp / "leafy.yaml"), "-o", str(tmp), "--quiet"]) == 0
    d = tmp / "leafy"
    arrays, meta = io.load_checkpoint(d / "checkpoint.npz")
    return d, arrays, meta


def parts_of(arrays, meta) -> np.ndarray:
    """The part code the run should write per vertex: petal on the flower's blades, leaf on the other."""
    return vertex_parts(arrays, len(arrays["V"]), petals=[p["id"] for p in meta["tools"]["petals"]])


def test_part_and_leaf_id_round_trip_through_ply_and_glb(leafy):
    d, arrays, meta = leafy
    lid = np.rint(arrays["field.leaf_id"])
    assert set(lid.tolist()) == {0.0, 1.0, 2.0, 3.0, 4.0}  # the stem, one blade and three petals
    assert [p["id"] for p in meta["tools"]["petals"]] == [2, 3, 4]
    for fmt in ("ply", "glb"):
        V, F, attrs = meshfile.read_mesh(d / f"leafy.{fmt}")
        assert len(V) == len(arrays["V"]) and len(F) == len(arrays["F"])
        np.testing.assert_array_equal(attrs["leaf_id"], lid)
        np.testing.assert_array_equal(attrs["part"], parts_of({"V": V, "leaf_id": lid}, meta))
        np.testing.assert_array_equal(attrs["part"], np.where(lid > 1, 2.0, (lid > 0).astype(float)))


def test_glb_has_one_primitive_and_material_per_part(leafy):
    d, arrays, meta = leafy
    doc = meshfile.glb_json(d / "leafy.glb")
    prims = doc["meshes"][0]["primitives"]
    assert [doc["materials"][p["material"]]["name"] for p in prims] == ["growcli_clay", "growcli_leaf", "growcli_petal"]
    code = face_parts(parts_of({"V": arrays["V"], "leaf_id": arrays["field.leaf_id"]}, meta), arrays["F"])
    counts = [doc["accessors"][p["indices"]]["count"] // 3 for p in prims]
    assert counts == [int((code == c).sum()) for c in range(3)] and min(counts) > 0
    assert all(p["attributes"]["_part"] == prims[0]["attributes"]["_part"] for p in prims)  # shared vertices


def test_part_glbs_pass_the_khronos_validator(leafy):
    from test_pipeline import gltf_validate

    d, _, _ = leafy
    glbs = sorted(d.rglob("*.glb"))
    assert len(glbs) >= 4  # final, LOD, LOD group, frames
    for report in gltf_validate(glbs):
        assert report["errors"] == 0 and report["warnings"] == 0, (report["file"], report["messages"])


def test_usd_has_one_bound_subset_per_part_and_the_primvars(leafy, tmp_path):
    pytest.importorskip("pxr")
    from pxr import Usd, UsdGeom, UsdShade

    from growcli.output import usd

    d, arrays, meta = leafy
    path = usd.export_run(d, tmp_path / "leafy.usda")
    assert usd.validation_errors(path) == []
    stage = Usd.Stage.Open(str(path))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/leafy/mesh"))
    subsets = UsdGeom.Subset.GetGeomSubsets(mesh, UsdGeom.Tokens.face, UsdShade.Tokens.materialBind)
    assert sorted(s.GetPrim().GetName() for s in subsets) == ["leaf", "petal", "stem"]
    assert UsdGeom.Subset.GetFamilyType(mesh, UsdShade.Tokens.materialBind) == UsdGeom.Tokens.partition
    manifest = json.loads((d / "manifest.json").read_text())
    last = manifest["frames"][-1]["index"]
    lid = np.rint(arrays["field.leaf_id"])
    part = parts_of({"V": arrays["V"], "leaf_id": lid}, meta)
    code = face_parts(part, arrays["F"])
    for s in subsets:
        name = s.GetPrim().GetName()
        np.testing.assert_array_equal(np.array(s.GetIndicesAttr().Get(last)), np.flatnonzero(code == PARTS.index(name)))
        bound, _ = UsdShade.MaterialBindingAPI(s.GetPrim()).ComputeBoundMaterial()
        assert bound.GetPrim().GetName() == PART_LOOKS[PARTS.index(name)].name
    pv = UsdGeom.PrimvarsAPI(mesh)
    np.testing.assert_array_equal(np.array(pv.GetPrimvar("leaf_id").Get(last)), lid)
    np.testing.assert_array_equal(np.array(pv.GetPrimvar("part").Get(last)), part)


def test_a_run_without_part_has_one_primitive_and_no_subset(tmp_path):
    """Only ``part`` splits the files: without it the GLB keeps one primitive and USD no subset."""
    pytest.importorskip("pxr")
    from pxr import Usd

    from growcli.output import usd

    text = RECIPE.replace("attributes: [leaf_id, part], lod: [0.5]", "attributes: [leaf_id]")
    text = text.replace("duration: 1.0, step", "duration: 0.5, step")
    (tmp_path / "r.yaml").write_text(text)
    assert main(["run", str(tmp_path / "r.yaml"), "-o", str(tmp_path), "--quiet"]) == 0
    d = tmp_path / "leafy"
    assert len(meshfile.glb_json(d / "leafy.glb")["meshes"][0]["primitives"]) == 1
    stage = Usd.Stage.Open(str(usd.export_run(d, tmp_path / "x.usda")))
    assert [p.GetName() for p in stage.Traverse() if p.GetTypeName() == "GeomSubset"] == []
