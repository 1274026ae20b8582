"""Tests for growcli.output (state, meshfile, atomic): mesh files, frame names, LODs, checkpoints, the manifest, atomic writes."""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

from growcli.output import state as gio

from growcli.output import meshfile

from growcli.output import atomic
from growcli.mesh import MeshError
from growcli.primitives import disc, icosphere

DOCS = Path(__file__).resolve().parents[1] / "docs" / "manifest.md"
SHA = "ab" * 32


@pytest.fixture(scope="module")
def sphere():
    V, F = icosphere(1.0, subdivisions=2)
    attrs = {"growth": np.linspace(0.5, 2.0, len(V)), "age": np.arange(len(V), dtype=np.float64)}
    return V, F, attrs


# --------------------------------------------------------------------------------------------------
# Meshes
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", ["ply", "glb"])
def test_mesh_round_trip_keeps_attributes(tmp_path, sphere, fmt):
    V, F, attrs = sphere
    path = tmp_path / f"m.{fmt}"
    meshfile.write_mesh(path, V, F, attrs)
    V2, F2, A2 = meshfile.read_mesh(path)
    assert V2.dtype == np.float64 and F2.dtype == np.int64
    np.testing.assert_array_equal(F2, F)
    np.testing.assert_allclose(V2, V, rtol=0, atol=1e-6)  # float32 in the file
    assert sorted(A2) == ["age", "growth"]
    for name, values in attrs.items():
        np.testing.assert_array_equal(A2[name], values.astype(np.float32).astype(np.float64))


def test_glb_attributes_follow_gltf_convention(tmp_path, sphere):
    V, F, attrs = sphere
    path = tmp_path / "m.glb"
    meshfile.write_mesh(path, V, F, attrs)
    mesh = trimesh.load(path, force="mesh", process=False)
    assert {"_growth", "_age"} <= set(mesh.vertex_attributes)
    np.testing.assert_allclose(np.ravel(mesh.vertex_attributes["_growth"]), attrs["growth"], rtol=1e-6)
    assert len(mesh.vertex_normals) == len(V)


@pytest.mark.parametrize("fmt", ["obj", "stl"])
def test_obj_stl_keep_geometry_and_drop_attributes(tmp_path, sphere, fmt):
    V, F, attrs = sphere
    path = tmp_path / f"m.{fmt}"
    meshfile.write_mesh(path, V, F, attrs)
    V2, F2, A2 = meshfile.read_mesh(path)
    assert A2 == {}
    assert len(V2) == len(V) and len(F2) == len(F)  # STL corners are merged back into shared vertices
    np.testing.assert_allclose(V2[F2], V[F], rtol=0, atol=1e-6)  # same faces, same corner order


@pytest.mark.parametrize("fmt", meshfile.FORMATS)
def test_mesh_bytes_are_reproducible(tmp_path, sphere, fmt):
    V, F, attrs = sphere
    a, b = tmp_path / "a" / f"m.{fmt}", tmp_path / "b" / f"m.{fmt}"
    meshfile.write_mesh(a, V, F, attrs)
    meshfile.write_mesh(b, V.copy(), F.copy(), dict(reversed(list(attrs.items()))))  # insertion order is irrelevant
    assert a.read_bytes() == b.read_bytes()


