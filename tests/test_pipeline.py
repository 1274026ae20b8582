"""Run outputs as pipeline tools see them: the Khronos glTF validator, usd-core's validators, axes
and units, per-vertex age and UVs through remeshing, sequence naming, provenance, signals, stdout."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from growcli.output import state as io

from growcli.output import meshfile
from growcli.cli import main

import held

ROOT = Path(__file__).resolve().parents[1]
VALIDATOR = ROOT / ".tools" / "node_modules" / "gltf-validator"
MPU = 0.01  # the runs below are in centimetres

# A sphere whose spot raises a tip towards +Z (the recipe's up), remeshed as it grows.
RECIPE = f"""\
name: pipe
seed: 5
mesh: {{shape: icosphere, radius: 1.0, edge: 0.35}}
material: {{thickness: 0.03, pressure: 0.01}}
time: {{duration: 0.8, step: 0.2, frames: {{every: 0.4}}}}
tools:
  - spot: {{name: tip, at: {{apex: [0, 0, 1]}}, radius: 0.9, kernel: smooth, growth: {{d1: 1.6, d2: 1.6}}}}
output: {{formats: [ply, obj, glb], attributes: [age, growth], lod: [0.5], lod_names: percent, meters_per_unit: {MPU}}}
"""

# Uniform isotropic growth: the shape only scales, so the initial point each vertex came from is
# known without the mesh's help (the direction of its position on a sphere, position / scale on a disc).
UNIFORM = """\
name: {name}
seed: 1
mesh: {mesh}
material: {{thickness: 0.03}}
time: {{duration: 0.75, step: 0.25}}
# no symmetry-breaking noise: uniform growth has no buckle to seed, and the seeded noise (normal
# steps of std 1e-6 edge per step) would be the only out-of-plane motion: its bending force
# (~1e-11) is far under the solver's force tolerance, so every solve stops on it at once and the
# noise stays (max |z| 0.8e-6 on hinge, 1.2e-6 on shell: three steps' draws, not a wobble)
solver: {{perturbation: 0}}
tools:
  - surface: {{name: all, region: {{all: true}}, growth: {{d1: 1.6, d2: 1.6}}}}
