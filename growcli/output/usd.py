"""USD export (optional extra ``growcli[usd]``, needs ``usd-core``): a run as one time-sampled mesh,
a batch as one stage with a variant set.

- :func:`export_run`: ``/<name>`` is an ``Xform`` of model kind ``component`` (the stage's default
  prim) holding the ``Mesh`` ``/<name>/mesh``, whose points, normals, extent, face counts and face
  indices are time-sampled, one sample per frame (time code = frame number, 1-based), so the
  topology may change from frame to frame as remeshing does. Per-vertex attributes found in the
  frame files (``growth``, ``strain``, ...) become time-sampled ``primvars:<name>`` (vertex
  interpolation), the texture coordinates ``primvars:st`` (``texCoord2f[]``, indexed faceVarying, so
  faces across the seam of a wrapped map are right), and the recipe
  time of each frame is ``growcli:time``. ``doubleSided`` is true when the surface is an open sheet.
  The mesh is bound to the material the other formats carry (:func:`bind_look`, a UsdPreviewSurface).
  Frames with a ``part`` attribute (:mod:`growcli.parts`) also give one ``GeomSubset`` of faces per
  part (``/<name>/mesh/stem``, ``…/leaf``: family ``materialBind``, a partition, indices
  time-sampled as the topology is), each bound to that part's material (:data:`growcli.output.meshfile.PART_LOOKS`).
  A run without frame files gets its final mesh at time code 1.
- :func:`export_batch`: one file per variant (``usd/v0017.usdc``) and a stage ``<name>.usda`` whose
  prim ``/<name>`` (kind ``component``) has a variant set ``variant`` with one variant per finished
  variant, each referencing that file's ``/<name>/mesh``, with the seed and sweep values as custom data.

Both files are written atomically, in the recipe frame: ``upAxis`` Z, points in recipe units with
``metersPerUnit`` = ``output.meters_per_unit`` (docs/manifest.md, "Axes and units"). The layer's
``customLayerData`` holds the provenance: ``growcli`` version, ``recipe_sha256``, ``seed``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import atomic, meshfile
from .meshfile import CLAY, PART_LOOKS, FileInfo, Look
from ..parts import PART, PARTS, face_parts


class UsdUnavailable(ImportError):
    """usd-core is not installed."""


def pxr_modules():
    try:
        from pxr import Sdf, Usd, UsdGeom, Vt
    except ImportError as e:
        raise UsdUnavailable("USD export needs usd-core: pip install 'growcli[usd]'") from e
    return Sdf, Usd, UsdGeom, Vt


def validation_errors(path) -> list[str]:
    """Every problem usd-core's validation framework (all registered validators, ``usdchecker``'s
    rules) finds in the stage at ``path``; empty for a clean stage."""
    from pxr import Usd, UsdValidation

    stage = Usd.Stage.Open(str(path))
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    return [f"{e.GetIdentifier()}: {e.GetMessage()}" for e in errors if not e.HasNoError()]


def _stage_metadata(stage, manifest: dict, meters_per_unit: float) -> None:
    """Axes, units (``meters_per_unit``, the recipe's ``output.meters_per_unit``) and provenance of
    a stage written from a run's manifest."""
    _, _, UsdGeom, _ = pxr_modules()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, float(meters_per_unit))
    stage.GetRootLayer().customLayerData = {
        "growcli": {"version": str(manifest.get("versions", {}).get("growcli", "")),
                    "recipe_sha256": str(manifest["recipe_sha256"]), "seed": int(manifest["seed"]),
                    "name": str(manifest["name"])},
    }


def _prim_name(name: str) -> str:
    """A valid USD prim name from a run name (letters, digits, '_'; not starting with a digit)."""
    out = "".join(c if c.isalnum() or c == "_" else "_" for c in name)
    return out if out and not out[0].isdigit() else "_" + out


def bind_look(stage, mesh_prim, prim=None, look: Look = CLAY) -> None:
    """``look`` (default :data:`growcli.output.meshfile.CLAY`) as a ``UsdPreviewSurface`` material
    ``<mesh>/Looks/<name>``, bound (``MaterialBindingAPI``) to ``prim`` (default: the mesh; a part's
    ``GeomSubset``). Under the mesh, so that a stage referencing the mesh prim (a batch's variants)
    brings its materials along."""
    from pxr import Gf, Sdf, UsdShade

    prim = mesh_prim if prim is None else prim
    path = mesh_prim.GetPath().AppendChild("Looks").AppendChild(look.name)
    material = UsdShade.Material.Define(stage, path)
    shader = UsdShade.Shader.Define(stage, path.AppendChild("PreviewSurface"))
    shader.CreateIdAttr("UsdPreviewSurface")
    shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*look.base_color))
    shader.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(float(look.metallic))
    shader.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(float(look.roughness))
    material.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
    UsdShade.MaterialBindingAPI.Apply(prim).Bind(material)