def test_ply_header_lists_attributes_as_vertex_properties(tmp_path, sphere):
    V, F, attrs = sphere
    path = tmp_path / "m.ply"
    meshfile.write_mesh(path, V, F, attrs)
    header = path.read_bytes().split(b"end_header\n")[0].decode()
    assert "format binary_little_endian 1.0" in header
    assert "property float age\nproperty float growth\n" in header
    assert f"element vertex {len(V)}" in header and f"element face {len(F)}" in header


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda V, F, A: ("m.off", V, F, A), "unknown mesh format"),
        (lambda V, F, A: ("m.ply", np.where(np.arange(len(V))[:, None] == 3, np.nan, V), F, A), "NaN"),
        (lambda V, F, A: ("m.ply", V, F + 1, A), "outside"),
        (lambda V, F, A: ("m.ply", V, F[:0], A), "no faces"),
        (lambda V, F, A: ("m.ply", V, F.astype(float), A), "integer"),
        (lambda V, F, A: ("m.ply", V, F, {"growth": np.zeros(len(V) - 1)}), "expected"),
        (lambda V, F, A: ("m.ply", V, F, {"x": np.zeros(len(V))}), "reserved"),
        (lambda V, F, A: ("m.ply", V, F, {"my attr": np.zeros(len(V))}), "attribute name"),
        (lambda V, F, A: ("m.ply", V, F, {"g": np.full(len(V), np.inf)}), "NaN"),
    ],
)
def test_write_mesh_rejects_bad_input_and_writes_nothing(tmp_path, sphere, change, message):
    name, V, F, A = change(*sphere)
    with pytest.raises(ValueError, match=message):
        meshfile.write_mesh(tmp_path / name, V, F, A)
    assert list(tmp_path.iterdir()) == []


def test_read_mesh_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        meshfile.read_mesh(tmp_path / "missing.ply")
    bad = tmp_path / "bad.ply"
    bad.write_bytes(b"this is not a ply file\n")
    with pytest.raises(MeshError, match=re.escape(str(bad))):
        meshfile.read_mesh(bad)


def test_frame_path_naming(tmp_path):
    assert meshfile.frame_path("out/mush", "mush", 1) == Path("out/mush/frames/mush.0001.ply")
    assert meshfile.frame_path(tmp_path, "a", 42, "glb") == tmp_path / "frames" / "a.0042.glb"
    assert meshfile.frame_path(tmp_path, "a", np.int64(9999)).name == "a.9999.ply"
    assert meshfile.frame_path(tmp_path, "a", 12345).name == "a.12345.ply"
    for bad in (0, -1, 1.0, True):
        with pytest.raises(ValueError, match="frame index"):
            meshfile.frame_path(tmp_path, "a", bad)
    with pytest.raises(ValueError, match="format"):
        meshfile.frame_path(tmp_path, "a", 1, "fbx")


def test_lods_face_counts_names_and_reproducibility(tmp_path):
    V, F = disc(1.0, 0.03)  # about 8000 faces, open: the boundary must not stop the decimation
    paths = meshfile.write_lods(tmp_path / "a", "d", V, F, [0.25, 0.1], ["ply", "glb"])
    assert [p.name for p in paths] == ["d.lod25pct.ply", "d.lod25pct.glb", "d.lod10pct.ply", "d.lod10pct.glb"]
    for path, ratio in zip(paths, [0.25, 0.25, 0.1, 0.1]):
        _, Fl, _ = meshfile.read_mesh(path)
        assert abs(len(Fl) - ratio * len(F)) <= 0.05 * ratio * len(F), (path.name, len(Fl))
    again = meshfile.write_lods(tmp_path / "b", "d", V, F, [0.25, 0.1], ["ply", "glb"])
    assert [p.read_bytes() for p in paths] == [p.read_bytes() for p in again]
    with pytest.raises(ValueError, match=r"\(0, 1\)"):
        meshfile.write_lods(tmp_path, "d", V, F, [1.0], ["ply"])


# --------------------------------------------------------------------------------------------------
# Checkpoints
# --------------------------------------------------------------------------------------------------