output: {{formats: [ply, glb, obj], attributes: [age]}}
"""


def write(tmp: Path, text: str, name: str = "pipe.yaml") -> Path:
    p = tmp / name
    p.write_text(text)
    return p


def run(recipe: Path, out: Path, *extra: str) -> int:
    return main(["run", str(recipe), "-o", str(out), "--quiet", *extra])


def mesh_bytes(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.suffix in (".ply", ".obj", ".glb", ".stl", ".png")}


@pytest.fixture(scope="module")
def pipe(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pipe")
    recipe = write(tmp, RECIPE)
    assert run(recipe, tmp / "out") == 0
    return recipe, tmp / "out" / "pipe"


def gltf_validate(paths: list[Path]) -> list[dict]:
    node = shutil.which("node")
    assert node, "node is needed for the glTF validator (make install sets it up)"
    assert VALIDATOR.is_dir(), f"{VALIDATOR} is missing: run `make install` (it installs gltf-validator with npm)"
    p = subprocess.run([node, str(ROOT / "tests" / "gltf_validate.mjs"), str(VALIDATOR), *map(str, paths)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


# ------------------------------------------------------------------------------------------------
# Validators


def test_every_glb_passes_the_khronos_validator_without_errors_or_warnings(pipe):
    _, d = pipe
    glbs = sorted(d.rglob("*.glb"))
    assert {p.name for p in glbs} == {"pipe.glb", "pipe.lod50pct.glb", "pipe.0001.glb", "pipe.0002.glb"}
    for report in gltf_validate(glbs):
        problems = [m for m in report["messages"] if m["severity"] <= 1]
        assert report["errors"] == 0 and report["warnings"] == 0, (report["file"], problems)


def test_the_validator_test_would_catch_a_bad_file(pipe, tmp_path):
    """The validator run above can fail: a GLB whose position bounds are wrong is an error."""
    _, d = pipe
    data = bytearray((d / "pipe.glb").read_bytes())
    doc = meshfile.glb_json(d / "pipe.glb")
    position = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
    old = json.dumps(position["max"], separators=(",", ":")).encode()
    new = json.dumps([x + 1.0 for x in position["max"]], separators=(",", ":")).encode()[:len(old)].ljust(len(old))
    i = data.index(old)
    data[i:i + len(old)] = new
    bad = tmp_path / "bad.glb"
    bad.write_bytes(bytes(data))
    (report,) = gltf_validate([bad])
    assert report["errors"] > 0


def test_usd_stages_pass_usd_cores_validators(pipe, tmp_path):
    from pxr import Kind, Usd, UsdGeom

    from growcli.output import usd

    _, d = pipe
    run_stage = usd.export_run(d, tmp_path / "run.usda")
    # a batch of two variants (copies of the run: the stage layout is what is checked)
    root = tmp_path / "pipe"
    for v in ("v0000", "v0001"):
        shutil.copytree(d, root / v)
    batch_stage = usd.export_batch(root, [("v0000", 5, {}), ("v0001", 5, {})], MPU)
    stages = [run_stage, batch_stage, root / "usd" / "v0000.usdc", root / "usd" / "v0001.usdc"]
    for path in stages:
        assert usd.validation_errors(path) == [], path
    stage = Usd.Stage.Open(str(run_stage))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    assert UsdGeom.GetStageMetersPerUnit(stage) == pytest.approx(MPU)
    root_prim = stage.GetDefaultPrim()
    assert Usd.ModelAPI(root_prim).GetKind() == Kind.Tokens.component
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/pipe/mesh"))
    assert mesh.GetDoubleSidedAttr().Get() is False  # a closed sphere
    assert mesh.GetNormalsInterpolation() == UsdGeom.Tokens.vertex
    V, F, _ = meshfile.read_mesh(d / "frames" / "pipe.0002.ply")
    N = np.asarray(mesh.GetNormalsAttr().Get(2))
    assert N.shape == V.shape and np.allclose(np.linalg.norm(N, axis=1), 1, atol=1e-5)
    assert np.einsum("ij,ij->i", N, V - V.mean(0)).min() > 0  # outward on this star-shaped surface
    ext = np.asarray(mesh.GetExtentAttr().Get(2))
    assert np.allclose(ext, [V.min(0), V.max(0)], atol=1e-6)
    st = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st")
    assert st.GetTypeName() == "texCoord2f[]" and st.GetInterpolation() == UsdGeom.Tokens.faceVarying
    _, _, _, uv = meshfile.read_mesh(d / "frames" / "pipe.0002.ply", uv=True)
    corner_uv = np.asarray(st.ComputeFlattened(2))  # (3 m, 2): the seam's corners have u + 1
    _, F_uv, uv_all = meshfile.unwrap_seam(F, uv)  # the one seam-aware path every writer takes
    assert corner_uv.shape == (3 * len(F), 2) and np.allclose(corner_uv, uv_all[F_uv].reshape(-1, 2), atol=1e-6)
    wraps = np.ptp(uv[F][:, :, 0], axis=1) > 0.5
    assert wraps.any() and not uv_streaks(V, F, corner_uv.reshape(-1, 3, 2)).any()
    data = stage.GetRootLayer().customLayerData["growcli"]
    m = json.loads((d / "manifest.json").read_text())
    assert data["recipe_sha256"] == m["recipe_sha256"] and data["seed"] == 5 and data["version"]
    batch = Usd.Stage.Open(str(batch_stage))
    assert UsdGeom.GetStageMetersPerUnit(batch) == pytest.approx(MPU)
    assert Usd.ModelAPI(batch.GetDefaultPrim()).GetKind() == Kind.Tokens.component


def test_usd_validator_test_would_catch_a_stage_without_units(tmp_path):
    from pxr import Usd, UsdGeom

    from growcli.output import usd

    stage = Usd.Stage.CreateNew(str(tmp_path / "bare.usda"))
    UsdGeom.Mesh.Define(stage, "/m")
    stage.SetDefaultPrim(stage.GetPrimAtPath("/m"))
    stage.GetRootLayer().Save()
    assert any("metersPerUnit" in e for e in usd.validation_errors(tmp_path / "bare.usda"))


def test_an_open_sheet_is_double_sided_in_glb_and_usd(tmp_path):
    from pxr import Usd, UsdGeom

    from growcli.output import usd

    recipe = write(tmp_path, UNIFORM.format(name="sheet", mesh="{shape: disc, radius: 1.0, edge: 0.3}"), "s.yaml")
    assert run(recipe, tmp_path / "o", "--set", "time.duration=0.25") == 0
    d = tmp_path / "o" / "sheet"
    assert meshfile.glb_json(d / "sheet.glb")["materials"][0]["doubleSided"] is True
    stage = Usd.Stage.Open(str(usd.export_run(d)))
    assert UsdGeom.Mesh(stage.GetPrimAtPath("/sheet/mesh")).GetDoubleSidedAttr().Get() is True


# ------------------------------------------------------------------------------------------------
# Axes and units


def test_glb_world_up_is_plus_y_and_matches_the_ply_rotated(pipe):
    _, d = pipe
    V, F, _ = meshfile.read_mesh(d / "pipe.ply")  # the recipe frame: Z up, centimetres
    scene = trimesh.load(d / "pipe.glb", process=False)
    (world,) = [g.copy().apply_transform(scene.graph.get(node)[0]) for node in scene.graph.nodes_geometry
                for g in [scene.geometry[scene.graph.get(node)[1]]]]
    G, Fg = np.asarray(world.vertices), np.asarray(world.faces)
    expected = np.stack([V[:, 0], V[:, 2], -V[:, 1]], axis=1) * MPU  # (x, y, z) -> (x, z, -y), metres
    assert len(G) >= len(V) and np.abs(G[:len(V)] - expected).max() < 1e-6  # then the UV seam's copies
    # same triangles, same corner order (winding): a rotation, not a mirror
    assert len(Fg) == len(F) and np.abs(G[Fg] - expected[F]).max() < 1e-6
    tip = int(np.argmax(V[:, 2]))
    assert V[tip, 2] > 1.2  # the spot raised a tip along the recipe's +Z ...
    assert G[:, 1].max() == pytest.approx(V[tip, 2] * MPU, rel=1e-6)  # ... up in glTF
    assert np.allclose(G[np.argmax(G[:, 1])], expected[tip], atol=1e-7)
    # the OBJ is Y up too (what Blender, Houdini and Maya assume), in recipe units
    obj = trimesh.load(d / "pipe.obj", process=False)
    assert np.abs(np.asarray(obj.vertices)[np.asarray(obj.faces)] - expected[F] / MPU).max() < 1e-6
    # and every reader in growcli turns them back to the recipe frame
    for fmt in ("glb", "obj"):
        V2, F2, _ = meshfile.read_mesh(d / f"pipe.{fmt}")
        assert np.abs(V2 - V).max() < 1e-5 and np.array_equal(F2, F)


# ------------------------------------------------------------------------------------------------
# Age


def test_age_is_time_since_birth_and_zero_for_freshly_split_vertices(pipe):
    _, d = pipe
    _, _, a = meshfile.read_mesh(d / "pipe.ply")
    age = a["age"]
    assert age.max() == pytest.approx(0.8)  # the initial vertices
    assert age.min() >= 0 and np.ptp(age) > 0.2 and np.unique(np.round(age, 6)).size >= 3
    # the tip grew, so it was refined later: its vertices are younger than the unstretched bottom
    V, _, _ = meshfile.read_mesh(d / "pipe.ply")
    assert age[V[:, 2] > 1.0].mean() < age[V[:, 2] < -0.5].mean()


def test_split_vertices_are_born_at_the_split_time_and_collapses_average():
    from growcli.primitives import disc
    from growcli.simulate import RemeshOptions, remesh_surface
    from growcli.surface import Surface

    V, F = disc(1.0, 0.2)
    surf = Surface.from_mesh(V, F)
    birth = np.linspace(0.0, 0.5, len(V))
    surf = surf.with_(V=1.6 * surf.V, fields={"birth": birth})  # stretched: every edge needs a split
    out, stats = remesh_surface(surf, RemeshOptions(target=0.2), time=2.0)
    assert stats["splits"] > 0
    new = out.fields["birth"] == 2.0
    assert new.sum() >= stats["splits"] - stats["collapses"]  # every split vertex (some may collapse)
    old = out.fields["birth"][~new]
    assert old.min() >= 0.0 and old.max() <= 0.5  # carried, merged by averaging: within the old range
    age = 2.0 - out.fields["birth"]
    assert (age[new] == 0).all() and (age[~new] > 0).all()


# ------------------------------------------------------------------------------------------------
# UVs


@pytest.fixture(scope="module")
def uniform(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("uniform")
    out = {}
    for name, mesh in (("ball", "{shape: icosphere, radius: 1.0, edge: 0.3}"),
                       ("sheet", "{shape: disc, radius: 1.0, edge: 0.25}")):
        recipe = write(tmp, UNIFORM.format(name=name, mesh=mesh), f"{name}.yaml")
        assert run(recipe, tmp / "o") == 0
        out[name] = tmp / "o" / name
    return out


# Stated tolerance: the UV of a vertex is within 5e-4 (0.05 % of the texture) of the UV of the
# initial-surface point it came from, away from the sphere's poles where longitude is undefined.
UV_TOL = 5e-4  # measured: 8e-5 on both shapes


def test_uvs_survive_remeshing_on_a_sphere(uniform):
    from growcli.output.uvs import sphere_uv

    d = uniform["ball"]
    m = json.loads((d / "manifest.json").read_text())
    assert m["frames"][-1]["vertices"] > 2 * 92  # remeshing refined it (92 vertices at the start)
    for fmt in ("ply", "glb", "obj"):
        V, F, _, uv = meshfile.read_mesh(d / f"ball.{fmt}", uv=True)
        assert uv is not None and uv.shape == (len(V), 2)
        truth = sphere_uv(V)  # uniform growth: the point came from the initial sphere along its direction
        du = np.abs(uv[:, 0] - truth[:, 0])
        du = np.minimum(du, 1 - du)  # u wraps around
        away = np.abs(V[:, 2]) < 0.95 * np.linalg.norm(V, axis=1)
        assert du[away].max() < UV_TOL and np.abs(uv[:, 1] - truth[:, 1]).max() < UV_TOL, fmt


def test_uvs_survive_remeshing_on_a_disc(uniform):
    from growcli.primitives import primitive_uv

    d = uniform["sheet"]
    V, F, a, uv = meshfile.read_mesh(d / "sheet.ply", uv=True)
    V0, _ = __import__("growcli.primitives", fromlist=["disc"]).disc(1.0, 0.25)
    assert len(V) > 2 * len(V0) and np.ptp(a["age"]) > 0  # remeshing made vertices after the start
    scale = 1.6 ** 0.75  # lengths grow by d**t and a free flat sheet grows without stress
    assert np.abs(V[:, 2]).max() < 1e-6  # it stayed flat
    truth = primitive_uv("disc", V / scale, radius=1.0)
    assert np.abs(uv - truth).max() < UV_TOL


# ------------------------------------------------------------------------------------------------
# Textures: a checker through each file's own UVs

#: What a face's UVs may span beyond its 3D size: around a pole a face spans its share of the turn
#: (a third at a pole of valence 3, as a coarse LOD makes). A face across the seam spans ~1 turn the
#: long way, a LOD vertex averaged across it ~0.5, a pole corner kept at u = 0 up to 0.83.
SEAM_ALLOWANCE = 0.4


def uv_streaks(V: np.ndarray, F: np.ndarray, corner_uv: np.ndarray) -> np.ndarray:
    """``(m,)`` bool: the faces whose texture streaks. A checker of 16 x 8 cells is sampled at a
    grid of barycentric points of each face through its corner UVs ``(m, 3, 2)``; a face may cover
    the cells its 3D size warrants (twice the map's median UV-per-length ratio, so growth's
    stretch passes) and ``SEAM_ALLOWANCE`` of the turn, no more."""
    a, b = np.meshgrid(np.linspace(0, 1, 11), np.linspace(0, 1, 11))
    w = np.stack([a.ravel(), b.ravel()], axis=1)
    w = w[w.sum(axis=1) <= 1]
    bary = np.column_stack([1 - w.sum(axis=1), w])  # (k, 3)
    st = np.einsum("kc,mcj->mkj", bary, corner_uv)  # (m, k, 2) texture samples
    cells = np.floor(st * [16, 8])
    covered_u = (np.ptp(cells[:, :, 0], axis=1) + 1) / 16  # the share of the turn the face's samples cross
    size = np.linalg.norm(V[F] - V[np.roll(F, 1, axis=1)], axis=2).max(axis=1)  # (m,) longest edge
    span = np.ptp(corner_uv[:, :, 0], axis=1)
    ratio = np.median(span / size)
    return covered_u > 2 * ratio * size + SEAM_ALLOWANCE


def file_corner_uv(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, faces and corner UVs ``(m, 3, 2)`` as trimesh reads the file (no merging)."""
    m = trimesh.load(str(path), process=False)
    if isinstance(m, trimesh.Scene):
        m = m.to_mesh()
    V, F = np.asarray(m.vertices), np.asarray(m.faces)
    return V, F, np.asarray(m.visual.uv)[F]