def _part_subsets(stage, mesh, meshes) -> None:
    """One ``GeomSubset`` per part found in any frame's ``part`` attribute, bound to its look; the
    face indices time-sampled per frame (empty where a frame has none of that part yet)."""
    from pxr import UsdGeom, UsdShade, Vt

    if not any(PART in a for *_, a, _ in meshes):
        return
    # a frame without the attribute (none written by growcli) is all stem, so the family stays a partition
    codes = [face_parts(a[PART], F) if PART in a else np.zeros(len(F), np.int64) for _, _, _, F, a, _ in meshes]
    present = sorted({int(c) for fc in codes for c in np.unique(fc)})
    api = UsdGeom.Subset
    for code in present:
        name = PARTS[code]
        sub = api.Define(stage, mesh.GetPath().AppendChild(name))
        sub.CreateElementTypeAttr(UsdGeom.Tokens.face)
        sub.CreateFamilyNameAttr(UsdShade.Tokens.materialBind)
        indices = sub.CreateIndicesAttr()
        for (index, *_), fc in zip(meshes, codes):
            indices.Set(Vt.IntArray.FromNumpy(np.flatnonzero(fc == code).astype(np.int32)), index)
        bind_look(stage, mesh.GetPrim(), sub.GetPrim(), PART_LOOKS[code])
    # every face is in exactly one part's subset
    UsdGeom.Subset.SetFamilyType(mesh, UsdShade.Tokens.materialBind, UsdGeom.Tokens.partition)


def _frames(run_dir: Path, manifest: dict) -> list[tuple[int, float, Path]]:
    frames = [(f["index"], f["time"], run_dir / f["path"]) for f in manifest.get("frames", [])]
    frames = [f for f in frames if f[2].is_file()]
    if not frames and manifest.get("final"):
        last = manifest["frames"][-1]["time"] if manifest.get("frames") else 0.0
        frames = [(1, last, run_dir / manifest["final"])]
    return frames


def _write_stage(path: Path, build) -> Path:
    _, Usd, _, _ = pxr_modules()

    def write(tmp: Path) -> None:
        tmp.unlink()  # USD makes the file itself; in the destination's folder, so relative references resolve
        stage = Usd.Stage.CreateNew(str(tmp))
        if stage is None:
            raise OSError(f"{path}: USD cannot create {tmp}")
        build(stage)
        if not stage.GetRootLayer().Save():
            raise OSError(f"{path}: USD export failed")

    atomic.atomic_write(path, write)
    return path


def export_run(run_dir, out_path=None) -> Path:
    """Write the run in ``run_dir`` (a folder with ``manifest.json``) as a USD file (``.usda``
    or ``.usdc`` by suffix; default ``<run_dir>/<name>.usdc``). Returns the path."""
    Sdf, _, UsdGeom, Vt = pxr_modules()
    run_dir = Path(run_dir)
    manifest = json.loads((run_dir / "manifest.json").read_text(encoding="utf-8"))
    name = manifest["name"]
    out = Path(out_path) if out_path is not None else run_dir / f"{name}.usdc"
    frames = _frames(run_dir, manifest)
    if not frames:
        raise ValueError(f"{run_dir}: no frame or final mesh to export")
    meshes = [(i, t, *meshfile.read_mesh(p, uv=True)) for i, t, p in frames]

    def build(stage) -> None:
        from pxr import Kind, Usd as _Usd

        from ..mesh import vertex_normals

        # a manifest older than output.meters_per_unit: the mesh files' default unit
        mpu = manifest.get("parameters", {}).get("output", {}).get("meters_per_unit", FileInfo.meters_per_unit)
        _stage_metadata(stage, manifest, mpu)
        stage.SetStartTimeCode(meshes[0][0])
        stage.SetEndTimeCode(meshes[-1][0])
        stage.SetTimeCodesPerSecond(24)
        root = UsdGeom.Xform.Define(stage, "/" + _prim_name(name))
        stage.SetDefaultPrim(root.GetPrim())
        _Usd.ModelAPI(root.GetPrim()).SetKind(Kind.Tokens.component)
        root.GetPrim().SetCustomDataByKey("growcli:seed", int(manifest["seed"]))
        root.GetPrim().SetCustomDataByKey("growcli:recipe_sha256", str(manifest["recipe_sha256"]))
        mesh = UsdGeom.Mesh.Define(stage, root.GetPath().AppendChild("mesh"))
        bind_look(stage, mesh.GetPrim())
        mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        mesh.CreateOrientationAttr(UsdGeom.Tokens.rightHanded)
        # an open sheet is seen from both sides
        mesh.CreateDoubleSidedAttr(any(meshfile.is_open_sheet(F) for _, _, _, F, _, _ in meshes))
        points, counts, indices, extent = (mesh.CreatePointsAttr(), mesh.CreateFaceVertexCountsAttr(),
                                           mesh.CreateFaceVertexIndicesAttr(), mesh.CreateExtentAttr())
        normals = mesh.CreateNormalsAttr()
        mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
        t_attr = mesh.GetPrim().CreateAttribute("growcli:time", Sdf.ValueTypeNames.Double)
        pv_api = UsdGeom.PrimvarsAPI(mesh)
        primvars = {}
        st = None
        for index, time, V, F, attrs, uv in meshes:
            V = np.asarray(V, dtype=np.float64)
            F = np.asarray(F, dtype=np.int32)
            points.Set(Vt.Vec3fArray.FromNumpy(V.astype(np.float32)), index)
            normals.Set(Vt.Vec3fArray.FromNumpy(vertex_normals(V, F).astype(np.float32)), index)
            counts.Set(Vt.IntArray.FromNumpy(np.full(len(F), 3, dtype=np.int32)), index)
            indices.Set(Vt.IntArray.FromNumpy(F.ravel()), index)
            extent.Set(Vt.Vec3fArray.FromNumpy(np.stack([V.min(0), V.max(0)]).astype(np.float32)), index)
            t_attr.Set(float(time), index)
            if uv is not None:  # per corner (indexed), so faces across the u seam of a wrapped map use u + 1
                if st is None:
                    st = pv_api.CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.faceVarying)
                _, F_uv, uv_all = meshfile.unwrap_seam(F.astype(np.int64), uv)
                st.Set(Vt.Vec2fArray.FromNumpy(uv_all.astype(np.float32)), index)
                st.SetIndices(Vt.IntArray.FromNumpy(F_uv.astype(np.int32).ravel()), index)
            for aname, values in sorted(attrs.items()):
                values = np.asarray(values)
                if values.ndim != 1 or len(values) != len(V):
                    continue
                if aname not in primvars:
                    primvars[aname] = pv_api.CreatePrimvar(_prim_name(aname), Sdf.ValueTypeNames.FloatArray,
                                                           UsdGeom.Tokens.vertex)
                primvars[aname].Set(Vt.FloatArray.FromNumpy(values.astype(np.float32)), index)
        _part_subsets(stage, mesh, meshes)

    return _write_stage(out, build)