def test_checkpoint_round_trip_is_bit_exact_and_restores_the_generator(tmp_path):
    rng = np.random.default_rng(1234)
    rng.random(17)  # advance: the state saved is mid-stream
    weird = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, np.pi])
    weird = np.concatenate([weird, np.frombuffer(np.uint64(0x7FF8DEADBEEF0001).tobytes(), np.float64)])
    arrays = {
        "V": rng.standard_normal((50, 3)),
        "F": rng.integers(0, 50, (80, 3)),
        "weird": weird,
        "scalar": np.array(2.5),
        "mask": rng.random(50) > 0.5,
        "empty": np.zeros((0, 3)),
    }
    meta = {"step": 41, "time": 4.1, "rng": rng.bit_generator.state, "tools": [{"name": "tip", "active": True}]}
    path = tmp_path / "ck.npz"
    gio.save_checkpoint(path, arrays, meta)
    expected_next = rng.random(5)

    got, meta2 = gio.load_checkpoint(path)
    assert sorted(got) == sorted(arrays)
    for k, a in arrays.items():
        assert got[k].dtype == a.dtype and got[k].shape == a.shape and got[k].tobytes() == a.tobytes(), k
    assert meta2 == json.loads(json.dumps(meta))
    restored = np.random.default_rng()
    restored.bit_generator.state = meta2["rng"]
    np.testing.assert_array_equal(restored.random(5), expected_next)
    # A plain numpy reader sees the same arrays.
    with np.load(path) as z:
        np.testing.assert_array_equal(z["V"], arrays["V"])


def test_checkpoint_bytes_are_reproducible(tmp_path, monkeypatch):
    arrays = {"b": np.arange(6.0).reshape(2, 3), "a": np.arange(4)}
    gio.save_checkpoint(tmp_path / "1.npz", arrays, {"k": 1, "j": [1, 2]})
    monkeypatch.setattr(time, "time", lambda: 2_000_000_000.0)  # a later clock must not show
    gio.save_checkpoint(tmp_path / "2.npz", dict(reversed(list(arrays.items()))), {"j": [1, 2], "k": 1})
    assert (tmp_path / "1.npz").read_bytes() == (tmp_path / "2.npz").read_bytes()


def test_checkpoint_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match="reserved|__meta__"):
        gio.save_checkpoint(tmp_path / "c.npz", {"__meta__": np.zeros(2)}, {})
    with pytest.raises(ValueError, match="object"):
        gio.save_checkpoint(tmp_path / "c.npz", {"x": np.array([None, 1])}, {})
    with pytest.raises(ValueError, match="NaN|Out of range|JSON"):
        gio.save_checkpoint(tmp_path / "c.npz", {"x": np.zeros(2)}, {"t": float("nan")})
    assert list(tmp_path.iterdir()) == []
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="checkpoint"):
        gio.load_checkpoint(junk)
    np.savez(tmp_path / "plain.npz", x=np.zeros(2))
    with pytest.raises(ValueError, match="not a growcli checkpoint"):
        gio.load_checkpoint(tmp_path / "plain.npz")


# --------------------------------------------------------------------------------------------------
# Manifest
# --------------------------------------------------------------------------------------------------


def new_manifest(folder: Path, recipe: Path | None = None) -> gio.Manifest:
    recipe = recipe or folder.parent / "recipes" / "r.yaml"
    return gio.Manifest(
        folder / "manifest.json",
        name="r",
        recipe_path=recipe,
        recipe_sha256=SHA,
        seed=7,
        parameters={"name": "r", "seed": 7, "time": {"step": np.float64(0.1)}, "lod": (0.25,)},
        versions=gio.versions(),
        command=["growcli", "run", "recipes/r.yaml"],
    )


def frame(folder: Path, index: int, **kw):
    args = dict(index=index, time=0.5 * index, path=meshfile.frame_path(folder, "r", index), vertices=10,
                faces=16, energy=1.0 / index, iterations=np.int64(12), stop="ftol", seconds=0.25)  # fmt: skip
    args.update(kw)
    return args


def read_valid(path: Path) -> dict:
    data = json.loads(path.read_text())
    assert gio.validate_manifest(data) == []
    assert path.read_text().endswith("}\n")
    return data