def test_a_checker_does_not_streak_on_any_file_lod_or_frame(pipe):
    _, d = pipe
    files = sorted(p for p in d.rglob("*") if p.suffix in (".ply", ".obj", ".glb"))
    assert {p.name for p in files} >= {"pipe.ply", "pipe.lod50pct.ply", "pipe.lod50pct.obj", "pipe.lod50pct.glb"}
    for path in files:
        V, F, corner_uv = file_corner_uv(path)
        assert not uv_streaks(V, F, corner_uv).any(), path
        if path.suffix == ".ply":  # the check can fail: the same map without the seam path streaks
            Vm, Fm, _, uv = meshfile.read_mesh(path, uv=True)
            assert uv_streaks(Vm, Fm, uv[Fm]).any(), path


def test_the_seam_path_at_a_pole_and_across_the_seam():
    # the tip's face alone: the pole (v = 1) has no u of its own, it takes its face's mean
    _, F_uv, uv_all = meshfile.unwrap_seam(np.array([[0, 1, 2]]), np.array([[0, 1], [0.413, 0.99], [0.585, 0.99]]))
    assert np.ptp(uv_all[F_uv][0, :, 0]) == pytest.approx(0.172)
    # across the seam: the low corner gets a copy at u + 1, the face on the low side keeps the vertex
    uv = np.array([[0.98, 0.5], [0.01, 0.6], [0.99, 0.6], [0.05, 0.6], [0.03, 0.5]])
    src, F_uv, uv_all = meshfile.unwrap_seam(np.array([[0, 1, 2], [1, 3, 4]]), uv)
    assert src.tolist() == [1] and np.allclose(uv_all[:5], uv)
    assert np.allclose(uv_all[F_uv], [[[0.98, 0.5], [1.01, 0.6], [0.99, 0.6]], uv[[1, 3, 4]]])