def export_batch(root, variants, meters_per_unit: float, out_path=None) -> Path:
    """Write ``<root>/<name>.usda``: a variant set over the finished variants.

    ``variants``: (folder, seed, sweep values dict) of each variant to include, in order; each
    one's run is exported to ``<root>/usd/<folder>.usdc`` first. ``meters_per_unit``: the batch
    recipe's ``output.meters_per_unit``, the stage's ``metersPerUnit``."""
    Sdf, Usd, UsdGeom, _ = pxr_modules()
    root = Path(root)
    name = root.name
    out = Path(out_path) if out_path is not None else root / f"{name}.usda"
    files = []
    for folder, seed, sweep in variants:
        f = export_run(root / folder, root / "usd" / f"{folder}.usdc")
        files.append((folder, seed, sweep, f))
    if not files:
        raise ValueError(f"{root}: no finished variant to export")

    manifest = json.loads((root / variants[0][0] / "manifest.json").read_text(encoding="utf-8"))

    def build(stage) -> None:
        from pxr import Kind

        _stage_metadata(stage, manifest, meters_per_unit)
        data = dict(stage.GetRootLayer().customLayerData)
        del data["growcli"]["seed"]  # each variant has its own, in its custom data
        stage.GetRootLayer().customLayerData = data
        first = Usd.Stage.Open(str(files[0][3]))
        stage.SetStartTimeCode(first.GetStartTimeCode())
        stage.SetEndTimeCode(first.GetEndTimeCode())
        stage.SetTimeCodesPerSecond(first.GetTimeCodesPerSecond())
        prim = stage.DefinePrim("/" + _prim_name(name), "Xform")
        stage.SetDefaultPrim(prim)
        # one asset whose variants are the runs: a component over the variants' meshes
        Usd.ModelAPI(prim).SetKind(Kind.Tokens.component)
        vset = prim.GetVariantSets().AddVariantSet("variant")
        for folder, seed, sweep, f in files:
            vset.AddVariant(folder)
            vset.SetVariantSelection(folder)
            with vset.GetVariantEditContext():
                child = stage.DefinePrim(prim.GetPath().AppendChild("mesh"))
                # the run's mesh prim itself (not its component root: components do not nest)
                child.GetReferences().AddReference("./" + Path(f).relative_to(out.parent).as_posix(),
                                                   Sdf.Path(f"/{_prim_name(manifest['name'])}/mesh"))
                child.SetCustomDataByKey("growcli:seed", int(seed))
                child.SetCustomDataByKey("growcli:sweep", json.dumps(sweep, sort_keys=True))
        vset.SetVariantSelection(files[0][0])

    return _write_stage(out, build)