def test_manifest_is_valid_json_after_every_change(tmp_path):
    run = tmp_path / "out" / "r"
    m = new_manifest(run, recipe=tmp_path / "recipes" / "r.yaml")
    data = read_valid(run / "manifest.json")
    assert data["status"] == "running" and data["frames"] == [] and data["final"] is None
    assert data["recipe_path"] == "../../recipes/r.yaml"
    assert data["parameters"]["lod"] == [0.25]
    assert set(data["versions"]) >= {"growcli", "python", "numpy", "scipy", "numba", "trimesh",
                                     "fast_simplification", "OpenImageIO"}  # fmt: skip

    m.add_frame(**frame(run, 1, preview=run / "frames" / "r.0001.png"))
    m.add_frame(**frame(run, 2, energy=float("inf")))
    data = read_valid(run / "manifest.json")
    assert [f["index"] for f in data["frames"]] == [1, 2]
    f1, f2 = data["frames"]
    assert f1["path"] == "frames/r.0001.ply" and f1["preview"] == "frames/r.0001.png"
    assert f1["iterations"] == 12 and f2["energy"] is None

    m.finish(run / "r.ply", extra={"lods": [run / "r.lod0.25.ply"], "steps": np.int64(20)})
    data = read_valid(run / "manifest.json")
    assert data["status"] == "done" and data["final"] == "r.ply"
    assert data["extra"] == {"lods": ["r.lod0.25.ply"], "steps": 20}
    assert m.status == "done" and m.as_dict() == data


def test_manifest_fail_keeps_frames(tmp_path):
    m = new_manifest(tmp_path)
    m.add_frame(**frame(tmp_path, 1))
    m.fail("energy blew up at t=0.6")
    data = read_valid(tmp_path / "manifest.json")
    assert data["status"] == "failed" and data["reason"] == "energy blew up at t=0.6"
    assert len(data["frames"]) == 1 and data["final"] is None
    with pytest.raises(ValueError, match="reason"):
        m.fail("  ")


def test_manifest_load_and_continue(tmp_path):
    m = new_manifest(tmp_path)
    for i in (1, 2, 3):
        m.add_frame(**frame(tmp_path, i))
    m2 = gio.Manifest.load(tmp_path / "manifest.json")
    assert m2.as_dict() == m.as_dict()
    # A resumed run redoes frame 3 from the checkpoint of frame 2, then goes on.
    m2.add_frame(**frame(tmp_path, 3, energy=0.5, seconds=9.0))
    m2.add_frame(**frame(tmp_path, 4))
    m2.finish(tmp_path / "r.ply")
    data = read_valid(tmp_path / "manifest.json")
    assert [f["index"] for f in data["frames"]] == [1, 2, 3, 4]
    assert data["frames"][2]["seconds"] == 9.0 and data["status"] == "done"


def test_manifest_load_rejects_broken_files(tmp_path):
    path = tmp_path / "manifest.json"
    with pytest.raises(FileNotFoundError):
        gio.Manifest.load(path)
    path.write_text('{"status": "running"')
    with pytest.raises(ValueError, match="not a JSON manifest"):
        gio.Manifest.load(path)
    new_manifest(tmp_path)
    data = json.loads(path.read_text())
    data["seed"] = "7"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="seed"):
        gio.Manifest.load(path)


@pytest.mark.parametrize(
    "breaks, where",
    [
        (lambda d: d.pop("recipe_sha256"), "recipe_sha256"),
        (lambda d: d.update(seed=True), "seed"),
        (lambda d: d.update(seed="7"), "seed"),
        (lambda d: d.update(status="finished"), "status"),
        (lambda d: d.update(surprise=1), "surprise"),
        (lambda d: d.update(recipe_sha256="abc"), "recipe_sha256"),
        (lambda d: d.update(final="/abs/r.ply", status="done"), "final"),
        (lambda d: d.update(status="done"), "final mesh"),
        (lambda d: d.update(status="failed"), "reason"),
        (lambda d: d.update(reason="why"), "reason"),
        (lambda d: d["frames"].reverse(), "increasing"),
        (lambda d: d["frames"][0].pop("energy"), "frames.0.energy"),
        (lambda d: d["frames"][1].update(vertices=-1), "frames.1.vertices"),
        (lambda d: d["frames"][1].update(path="C:\\x.ply"), "frames.1.path"),
        (lambda d: d["versions"].update(numpy=2), "versions.numpy"),
        (lambda d: d.update(manifest_version=2), "manifest_version"),
    ],
)
def test_validate_manifest_catches_broken_manifests(tmp_path, breaks, where):
    m = new_manifest(tmp_path)
    m.add_frame(**frame(tmp_path, 1))
    m.add_frame(**frame(tmp_path, 2))
    data = m.as_dict()
    assert gio.validate_manifest(data) == []
    breaks(data)
    errors = gio.validate_manifest(data)
    assert errors and any(where in e for e in errors), errors