# ------------------------------------------------------------------------------------------------
# Frame sequences, LODs, provenance


def test_frames_in_every_format_and_lods_outside_the_sequence(pipe):
    import fileseq
    _, d = pipe
    m = json.loads((d / "manifest.json").read_text())
    for fmt in ("ply", "obj", "glb"):
        seqs = fileseq.findSequencesOnDisk(str(d / "frames" / f"pipe.#.{fmt}"))
        assert len(seqs) == 1 and list(seqs[0].frameSet()) == [1, 2] and seqs[0].zfill() == 4
        assert seqs[0].format("{basename}{padding}{extension}") == f"pipe.#.{fmt}"
        # Houdini's $F4 and Blender's #### both expand to four digits: pipe.0001.<fmt>
        assert (d / "frames" / f"pipe.{1:04d}.{fmt}").is_file()
    assert [f["files"] for f in m["frames"]][0] == [f"frames/pipe.0001.{x}" for x in ("ply", "obj", "glb")]
    for seq in fileseq.findSequencesOnDisk(str(d)):
        assert seq.frameSet() is None, f"{seq} reads as a frame sequence"
    V, F, a, uv = meshfile.read_mesh(d / "pipe.lod50pct.ply", uv=True)
    assert set(a) == {"age", "growth"} and uv is not None and len(uv) == len(V)
    Vf, _, af = meshfile.read_mesh(d / "pipe.ply")
    assert a["age"].min() >= af["age"].min() - 1e-6 and a["age"].max() <= af["age"].max() + 1e-6


