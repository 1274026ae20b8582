"""USD export (optional extra ``growcli[usd]``, needs ``usd-core``): a run as one time-sampled mesh,
a batch as one stage with a variant set.

- :func:`export_run`: ``/<name>`` is a ``Mesh`` whose points, face counts and face indices are
  time-sampled, one sample per frame (time code = frame number, 1-based), so the topology may
  change from frame to frame as remeshing does. Per-vertex attributes found in the frame files
  (``growth``, ``strain``, ...) become time-sampled ``primvars:<name>`` (vertex interpolation), and
  the recipe time of each frame is ``growcli:time``. A run without frame files gets its final mesh
  at time code 1.
- :func:`export_batch`: one file per variant (``usd/v0017.usdc``) and a stage ``<name>.usda`` whose
  prim ``/<name>`` has a variant set ``variant`` with one variant per finished variant, each
  referencing that file, with the seed and sweep values as custom data.

Both files are written atomically; up axis Z, the model units of the recipe.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import io


class UsdUnavailable(ImportError):
    """usd-core is not installed."""


def _pxr():
    try:
        from pxr import Sdf, Usd, UsdGeom, Vt
    except ImportError as e:
        raise UsdUnavailable("USD export needs usd-core: pip install 'growcli[usd]'") from e
    return Sdf, Usd, UsdGeom, Vt


def _prim_name(name: str) -> str:
    """A valid USD prim name from a run name (letters, digits, '_'; not starting with a digit)."""
    out = "".join(c if c.isalnum() or c == "_" else "_" for c in name)
    return out if out and not out[0].isdigit() else "_" + out


def _frames(run_dir: Path, manifest: dict) -> list[tuple[int, float, Path]]:
    frames = [(f["index"], f["time"], run_dir / f["path"]) for f in manifest.get("frames", [])]
    frames = [f for f in frames if f[2].is_file()]
    if not frames and manifest.get("final"):
        last = manifest["frames"][-1]["time"] if manifest.get("frames") else 0.0
        frames = [(1, last, run_dir / manifest["final"])]
    return frames


def _write_stage(path: Path, build) -> Path:
    _, Usd, _, _ = _pxr()

    def write(tmp: Path) -> None:
        tmp.unlink()  # USD makes the file itself; in the destination's folder, so relative references resolve
        stage = Usd.Stage.CreateNew(str(tmp))
        if stage is None:
            raise OSError(f"{path}: USD cannot create {tmp}")
        build(stage)
        if not stage.GetRootLayer().Save():
            raise OSError(f"{path}: USD export failed")

    io.atomic_write(path, write)
    return path


def export_run(run_dir, out_path=None) -> Path:
    """Write the run in ``run_dir`` (a folder with ``manifest.json``) as a USD file (``.usda``
    or ``.usdc`` by suffix; default ``<run_dir>/<name>.usdc``). Returns the path."""
    Sdf, _, UsdGeom, Vt = _pxr()
    run_dir = Path(run_dir)
    manifest = json.loads((run_dir / "manifest.json").read_text(encoding="utf-8"))
    name = manifest["name"]
    out = Path(out_path) if out_path is not None else run_dir / f"{name}.usdc"
    frames = _frames(run_dir, manifest)
    if not frames:
        raise ValueError(f"{run_dir}: no frame or final mesh to export")
    meshes = [(i, t, *io.read_mesh(p)) for i, t, p in frames]

    def build(stage) -> None:
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
        stage.SetStartTimeCode(meshes[0][0])
        stage.SetEndTimeCode(meshes[-1][0])
        stage.SetTimeCodesPerSecond(24)
        mesh = UsdGeom.Mesh.Define(stage, "/" + _prim_name(name))
        stage.SetDefaultPrim(mesh.GetPrim())
        mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        mesh.CreateOrientationAttr(UsdGeom.Tokens.rightHanded)
        points, counts, indices, extent = (mesh.CreatePointsAttr(), mesh.CreateFaceVertexCountsAttr(),
                                           mesh.CreateFaceVertexIndicesAttr(), mesh.CreateExtentAttr())
        t_attr = mesh.GetPrim().CreateAttribute("growcli:time", Sdf.ValueTypeNames.Double)
        pv_api = UsdGeom.PrimvarsAPI(mesh)
        primvars = {}
        for index, time, V, F, attrs in meshes:
            V = np.asarray(V, dtype=np.float64)
            F = np.asarray(F, dtype=np.int32)
            points.Set(Vt.Vec3fArray.FromNumpy(V.astype(np.float32)), index)
            counts.Set(Vt.IntArray.FromNumpy(np.full(len(F), 3, dtype=np.int32)), index)
            indices.Set(Vt.IntArray.FromNumpy(F.ravel()), index)
            extent.Set(Vt.Vec3fArray.FromNumpy(np.stack([V.min(0), V.max(0)]).astype(np.float32)), index)
            t_attr.Set(float(time), index)
            for aname, values in sorted(attrs.items()):
                values = np.asarray(values)
                if values.ndim != 1 or len(values) != len(V):
                    continue
                if aname not in primvars:
                    primvars[aname] = pv_api.CreatePrimvar(_prim_name(aname), Sdf.ValueTypeNames.FloatArray,
                                                           UsdGeom.Tokens.vertex)
                primvars[aname].Set(Vt.FloatArray.FromNumpy(values.astype(np.float32)), index)
        mesh.GetPrim().SetCustomDataByKey("growcli:seed", int(manifest["seed"]))
        mesh.GetPrim().SetCustomDataByKey("growcli:recipe_sha256", str(manifest["recipe_sha256"]))

    return _write_stage(out, build)


def export_batch(root, variants, out_path=None) -> Path:
    """Write ``<root>/<name>.usda``: a variant set over the finished variants.

    ``variants``: (folder, seed, sweep values dict) of each variant to include, in order; each
    one's run is exported to ``<root>/usd/<folder>.usdc`` first."""
    _, Usd, UsdGeom, _ = _pxr()
    root = Path(root)
    name = root.name
    out = Path(out_path) if out_path is not None else root / f"{name}.usda"
    files = []
    for folder, seed, sweep in variants:
        f = export_run(root / folder, root / "usd" / f"{folder}.usdc")
        files.append((folder, seed, sweep, f))
    if not files:
        raise ValueError(f"{root}: no finished variant to export")

    def build(stage) -> None:
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
        first = Usd.Stage.Open(str(files[0][3]))
        stage.SetStartTimeCode(first.GetStartTimeCode())
        stage.SetEndTimeCode(first.GetEndTimeCode())
        stage.SetTimeCodesPerSecond(first.GetTimeCodesPerSecond())
        prim = stage.DefinePrim("/" + _prim_name(name), "Xform")
        stage.SetDefaultPrim(prim)
        vset = prim.GetVariantSets().AddVariantSet("variant")
        for folder, seed, sweep, f in files:
            vset.AddVariant(folder)
            vset.SetVariantSelection(folder)
            with vset.GetVariantEditContext():
                child = stage.DefinePrim(prim.GetPath().AppendChild("mesh"))
                child.GetReferences().AddReference("./" + Path(f).relative_to(out.parent).as_posix())
                child.SetCustomDataByKey("growcli:seed", int(seed))
                child.SetCustomDataByKey("growcli:sweep", json.dumps(sweep, sort_keys=True))
        vset.SetVariantSelection(files[0][0])

    return _write_stage(out, build)