def test_manifest_refuses_to_write_an_invalid_state(tmp_path):
    m = new_manifest(tmp_path)
    before = (tmp_path / "manifest.json").read_bytes()
    with pytest.raises(ValueError, match="index"):
        m.add_frame(**frame(tmp_path, 0))
    with pytest.raises(TypeError, match="cannot store"):
        m.finish(tmp_path / "r.ply", extra={"x": object()})
    assert (tmp_path / "manifest.json").read_bytes() == before


def test_manifest_doc_lists_every_field():
    text = DOCS.read_text()
    for model in (gio.ManifestModel, gio.FrameModel):
        for field in model.model_fields:
            assert f"| `{field}` |" in text, f"{model.__name__}.{field} is not documented"
    for status in ("running", "done", "failed"):
        assert f"| `{status}` |" in text


# --------------------------------------------------------------------------------------------------
# Atomic writes
# --------------------------------------------------------------------------------------------------


def _fail_replace(*args, **kwargs):
    raise OSError("disk gone")


@pytest.mark.parametrize(
    "write",
    [
        lambda p, s: atomic.atomic_write_bytes(p, b"new"),
        lambda p, s: atomic.atomic_write_json(p, {"new": 1}),
        lambda p, s: meshfile.write_mesh(p, s[0], s[1], s[2]),
        lambda p, s: gio.save_checkpoint(p, {"V": s[0]}, {}),
    ],
    ids=["bytes", "json", "mesh", "checkpoint"],
)
def test_failed_write_keeps_old_file_and_leaves_no_temp(tmp_path, monkeypatch, sphere, write):
    path = tmp_path / "target.ply"
    path.write_bytes(b"old and good")
    monkeypatch.setattr(gio.os, "replace", _fail_replace)
    with pytest.raises(OSError, match="disk gone"):
        write(path, sphere)
    assert path.read_bytes() == b"old and good"
    assert [p.name for p in tmp_path.iterdir()] == ["target.ply"]


def test_writer_exception_removes_temp(tmp_path):
    def half_then_crash(tmp: Path):
        tmp.write_bytes(b"half")
        raise RuntimeError("crash")

    with pytest.raises(RuntimeError):
        atomic.atomic_write(tmp_path / "x.png", half_then_crash)
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_uses_same_suffix_and_normal_permissions(tmp_path):
    seen = []

    def write(tmp: Path):
        seen.append(tmp)
        tmp.write_bytes(b"ok")

    atomic.atomic_write(tmp_path / "sub" / "pic.exr", write)
    assert seen[0].suffix == ".exr" and seen[0].parent == tmp_path / "sub"
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "sub" / "pic.exr").stat().st_mode & 0o777 == 0o666 & ~mask


def test_atomic_write_json_format(tmp_path):
    atomic.atomic_write_json(tmp_path / "a.json", {"b": [1, 2], "a": {"d": 1, "c": "é"}})
    assert (tmp_path / "a.json").read_text(encoding="utf-8") == (
        '{\n  "a": {\n    "c": "é",\n    "d": 1\n  },\n  "b": [\n    1,\n    2\n  ]\n}\n'
    )
    with pytest.raises(ValueError):
        atomic.atomic_write_json(tmp_path / "a.json", {"x": float("nan")})
    assert json.loads((tmp_path / "a.json").read_text())["b"] == [1, 2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