def test_provenance_in_glb_ply_and_obj(pipe):
    recipe, d = pipe
    m = json.loads((d / "manifest.json").read_text())
    extras = meshfile.glb_json(d / "pipe.glb")["asset"]["extras"]["growcli"]
    assert extras["recipe_sha256"] == m["recipe_sha256"] and extras["seed"] == 5
    assert extras["growcli"] == m["versions"]["growcli"] and extras["meters_per_unit"] == MPU
    header = (d / "pipe.ply").read_bytes().split(b"end_header\n")[0].decode()
    assert f"comment growcli recipe_sha256 {m['recipe_sha256']}\n" in header
    assert "comment growcli seed 5\n" in header and "comment growcli up_axis Z\n" in header
    assert f"comment growcli meters_per_unit {MPU}\n" in header
    obj = (d / "pipe.obj").read_text().splitlines()
    assert f"# growcli recipe_sha256 {m['recipe_sha256']}" in obj and "# growcli up_axis Y" in obj


# ------------------------------------------------------------------------------------------------
# Signals and stdout


def test_sigterm_checkpoints_marks_interrupted_exits_143_and_resumes_identical(pipe, tmp_path):
    recipe, d = pipe
    env = {"OMP_NUM_THREADS": "1"}
    args = ["run", str(recipe), "--quiet", "-o", str(tmp_path / "t")]
    part = tmp_path / "t" / "pipe"
    proc = held.start(*args, at=os.path.join("frames", "pipe.0001.ply"), env=env)  # after frame 1 of 2
    proc.send_signal(signal.SIGTERM)
    out, err = (x.decode() for x in proc.communicate(timeout=300))
    assert proc.returncode == 143, err
    m = json.loads((part / "manifest.json").read_text())
    assert m["status"] == "interrupted" and "SIGTERM" in m["reason"] and io.validate_manifest(m) == []
    assert "SIGTERM" in err and "--resume" in err
    assert str(part / "manifest.json") in out.splitlines()  # what it wrote, on stdout
    assert (part / "checkpoint.npz").is_file() and not (part / "pipe.ply").exists()
    p = subprocess.run([sys.executable, "-m", "growcli", *args, "--resume"], env={**os.environ, **env},
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert mesh_bytes(part) == mesh_bytes(d)
    assert json.loads((part / "manifest.json").read_text())["status"] == "done"


def test_stdout_lists_the_files_written_and_json_gives_one_object(pipe, tmp_path, capsys):
    recipe, _ = pipe
    assert main(["run", str(recipe), "-o", str(tmp_path / "a"), "--quiet", "--set", "time.duration=0.4"]) == 0
    cap = capsys.readouterr()
    lines = cap.out.splitlines()
    d = tmp_path / "a" / "pipe"
    assert lines[-1] == str(d / "manifest.json") and all(Path(x).is_file() for x in lines)
    assert {str(d / f"pipe.{f}") for f in ("ply", "obj", "glb")} <= set(lines)
    assert str(d / "frames" / "pipe.0001.glb") in lines and cap.err == ""
    assert main(["run", str(recipe), "-o", str(tmp_path / "b"), "--log-format", "json",
                 "--set", "time.duration=0.4"]) == 0
    cap = capsys.readouterr()
    (obj,) = [json.loads(x) for x in cap.out.splitlines()]
    assert obj["status"] == "done" and obj["exit_code"] == 0
    assert obj["manifest"] == str(tmp_path / "b" / "pipe" / "manifest.json") and len(obj["written"]) == len(lines)
    assert all(json.loads(x)["event"] for x in cap.err.splitlines())  # progress stays on stderr


def test_resume_without_a_manifest_starts_afresh(pipe, tmp_path):
    # a farm wrapper that always passes --resume needs no special case for a run never started
    recipe, _ = pipe
    assert run(recipe, tmp_path / "none", "--resume") == 0
    assert json.loads((tmp_path / "none" / "pipe" / "manifest.json").read_text())["status"] == "done"


def test_batch_json_log_and_stdout(tmp_path, capsys):
    recipe = write(tmp_path, UNIFORM.format(name="sheet", mesh="{shape: disc, radius: 1.0, edge: 0.3}"), "s.yaml")
    args = ["batch", str(recipe), "-o", str(tmp_path / "b"), "--set", "time.duration=0.25", "--no-contact-sheet"]
    assert main([*args, "--log-format", "json"]) == 0
    cap = capsys.readouterr()
    events = [json.loads(x) for x in cap.err.splitlines()]
    assert events and all(e["event"] == "batch" for e in events)
    assert any(e.get("folder") == "v0000" and e.get("status") == "done" for e in events)
    (obj,) = [json.loads(x) for x in cap.out.splitlines()]
    root = tmp_path / "b" / "sheet"
    assert obj["exit_code"] == 0 and obj["written"] == [str(root / "v0000" / "manifest.json"),
                                                        str(root / "batch.jsonl"), str(root / "batch_summary.json")]
    assert main(args) == 0  # a rerun skips the done variant: only the batch files are written
    assert capsys.readouterr().out.splitlines() == [str(root / "batch.jsonl"), str(root / "batch_summary.json")]


def test_sigterm_stops_a_batch_with_143_and_a_rerun_finishes_it(pipe, tmp_path):
    recipe, d = pipe
    env = {"OMP_NUM_THREADS": "1"}
    args = ["batch", str(recipe), "--quiet", "--no-contact-sheet", "-o", str(tmp_path / "b")]
    ckpt = tmp_path / "b" / "pipe" / "v0000" / "checkpoint.npz"
    proc = held.start(*args, at=os.path.join("v0000", "checkpoint.npz"), env=env)  # the worker, after step 1
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err.decode()
    assert json.loads((ckpt.parent / "manifest.json").read_text())["status"] == "interrupted"
    p = subprocess.run([sys.executable, "-m", "growcli", *args], env={**os.environ, **env}, capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    rec = [json.loads(x) for x in (tmp_path / "b" / "pipe" / "batch.jsonl").read_text().splitlines()]
    assert rec[-1]["status"] == "done" and rec[-1]["resumed"] is True


def test_batch_records_a_complete_command_that_regrows_the_variant_beside_the_batch(tmp_path, capsys):
    from growcli.batch.records import read_records

    recipe = write(tmp_path, UNIFORM.format(name="sheet", mesh="{shape: disc, radius: 1.0, edge: 0.3}"), "s.yaml")
    out = tmp_path / "b"
    assert main(["batch", str(recipe), "-o", str(out), "--set", "time.duration=0.25", "--quiet",
                 "--no-contact-sheet"]) == 0
    cmd = read_records(out / "sheet" / "batch.jsonl")[0]["command"]
    assert cmd[-2:] == ["-o", str(out / "sheet.runs" / "v0000")]
    assert main([*cmd[1:], "--quiet"]) == 0  # as recorded: nothing added
    again = out / "sheet.runs" / "v0000" / "sheet" / "sheet.ply"
    assert again.read_bytes() == (out / "sheet" / "v0000" / "sheet.ply").read_bytes()
    assert sorted(p.name for p in (out / "sheet").iterdir() if p.is_dir()) == ["v0000"]  # the batch untouched


# ------------------------------------------------------------------------------------------------
# One material in every format


def test_one_material_reaches_glb_obj_and_usd(pipe, tmp_path):
    _, d = pipe
    glb = meshfile.glb_json(d / "pipe.glb")["materials"][0]
    assert glb["pbrMetallicRoughness"]["baseColorFactor"][:3] == list(meshfile.CLAY.base_color)
    # OBJ: its mtllib and usemtl name the .mtl beside it, which trimesh reads as the mesh's material
    text = (d / "pipe.obj").read_text()
    assert "mtllib pipe.mtl\n" in text and f"usemtl {meshfile.CLAY.name}\n" in text
    mtl = {line.split()[0]: line.split()[1:] for line in (d / "pipe.mtl").read_text().splitlines()
           if line and not line.startswith("#")}
    assert mtl["newmtl"] == [meshfile.CLAY.name] and [float(x) for x in mtl["Kd"]] == list(meshfile.CLAY.base_color)
    assert float(mtl["Pr"][0]) == meshfile.CLAY.roughness and float(mtl["Pm"][0]) == meshfile.CLAY.metallic
    assert (d / "frames" / "pipe.0001.mtl").is_file() and (d / "pipe.lod50pct.mtl").is_file()
    material = trimesh.load(d / "pipe.obj", process=False).visual.material
    assert material.name == meshfile.CLAY.name
    kd = np.asarray(material.diffuse[:3], dtype=float) / 255
    assert np.allclose(kd, meshfile.CLAY.base_color, atol=1 / 255)
    # USD: a UsdPreviewSurface bound to the mesh, in the run's stage and through a batch's reference
    from pxr import Usd, UsdGeom, UsdShade

    from growcli.output import usd

    root = tmp_path / "pipe"
    shutil.copytree(d, root / "v0000")
    for path, prim in ((usd.export_run(d, tmp_path / "run.usda"), "/pipe/mesh"),
                       (usd.export_batch(root, [("v0000", 5, {})], MPU), "/pipe/mesh")):
        stage = Usd.Stage.Open(str(path))
        mesh = stage.GetPrimAtPath(prim)
        assert mesh.IsA(UsdGeom.Mesh) and mesh.HasAPI(UsdShade.MaterialBindingAPI)
        bound, _ = UsdShade.MaterialBindingAPI(mesh).ComputeBoundMaterial()
        assert bound, path
        source = bound.ComputeSurfaceSource()[0]
        assert source.GetIdAttr().Get() == "UsdPreviewSurface"
        assert tuple(source.GetInput("diffuseColor").Get()) == pytest.approx(meshfile.CLAY.base_color)
        assert source.GetInput("roughness").Get() == pytest.approx(meshfile.CLAY.roughness)
        assert usd.validation_errors(path) == [], path


def test_trimesh_opens_every_output_format(pipe, tmp_path):
    """Pillow is a dependency: trimesh's textured visuals (any file with UVs) need it to copy or export."""
    _, d = pipe
    for path in [d / "pipe.ply", d / "pipe.obj", d / "pipe.glb", d / "pipe.lod50pct.ply"]:
        loaded = trimesh.load(path)
        mesh = loaded.to_mesh() if isinstance(loaded, trimesh.Scene) else loaded
        assert len(mesh.faces) > 0 and mesh.visual.uv is not None, path
        mesh.copy().export(tmp_path / f"again{path.suffix}")
    meshfile.write_mesh(tmp_path / "s.stl", *meshfile.read_mesh(d / "pipe.ply")[:2])
    assert len(trimesh.load(tmp_path / "s.stl").faces) > 0


# ------------------------------------------------------------------------------------------------
# output.final_only, output.lod_names, output.pivot

SMALL = """\
name: small
seed: 2
mesh: {shape: icosphere, radius: 1.0, edge: 0.5}
material: {thickness: 0.03, pressure: 0.01}
time: {duration: 0.4, step: 0.2, frames: {every: 0.2}}
tools:
  - spot: {name: tip, at: {apex: [0, 0, 1]}, radius: 0.9, kernel: smooth, growth: {d1: 1.5, d2: 1.5}}
output: {formats: [ply, glb], lod: [0.25, 0.5], final_only: true, pivot: base}
"""


def test_final_only_engine_lod_names_and_the_base_pivot(tmp_path, capsys):
    recipe = write(tmp_path, SMALL, "small.yaml")
    assert run(recipe, tmp_path / "out") == 0
    d = tmp_path / "out" / "small"
    # the asset only: no frames, no checkpoint; LOD1 the finer (0.5), LOD2 the coarser (0.25)
    assert sorted(p.name for p in d.iterdir()) == ["manifest.json", "small.glb", "small.lodgroup.glb", "small.ply",
                                                   "small_LOD1.glb", "small_LOD1.ply", "small_LOD2.glb",
                                                   "small_LOD2.ply"]
    m = json.loads((d / "manifest.json").read_text())
    assert m["status"] == "done" and m["frames"] == [] and io.validate_manifest(m) == []
    capsys.readouterr()
    assert run(recipe, tmp_path / "out", "--resume") == 2  # said so: nothing to resume, not "no checkpoint"
    assert "is already complete" in capsys.readouterr().err
    faces = {k: len(meshfile.read_mesh(d / f"small{k}.ply")[1]) for k in ("", "_LOD1", "_LOD2")}
    assert faces[""] > faces["_LOD1"] > faces["_LOD2"]
    assert meshfile.glb_json(d / "small_LOD1.glb")["nodes"][0]["name"] == "small_LOD1"  # Unity reads node names
    # the group: one node `small` whose children are the levels, LOD0 the full mesh, in order
    doc = meshfile.glb_json(d / "small.lodgroup.glb")
    root = doc["nodes"][doc["scenes"][0]["nodes"][0]]
    levels = [doc["nodes"][i] for i in root["children"]]
    assert root["name"] == "small" and [n["name"] for n in levels] == ["small_LOD0", "small_LOD1", "small_LOD2"]
    counts = [doc["accessors"][doc["meshes"][n["mesh"]]["primitives"][0]["indices"]]["count"] // 3 for n in levels]
    assert counts == [faces[""], faces["_LOD1"], faces["_LOD2"]]
    assert len(trimesh.load(d / "small.lodgroup.glb").geometry) == 3
    for report in gltf_validate([d / "small.lodgroup.glb", d / "small_LOD2.glb"]):
        assert report["errors"] == 0 and report["warnings"] == 0, report
    # base: the lowest point at z = 0, x and y centred on the base; the LODs share the final mesh's
    # offset (an engine swaps them in place), so theirs is within the decimation's movement of it
    V = meshfile.read_mesh(d / "small.ply")[0]
    assert V[:, 2].min() == pytest.approx(0.0, abs=1e-6 * np.ptp(V[:, 2]))
    base = V[V[:, 2] <= V[:, 2].min() + 0.05 * np.ptp(V[:, 2])]
    assert np.abs(base[:, :2].mean(axis=0)).max() < 0.1
    # a decimated level keeps the final mesh's surface, so its area centroid stays within the
    # decimation's error of the final one; an offset of its own (a pivot applied twice, or not at
    # all) moves it by the whole offset. (Its bounding box is no measure: a level may keep only a
    # vertex or two of an extreme.)
    def centroid(path):
        m = trimesh.Trimesh(*meshfile.read_mesh(path)[:2], process=False)
        return (m.triangles_center * m.area_faces[:, None]).sum(axis=0) / m.area
    for stem in ("small_LOD1", "small_LOD2"):
        shift = np.abs(centroid(d / f"{stem}.ply") - centroid(d / "small.ply")).max()
        assert shift < 0.01 * np.ptp(V, axis=0).max(), (stem, shift)
    Vg = meshfile.read_mesh(d / "small.glb")[0]
    assert np.allclose(Vg, meshfile.read_mesh(d / "small.ply")[0], atol=1e-5)
    # against the same run at the origin: one translation, the shape unchanged
    origin = write(tmp_path, SMALL.replace("pivot: base", "pivot: origin"), "small2.yaml")
    assert run(origin, tmp_path / "o2") == 0
    V0, V1 = meshfile.read_mesh(tmp_path / "o2" / "small" / "small.ply")[0], meshfile.read_mesh(d / "small.ply")[0]
    shift = V1 - V0
    assert np.ptp(shift, axis=0).max() < 1e-5 and shift[0, 2] == pytest.approx(-V0[:, 2].min(), abs=1e-5)


def test_the_pivot_default_is_base_with_rules_and_origin_otherwise():
    from growcli import recipe as rc

    assert rc.load_recipe(ROOT / "recipes" / "plant.yaml").output.pivot == "base"
    assert rc.load_recipe(ROOT / "recipes" / "demo.yaml").output.pivot == "origin"
    plant = rc.load_recipe(ROOT / "recipes" / "plant.yaml", overrides=["output.pivot=centroid"])
    assert plant.output.pivot == "centroid" and plant.resolved()["output"]["pivot"] == "centroid"


def test_percent_lod_names_are_not_read_as_a_sequence_and_engine_names_are_levels(tmp_path):
    assert meshfile.lod_path(tmp_path, "a", 0.25, "glb").name == "a.lod25pct.glb"
    assert meshfile.lod_path(tmp_path, "a", 0.25, "glb", level=2, naming="engine").name == "a_LOD2.glb"
    with pytest.raises(ValueError, match="level"):
        meshfile.lod_path(tmp_path, "a", 0.25, "glb", naming="engine")


BLENDER_OBJ_CHECK = """\
import bpy, json, sys
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.obj_import(filepath=sys.argv[-1])
(ob,) = bpy.context.scene.objects
m = ob.material_slots[0].material
bsdf = [n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED"][0]
print("RESULT " + json.dumps({"name": m.name, "color": list(bsdf.inputs["Base Color"].default_value)[:3],
      "roughness": bsdf.inputs["Roughness"].default_value, "metallic": bsdf.inputs["Metallic"].default_value,
      "uv_layers": len(ob.data.uv_layers)}))
"""


@pytest.mark.skipif(shutil.which("blender") is None, reason="Blender is not installed")
def test_blender_imports_the_obj_with_its_material(pipe):
    _, d = pipe
    p = subprocess.run(["blender", "-b", "--factory-startup", "--python-expr", BLENDER_OBJ_CHECK, "--",
                        str(d / "pipe.obj")], capture_output=True, text=True, timeout=300)
    (line,) = [x for x in p.stdout.splitlines() if x.startswith("RESULT ")]
    got = json.loads(line[len("RESULT "):])
    assert got["name"] == meshfile.CLAY.name and got["uv_layers"] == 1
    assert got["color"] == pytest.approx(list(meshfile.CLAY.base_color), abs=1e-3)
    assert got["roughness"] == pytest.approx(meshfile.CLAY.roughness, abs=1e-3) and got["metallic"] == pytest.approx(0.0)


# ------------------------------------------------------------------------------------------------
# The Makefile: a newcomer's `make demo` needs Python only


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
@pytest.mark.parametrize("target", ["install", "demo", "bench", "cookbook", "gallery"])
def test_make_targets_other_than_test_need_no_npm(tmp_path, target):
    """A dry run from a fresh clone (no .venv, no .tools) with no npm or node on PATH: the steps
    are the Python install and the target's own, and none calls npm."""
    for name in ("Makefile", "pyproject.toml"):
        shutil.copy(ROOT / name, tmp_path / name)
    p = subprocess.run([shutil.which("make"), "-n", target], cwd=tmp_path, capture_output=True, text=True,
                       env={"PATH": str(tmp_path / "empty")}, timeout=60)
    assert p.returncode == 0, p.stderr
    assert "pip install" in p.stdout and "npm" not in p.stdout and "node" not in p.stdout


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_test_installs_and_runs_the_gltf_validator(tmp_path):
    for name in ("Makefile", "pyproject.toml"):
        shutil.copy(ROOT / name, tmp_path / name)
    p = subprocess.run([shutil.which("make"), "-n", "test"], cwd=tmp_path, capture_output=True, text=True,
                       env={"PATH": str(tmp_path / "empty")}, timeout=60)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    npm = [i for i, x in enumerate(lines) if x.startswith("npm install") and "gltf-validator@" in x]
    pytest_run = [i for i, x in enumerate(lines) if "-m pytest" in x]
    assert npm and pytest_run and npm[0] < pytest_run[0]
    # and the tests use it: test_every_glb_passes_the_khronos_validator fails without .tools/
    assert VALIDATOR.relative_to(ROOT).parts[0] == ".tools"


def test_a_final_only_batch_keeps_each_variant_to_its_asset_and_a_rerun_skips_them(tmp_path, capsys):
    recipe = write(tmp_path, SMALL.replace("lod: [0.25, 0.5], ", ""), "small.yaml")
    out = tmp_path / "b"
    assert main(["batch", str(recipe), "--variants", "2", "-o", str(out), "--quiet", "--no-contact-sheet"]) == 0
    for v in ("v0000", "v0001"):
        assert sorted(p.name for p in (out / "small" / v).iterdir()) == ["manifest.json", "small.glb", "small.ply"]
    capsys.readouterr()
    assert main(["batch", str(recipe), "--variants", "2", "-o", str(out), "--no-contact-sheet"]) == 0
    assert capsys.readouterr().err.count("already done (verified), skipped") == 2
