"""Run outputs on disk: meshes, frame names, LODs, checkpoints and the run manifest.

Every file is written atomically: the bytes go to a temporary file in the destination's folder,
which is fsynced and then renamed over the destination (``os.replace``). A reader therefore sees
either the previous complete file or the new complete file, never a partial one, and a failure
(full disk, exception, kill) leaves the previous file untouched and no temporary file behind
(except after a kill, which leaves a hidden ``.NAME.*.tmp*`` file, never a half-written output).
Parent folders are created as needed.

Same inputs give byte-identical files: the mesh writers embed no date (only the provenance of
:class:`FileInfo`: recipe SHA-256, seed, growcli version, recipe time), attributes are written in
sorted name order, and checkpoints are zip archives with fixed timestamps.

Axes and units (docs/manifest.md, "Axes and units"): positions come in the recipe frame, Z up, in
recipe units. PLY and STL keep it; GLB (glTF 2.0 is +Y up and in metres) and OBJ (Y up by
convention: Blender, Houdini and Maya read it so) are rotated by :data:`Z_UP_TO_Y_UP`, and GLB is
scaled by ``FileInfo.meters_per_unit``. :func:`read_mesh` undoes both.

Mesh formats (PLY, OBJ and GLB written here, STL by trimesh)
    ``ply``
        Binary little-endian, float32 positions, int32 faces, UVs as ``s, t``, each per-vertex
        attribute as a float32 vertex property named after it, provenance as ``comment`` lines.
    ``glb``
        Binary glTF 2.0, one node, mesh and material (``doubleSided`` for an open sheet), float32
        positions, unit vertex normals, ``TEXCOORD_0``, each attribute as the custom vertex
        attribute ``_NAME`` (glTF's convention for application-specific data), float32 scalar;
        provenance in ``asset.extras.growcli``.
    ``obj``
        Text, positions with 8 decimals, ``vt`` UVs, no attributes (OBJ has no place for them),
        provenance as ``#`` comments.
    ``stl``
        Binary, float32, per-face normals only, no attributes (STL has no place for them).

UV maps that wrap around (cylinder, sphere) jump from ``u ~ 1`` to 0 on a seam: OBJ and USD index
UVs per corner and GLB copies the seam's vertices, so faces across it use ``u + 1``
(:func:`unwrap_seam`); PLY keeps one UV per vertex.
"""

from __future__ import annotations

import json
import math
import os
import platform
import re
import struct
import tempfile
import zipfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StringConstraints, ValidationError, model_validator

from .mesh import merge_equal_vertices

__all__ = [
    "ATTRIBUTE_FORMATS",
    "FORMATS",
    "FrameModel",
    "MANIFEST_VERSION",
    "Manifest",
    "ManifestModel",
    "atomic_write",
    "atomic_write_bytes",
    "atomic_write_json",
    "FileInfo",
    "Y_UP_FORMATS",
    "Z_UP_TO_Y_UP",
    "frame_path",
    "glb_json",
    "is_open_sheet",
    "unwrap_seam",
    "load_checkpoint",
    "lod_path",
    "read_mesh",
    "save_checkpoint",
    "validate_manifest",
    "versions",
    "write_lods",
    "write_mesh",
]

FORMATS = ("ply", "obj", "glb", "stl")
#: Formats that keep per-vertex attributes.
ATTRIBUTE_FORMATS = ("ply", "glb")
#: Version of the manifest layout documented in ``docs/manifest.md``.
MANIFEST_VERSION = 1

_ATTR_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
# PLY vertex property names trimesh reads as geometry, colour or texture coordinates.
_PLY_RESERVED = frozenset(
    "x y z nx ny nz red green blue alpha s t u v texture_u texture_v".split()
)
_CHECKPOINT_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*")
_META_KEY = "__meta__"
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)  # earliest zip timestamp: fixed, so archives are reproducible

#: Rotation from the recipe frame (Z up) to the Y-up frame of glTF and OBJ: ``(x, y, z) -> (x, z, -y)``,
#: a -90 degree turn about +X (what Blender's glTF and OBJ exporters do), so winding is kept.
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
#: Formats written Y up (rotated by :data:`Z_UP_TO_Y_UP`); the others keep the recipe's Z up.
Y_UP_FORMATS = ("glb", "obj")


@dataclass(frozen=True)
class FileInfo:
    """What a mesh file records about itself: the length unit and where it came from.

    Attributes
    ----------
    meters_per_unit : float
        Metres per recipe length unit (``output.meters_per_unit``). GLB positions are multiplied by
        it (glTF is in metres); the other formats keep recipe units and record it as a comment.
    provenance : dict of str to str or int
        ``name``, ``recipe_sha256``, ``seed``, ``growcli`` (version), ``time``: whatever the run
        knows; written as PLY and OBJ comments and GLB ``asset.extras.growcli``.
    """

    meters_per_unit: float = 1.0
    provenance: Mapping[str, Any] = field(default_factory=dict)

    def extras(self) -> dict[str, Any]:
        return {**{k: self.provenance[k] for k in sorted(self.provenance)}, "meters_per_unit": self.meters_per_unit}

    def comment_lines(self, up: str = "Z") -> list[str]:
        lines = [f"growcli {k} {v}" for k, v in self.extras().items()]
        return lines + [f"growcli up_axis {up}"]


# --------------------------------------------------------------------------------------------------
# Atomic writes
# --------------------------------------------------------------------------------------------------


def _file_mode() -> int:
    """Mode for new files, ``0o666`` less the umask (``mkstemp`` alone would give ``0o600``)."""
    try:  # read the umask without changing it (os.umask would, briefly, for every thread)
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (not possible on every platform: best effort)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path, write: Callable[[Path], None]) -> None:
    """Produce the file ``path`` atomically with ``write(tmp)``, which writes to the path ``tmp``.

    ``tmp`` is a new empty file in the same folder, with the same suffix as ``path`` (so writers
    that pick a format from the extension, such as OpenImageIO, pick the right one). After
    ``write`` returns, ``tmp`` is fsynced and renamed to ``path``. If anything raises, ``tmp`` is
    removed and ``path`` is left as it was.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; its folder is created if missing.
    write : callable
        ``write(tmp: Path) -> None``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    tmp = Path(tmp_name)
    try:
        os.fchmod(fd, _file_mode())
        os.close(fd)
        fd = -1
        write(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        os.fsync(fd)
        os.close(fd)
        fd = -1
        os.replace(tmp, path)
    except BaseException:
        if fd >= 0:
            os.close(fd)
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_write`)."""
    data = bytes(data)

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            f.write(data)

    atomic_write(path, write)


def atomic_write_json(path, obj) -> None:
    """Write ``obj`` as strict JSON (sorted keys, indent 2, trailing newline) atomically.

    Raises
    ------
    ValueError
        If ``obj`` holds NaN or infinity, which JSON cannot represent.
    TypeError
        If ``obj`` holds something JSON cannot represent.
    """
    text = json.dumps(obj, sort_keys=True, indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    atomic_write_bytes(path, text.encode("utf-8"))


# --------------------------------------------------------------------------------------------------
# Meshes
# --------------------------------------------------------------------------------------------------


def _mesh_format(path: Path) -> str:
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        expected = ", ".join(f".{f}" for f in FORMATS)
        raise ValueError(f"{path}: unknown mesh format {path.suffix!r} (expected one of {expected})")
    return fmt


def _checked_mesh(V, F) -> tuple[np.ndarray, np.ndarray]:
    V = np.asarray(V)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3 or not np.issubdtype(V.dtype, np.floating):
        raise ValueError(f"V must be an (n, 3) float array, got shape {V.shape} dtype {V.dtype}")
    if F.ndim != 2 or F.shape[1] != 3 or not np.issubdtype(F.dtype, np.integer):
        raise ValueError(f"F must be an (m, 3) integer array, got shape {F.shape} dtype {F.dtype}")
    if len(F) == 0:
        raise ValueError("the mesh has no faces")
    if not np.isfinite(V).all():
        raise ValueError("V holds NaN or infinite coordinates")
    if F.min() < 0 or F.max() >= len(V):
        raise ValueError(f"F refers to vertices outside 0..{len(V) - 1}")
    return V.astype(np.float64, copy=False), F.astype(np.int64, copy=False)


def _checked_attributes(attributes: Mapping[str, np.ndarray] | None, n: int) -> dict[str, np.ndarray]:
    """Attributes as float32 ``(n,)`` arrays, in sorted name order (so the file is independent of
    the order a dict was filled in)."""
    out: dict[str, np.ndarray] = {}
    for name in sorted(attributes or {}):
        values = np.asarray(attributes[name])
        if not isinstance(name, str) or not _ATTR_NAME.fullmatch(name):
            raise ValueError(f"attribute name {name!r}: expected a letter then letters, digits or _")
        if name in _PLY_RESERVED:
            raise ValueError(f"attribute name {name!r} is reserved by PLY for geometry or colour")
        numeric = np.issubdtype(values.dtype, np.floating) or np.issubdtype(values.dtype, np.integer)
        if values.shape != (n,) or not numeric:
            got = f"shape {values.shape} dtype {values.dtype}"
            raise ValueError(f"attribute {name!r}: expected ({n},) numbers, got {got}")
        values = values.astype(np.float32)
        if not np.isfinite(values).all():
            raise ValueError(f"attribute {name!r} holds NaN or values too large for float32")
        out[name] = values
    return out


def is_open_sheet(F: np.ndarray) -> bool:
    """True if some edge has a single face: an open sheet (a disc, a leaf), seen from both sides.
    Counts edges directly, so it also holds for the non-manifold meshes a decimation may make."""
    e = np.sort(np.asarray(F)[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(e[:, 0] * (int(e.max()) + 1) + e[:, 1], return_counts=True)
    return bool((counts == 1).any())


def unwrap_seam(F: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-corner UVs for faces that cross the ``u = 0 / 1`` seam of a wrapped map.

    A per-vertex map that goes round a cylinder or a sphere jumps from ``u ~ 1`` back to 0; a face
    with corners on both sides would interpolate ``u`` the long way round, across the whole texture.
    Each such corner with ``u < 0.5`` instead uses a copy of its vertex whose ``u`` is one more (the
    same texel under glTF's default ``REPEAT`` wrapping).

    Parameters
    ----------
    F : (m, 3) int64
    uv : (n, 2) float64

    Returns
    -------
    src : (k,) int64
        The vertices that get a copy; copy ``j`` is vertex ``n + j``.
    F_uv : (m, 3) int64
        ``F`` with the crossing faces' low corners pointing at the copies.
    uv_all : (n + k, 2) float64
        ``uv`` followed by the copies' UVs.
    """
    u = uv[F, 0]
    cross = (u.max(axis=1) - u.min(axis=1)) > 0.5
    low = cross[:, None] & (u < 0.5)
    src = np.unique(F[low])
    copy = np.full(len(uv), -1, dtype=np.int64)
    copy[src] = len(uv) + np.arange(len(src))
    F_uv = F.copy()
    F_uv[low] = copy[F[low]]
    return src, F_uv, np.concatenate([uv, uv[src] + [1.0, 0.0]])


def _ply_bytes(V, F, attributes, uv, info: FileInfo) -> bytes:
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if uv is not None:
        fields += [("s", "<f4"), ("t", "<f4")]
    fields += [(name, "<f4") for name in attributes]
    data = np.empty(len(V), dtype=fields)
    data["x"], data["y"], data["z"] = V.T
    if uv is not None:
        data["s"], data["t"] = uv.T
    for name, values in attributes.items():
        data[name] = values
    faces = np.empty(len(F), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    faces["n"], faces["i"] = 3, F
    header = ["ply", "format binary_little_endian 1.0"]
    header += [f"comment {line}" for line in info.comment_lines()]
    header.append(f"element vertex {len(V)}")
    header += [f"property float {name}" for name, _ in fields]
    header += [f"element face {len(F)}", "property list uchar int vertex_indices", "end_header"]
    return ("\n".join(header) + "\n").encode("ascii") + data.tobytes() + faces.tobytes()


def _obj_bytes(V, F, uv, info: FileInfo) -> bytes:
    lines = [f"# {line}" for line in info.comment_lines(up="Y")]
    P = V @ Z_UP_TO_Y_UP.T
    lines += [f"v {x:.8f} {y:.8f} {z:.8f}" for x, y, z in P.tolist()]
    if uv is None:
        lines += [f"f {a} {b} {c}" for a, b, c in (F + 1).tolist()]
    else:
        _, F_uv, uv_all = unwrap_seam(F, uv)  # OBJ indexes UVs per corner: no vertex is copied
        lines += [f"vt {u:.8f} {v:.8f}" for u, v in uv_all.tolist()]
        lines += [f"f {a}/{x} {b}/{y} {c}/{z}" for (a, b, c), (x, y, z) in zip((F + 1).tolist(), (F_uv + 1).tolist())]
    return ("\n".join(lines) + "\n").encode("ascii")


# glTF constants (glTF 2.0 specification, section 5)
_GL_FLOAT, _GL_UNSIGNED_INT = 5126, 5125
_GL_ARRAY_BUFFER, _GL_ELEMENT_ARRAY_BUFFER = 34962, 34963
#: Base colour of the one glTF material: the clay of the previews, linear RGB.
_CLAY = [0.604, 0.404, 0.300, 1.0]


def _glb_bytes(V, F, attributes, uv, info: FileInfo) -> bytes:
    """Binary glTF 2.0: one node, one mesh, one material, one buffer; Y up, metres (see module notes)."""
    from .mesh import vertex_normals

    N = vertex_normals(V, F)  # of the connected surface, before any seam copy: smooth across the seam
    open_sheet = is_open_sheet(F)  # seen from both sides
    if uv is not None:  # glTF attributes are per vertex: faces across the seam use copies
        src, F, uv = unwrap_seam(F, uv)
        V, N = np.concatenate([V, V[src]]), np.concatenate([N, N[src]])
        attributes = {k: np.concatenate([x, x[src]]) for k, x in attributes.items()}
    P = (V @ Z_UP_TO_Y_UP.T * info.meters_per_unit).astype(np.float32)
    N = (N @ Z_UP_TO_Y_UP.T).astype(np.float32)
    norm = np.linalg.norm(N, axis=1, keepdims=True)
    # glTF requires unit normals: a vertex without area (none in a valid mesh) gets +Y
    N = np.where(norm > 0.5, N / np.where(norm > 0, norm, 1), np.float32([0, 1, 0])).astype(np.float32)
    blob = bytearray()
    views: list[dict] = []
    accessors: list[dict] = []

    def add(arr: np.ndarray, kind: str, component: int, target: int, bounds: bool = False) -> int:
        raw = np.ascontiguousarray(arr).tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(raw), "target": target})
        blob.extend(raw + b"\0" * (-len(raw) % 4))
        acc = {"bufferView": len(views) - 1, "componentType": component, "count": len(arr), "type": kind}
        if bounds:
            acc["min"], acc["max"] = arr.min(axis=0).tolist(), arr.max(axis=0).tolist()
        accessors.append(acc)
        return len(accessors) - 1

    attrs = {"POSITION": add(P, "VEC3", _GL_FLOAT, _GL_ARRAY_BUFFER, bounds=True),
             "NORMAL": add(N, "VEC3", _GL_FLOAT, _GL_ARRAY_BUFFER)}
    if uv is not None:  # glTF puts the texture origin at the top left: t = 1 - v
        st = np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=1).astype(np.float32)
        attrs["TEXCOORD_0"] = add(st, "VEC2", _GL_FLOAT, _GL_ARRAY_BUFFER)
    for name, values in attributes.items():
        attrs[f"_{name}"] = add(values, "SCALAR", _GL_FLOAT, _GL_ARRAY_BUFFER)
    indices = add(F.astype(np.uint32).ravel(), "SCALAR", _GL_UNSIGNED_INT, _GL_ELEMENT_ARRAY_BUFFER)
    from . import __version__

    name = str(info.provenance.get("name", "mesh"))
    doc = {
        "asset": {"version": "2.0", "generator": f"growcli {__version__}", "extras": {"growcli": info.extras()}},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": name}],
        "meshes": [{"name": name, "primitives": [{"attributes": attrs, "indices": indices, "material": 0, "mode": 4}]}],
        "materials": [{"name": "growcli_clay", "doubleSided": open_sheet,
                       "pbrMetallicRoughness": {"baseColorFactor": _CLAY, "metallicFactor": 0.0,
                                                "roughnessFactor": 0.8}}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob)}],
    }
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False).encode("utf-8")
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    out = bytearray(struct.pack("<4sII", b"glTF", 2, total))
    out += struct.pack("<I4s", len(text), b"JSON") + text
    out += struct.pack("<I4s", len(blob), b"BIN\0") + blob
    return bytes(out)


def _export_mesh(fmt: str, V, F, attributes: dict[str, np.ndarray], uv, info: FileInfo) -> bytes:
    """File bytes of a mesh in ``fmt`` (arguments already checked)."""
    if fmt == "ply":
        return _ply_bytes(V, F, attributes, uv, info)
    if fmt == "glb":
        return _glb_bytes(V, F, attributes, uv, info)
    if fmt == "obj":
        return _obj_bytes(V, F, uv, info)
    import trimesh  # heavy import, only needed here

    mesh = trimesh.Trimesh(vertices=V, faces=F, process=False, validate=False)
    return bytes(mesh.export(file_type="stl"))


def _checked_uv(uv, n: int) -> np.ndarray | None:
    if uv is None:
        return None
    uv = np.asarray(uv)
    if uv.shape != (n, 2) or not np.issubdtype(uv.dtype, np.floating) or not np.isfinite(uv).all():
        raise ValueError(f"uv must be ({n}, 2) finite floats, got shape {uv.shape} dtype {uv.dtype}")
    return uv.astype(np.float64, copy=False)


def write_mesh(path, V, F, attributes: Mapping[str, np.ndarray] | None = None, *, uv=None,
               info: FileInfo | None = None) -> None:
    """Write a triangle mesh, atomically, in the format given by the suffix of ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        Ends in ``.ply``, ``.obj``, ``.glb`` or ``.stl`` (any case).
    V : (n, 3) float
        Finite vertex positions in the recipe frame (Z up, model units); GLB and OBJ are rotated
        to Y up and GLB scaled to metres on the way out (module notes).
    F : (m, 3) int
        Faces, ``m >= 1``, indices in ``0 .. n-1``.
    attributes : dict of str to (n,) float, optional
        Per-vertex scalars, stored as float32. Kept by PLY (vertex property ``NAME``) and GLB
        (custom attribute ``_NAME``); OBJ and STL cannot hold them and ignore them. Names start
        with a letter, then letters, digits or ``_``; PLY's own names (``x``, ``nx``, ``red``,
        ...) are refused.
    uv : (n, 2) float, optional
        Texture coordinates, origin at the bottom left: PLY ``s, t``, OBJ ``vt``, GLB
        ``TEXCOORD_0`` (stored as ``(u, 1 - v)``, glTF's origin being the top left). STL ignores them.
    info : FileInfo, optional
        Units and provenance written into the file (PLY comments, OBJ comments, GLB
        ``asset.extras.growcli``).

    Raises
    ------
    ValueError
        Unknown suffix, malformed arrays, non-finite values or bad attribute names.
    """
    path = Path(path)
    fmt = _mesh_format(path)
    V, F = _checked_mesh(V, F)
    attrs = _checked_attributes(attributes, len(V))
    atomic_write_bytes(path, _export_mesh(fmt, V, F, attrs, _checked_uv(uv, len(V)), info or FileInfo()))


def glb_json(path) -> dict:
    """The JSON chunk of a GLB file (``asset``, ``accessors``, ...)."""
    data = Path(path).read_bytes()
    magic, _, _ = struct.unpack_from("<4sII", data, 0)
    length, kind = struct.unpack_from("<I4s", data, 12)
    if magic != b"glTF" or kind != b"JSON":
        raise ValueError(f"{path}: not a binary glTF file")
    return json.loads(data[20:20 + length].decode("utf-8"))


def read_mesh(path, uv: bool = False):
    """Read a mesh file with trimesh, with its per-vertex attributes, in the recipe frame.

    Parameters
    ----------
    path : str or os.PathLike
        Any format trimesh reads; attributes are read back from PLY vertex properties and GLB
        custom attributes (``_NAME`` is returned as ``NAME``). GLB and OBJ files are Y up by
        convention: they are turned back to Z up with :data:`Z_UP_TO_Y_UP`, and a GLB written by
        growcli is scaled back from metres to recipe units (its ``asset.extras.growcli``).
    uv : bool
        Also return the texture coordinates (origin at the bottom left).

    Returns
    -------
    V : (n, 3) float64
    F : (m, 3) int64
    attributes : dict of str to (n,) float64
    uv : (n, 2) float64 or None
        Only with ``uv=True``.

    Raises
    ------
    FileNotFoundError
        If ``path`` is not a file.
    growcli.mesh.MeshError
        If the file cannot be parsed or holds no triangles; the message starts with the path.
    """
    from .primitives import read_trimesh

    path = Path(path)
    mesh = read_trimesh(path)
    V = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    F = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    fmt = path.suffix.lower().lstrip(".")
    keep = None
    # STL repeats each corner per face, GLB and OBJ copy the vertices on a UV seam: share equal positions
    if fmt in ("stl", "glb", "obj"):
        keep, new = merge_equal_vertices(V)
        V, F = V[keep], new[F]
    if fmt in Y_UP_FORMATS or fmt == "gltf":
        V = V @ Z_UP_TO_Y_UP  # the inverse (transpose) of the rotation, applied to row vectors
    if fmt == "glb":
        extras = glb_json(path).get("asset", {}).get("extras", {}).get("growcli", {})
        V = V / float(extras.get("meters_per_unit", 1.0))
    n = len(V)
    attributes: dict[str, np.ndarray] = {}
    raw = mesh.metadata.get("_ply_raw")
    if raw is not None and "vertex" in raw:  # PLY: extra vertex properties
        data = raw["vertex"]["data"]
        for name in data.dtype.names or ():
            column = data[name]
            if name not in _PLY_RESERVED and column.shape == (n,):
                attributes[name] = column.astype(np.float64)
    n_file = len(mesh.vertices)
    for key, values in mesh.vertex_attributes.items():  # GLB: custom attributes `_NAME`
        values = np.asarray(values)
        if key.startswith("_") and len(values) == n_file and values.size == n_file:
            values = values.reshape(n_file)
            attributes[key[1:]] = (values if keep is None else values[keep]).astype(np.float64)
    attributes = dict(sorted(attributes.items()))
    if not uv:
        return V, F, attributes
    tex = mesh.vertex_attributes.get("uv")
    if tex is not None and np.shape(tex) == (n_file, 2):
        tex = np.asarray(tex, dtype=np.float64)
        if keep is not None:  # a seam copy's u is its vertex's + 1 (unwrap_seam): keep the smallest
            u = np.full(len(keep), np.inf)
            np.minimum.at(u, new, tex[:, 0])
            tex = np.stack([u, tex[keep, 1]], axis=1)
    else:
        tex = None
    return V, F, attributes, tex


def frame_path(out_dir, name: str, index: int, fmt: str = "ply") -> Path:
    """Path of frame ``index`` of run ``name``: ``out_dir/frames/<name>.0001.ply``.

    Frames are numbered from 1 and zero-padded to 4 digits (more digits past 9999).
    """
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 1:
        raise ValueError(f"frame index must be an integer >= 1, got {index!r}")
    if fmt not in FORMATS:
        raise ValueError(f"unknown mesh format {fmt!r} (expected one of {', '.join(FORMATS)})")
    return Path(out_dir) / "frames" / f"{name}.{int(index):04d}.{fmt}"


def lod_path(out_dir, name: str, ratio: float, fmt: str = "ply") -> Path:
    """Path of the LOD keeping ``ratio`` of the faces: ``out_dir/<name>.lod25pct.ply`` for 0.25.

    The share is written in percent (up to 6 significant digits) followed by letters, so that no
    sequence tool (fileseq, Houdini, Blender) reads a LOD as a frame of the ``<name>`` sequence.
    """
    if fmt not in FORMATS:
        raise ValueError(f"unknown mesh format {fmt!r} (expected one of {', '.join(FORMATS)})")
    return Path(out_dir) / f"{name}.lod{float(ratio) * 100:.6g}pct.{fmt}"


def write_lods(out_dir, name: str, V, F, ratios, formats, attributes: Mapping[str, np.ndarray] | None = None,
               *, uv=None, info: FileInfo | None = None) -> list[Path]:
    """Simplified versions of a mesh (quadric decimation by fast-simplification), with its attributes.

    Parameters
    ----------
    out_dir : str or os.PathLike
    name : str
        Run name; files are :func:`lod_path` ``(out_dir, name, ratio, fmt)``.
    V : (n, 3) float
    F : (m, 3) int
    ratios : sequence of float
        Share of faces each LOD keeps, in ``(0, 1)``; ``target_reduction = 1 - ratio``. The
        decimation is deterministic; it reaches the target to within a few faces unless the mesh
        is too coarse.
    formats : sequence of str
        Formats from :data:`FORMATS`; each LOD is written in each.
    attributes : dict of str to (n,) float, optional
    uv : (n, 2) float, optional
        Carried to each LOD vertex as the mean over the full-resolution vertices merged into it
        (the decimation's vertex map), as :func:`write_mesh` writes them.
    info : FileInfo, optional

    Returns
    -------
    list of Path
        The files written, ratio by ratio, formats in the given order.
    """
    import fast_simplification  # heavy import, only needed here

    V, F = _checked_mesh(V, F)
    attrs = _checked_attributes(attributes, len(V))
    uv = _checked_uv(uv, len(V))
    formats = list(formats)
    for fmt in formats:
        if fmt not in FORMATS:
            raise ValueError(f"unknown mesh format {fmt!r} (expected one of {', '.join(FORMATS)})")
    names = [lod_path(out_dir, name, r).name for r in ratios]
    if len(set(names)) != len(names):
        raise ValueError(f"LOD ratios {list(ratios)} give the same file name twice")
    written: list[Path] = []
    for ratio in ratios:
        ratio = float(ratio)
        if not 0.0 < ratio < 1.0:
            raise ValueError(f"LOD ratio must be in (0, 1), got {ratio!r}")
        P, T = np.ascontiguousarray(V), np.ascontiguousarray(F, dtype=np.int32)
        _, _, collapses = fast_simplification.simplify(P, T, target_reduction=1.0 - ratio, return_collapses=True)
        Vs, Fs, owner = fast_simplification.replay_simplification(P, T, collapses)
        owner = np.asarray(owner, dtype=np.int64)
        weight = np.bincount(owner, minlength=len(Vs)).astype(np.float64)

        def carried(x: np.ndarray) -> np.ndarray:
            x = x.reshape(len(V), -1).astype(np.float64)
            cols = [np.bincount(owner, x[:, j], minlength=len(Vs)) for j in range(x.shape[1])]
            return np.stack(cols, axis=1) / np.maximum(weight, 1.0)[:, None]

        lod_attrs = {k: carried(x)[:, 0] for k, x in attrs.items()}
        lod_uv = None if uv is None else carried(uv)
        for fmt in formats:
            path = lod_path(out_dir, name, ratio, fmt)
            write_mesh(path, np.asarray(Vs, dtype=np.float64), np.asarray(Fs, dtype=np.int64), lod_attrs,
                       uv=lod_uv, info=info)
            written.append(path)
    return written


# --------------------------------------------------------------------------------------------------
# Checkpoints
# --------------------------------------------------------------------------------------------------


def save_checkpoint(path, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> None:
    """Save the full state of a run, atomically and reproducibly, as an ``.npz`` archive.

    Parameters
    ----------
    path : str or os.PathLike
    arrays : dict of str to ndarray
        Stored with their dtype and shape unchanged (the engine's float64 state stays float64), so
        :func:`load_checkpoint` gives them back bit for bit. Names: letters, digits, ``_ . -``;
        ``__meta__`` is reserved. Object arrays are refused.
    meta : dict
        JSON data (step index, tool state, ``Generator.bit_generator.state``, ...), stored in the
        archive as the UTF-8 JSON member ``__meta__`` (sorted keys; big integers are exact).

    Notes
    -----
    The archive is a plain uncompressed ``np.savez``-compatible zip whose members carry a fixed
    timestamp, in sorted name order, so the same state always gives the same bytes.
    """
    text = json.dumps(dict(meta), sort_keys=True, allow_nan=False, separators=(",", ":"))
    members: dict[str, np.ndarray] = {}
    for key in sorted(arrays):
        if not isinstance(key, str) or not _CHECKPOINT_KEY.fullmatch(key) or key == _META_KEY:
            expected = f"letters, digits, _ . - (and not {_META_KEY})"
            raise ValueError(f"checkpoint array name {key!r}: expected {expected}")
        arr = np.asarray(arrays[key])
        if arr.dtype.hasobject:
            raise ValueError(f"checkpoint array {key!r} has dtype {arr.dtype}: only plain arrays are stored")
        members[key] = arr
    members[_META_KEY] = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)

    buf = BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for key, arr in members.items():
            member = BytesIO()
            # C order whatever the input layout (ascontiguousarray would turn 0-d arrays into 1-d)
            np.lib.format.write_array(member, np.asarray(arr, order="C"), allow_pickle=False)
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_EPOCH)
            info.create_system = 3  # unix, whatever the host: same bytes everywhere
            info.external_attr = 0o644 << 16
            zf.writestr(info, member.getvalue())
    atomic_write_bytes(path, buf.getvalue())


def load_checkpoint(path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a checkpoint written by :func:`save_checkpoint`.

    Returns
    -------
    arrays : dict of str to ndarray
        Bit-identical to what was saved.
    meta : dict

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file is not a growcli checkpoint.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such checkpoint")
    if not zipfile.is_zipfile(path):  # np.load would try to unpickle anything else
        raise ValueError(f"{path}: not a growcli checkpoint (not an npz archive)")
    try:
        with np.load(path, allow_pickle=False) as z:
            names = z.files
            if _META_KEY not in names:
                raise ValueError(f"{path}: not a growcli checkpoint (no {_META_KEY} member)")
            arrays = {k: z[k] for k in names if k != _META_KEY}
            meta = json.loads(z[_META_KEY].tobytes().decode("utf-8"))
    except (OSError, zipfile.BadZipFile, EOFError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable growcli checkpoint: {exc}") from exc
    return arrays, meta


# --------------------------------------------------------------------------------------------------
# Manifest
# --------------------------------------------------------------------------------------------------


def versions() -> dict[str, str]:
    """Versions of growcli, Python and every library that shapes a run's results, and the platform.

    Returns
    -------
    dict of str to str
        Keys ``growcli, python, numpy, scipy, numba, trimesh, fast_simplification, OpenImageIO,
        platform``; ``"not installed"`` for a missing library.
    """
    from importlib.metadata import PackageNotFoundError, version

    from . import __version__

    out = {"growcli": __version__, "python": platform.python_version()}
    for key, dist in (
        ("numpy", "numpy"),
        ("scipy", "scipy"),
        ("numba", "numba"),
        ("trimesh", "trimesh"),
        ("fast_simplification", "fast-simplification"),
        ("OpenImageIO", "OpenImageIO"),
    ):
        try:
            out[key] = version(dist)
        except PackageNotFoundError:
            out[key] = "not installed"
    out["platform"] = f"{platform.system()}-{platform.machine()}"
    return out


_Status = Literal["running", "done", "failed", "interrupted"]
# A path relative to the manifest's folder, with POSIX separators.
_RelPath = Annotated[str, StringConstraints(pattern=r"^[^/\\][^\\]*$")]


class FrameModel(BaseModel):
    """One written frame. Keys beyond these are extra data the run chose to record."""

    model_config = ConfigDict(extra="allow", strict=True)

    index: int = Field(ge=1)
    time: float
    path: _RelPath
    vertices: int = Field(ge=0)
    faces: int = Field(ge=0)
    energy: float | None
    iterations: int = Field(ge=0)
    stop: str
    seconds: float = Field(ge=0)


class ManifestModel(BaseModel):
    """Schema of ``manifest.json`` (documented field by field in ``docs/manifest.md``)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    manifest_version: Literal[1]
    name: str = Field(min_length=1)
    status: _Status
    reason: str | None
    recipe_path: _RelPath
    recipe_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    seed: int = Field(ge=0)
    parameters: dict[str, Any]
    versions: dict[str, str]
    command: list[str]
    final: _RelPath | None
    frames: list[FrameModel]
    extra: dict[str, Any]

    @model_validator(mode="after")
    def _consistent(self):
        indices = [f.index for f in self.frames]
        if any(b <= a for a, b in zip(indices, indices[1:])):
            raise ValueError("frames must be in strictly increasing index order")
        if self.status == "done" and self.final is None:
            raise ValueError("a done run must name its final mesh")
        if self.status in ("failed", "interrupted") and not self.reason:
            raise ValueError(f"a{'n' * (self.status == 'interrupted')} {self.status} run must give a reason")
        if self.status not in ("failed", "interrupted") and self.reason is not None:
            raise ValueError(f"reason is only set on a failed or interrupted run (status is {self.status})")
        return self


def validate_manifest(obj) -> list[str]:
    """Check a loaded ``manifest.json`` against :class:`ManifestModel`.

    Returns
    -------
    list of str
        One ``field.path: what is wrong`` message per problem; empty if the manifest is valid.
    """
    try:
        ManifestModel.model_validate(obj)
    except ValidationError as exc:
        errors = []
        for e in exc.errors():
            where = ".".join(str(p) for p in e["loc"]) or "manifest"
            errors.append(f"{where}: {e['msg']}")
        return errors
    return []


_FRAME_KEYS = frozenset(FrameModel.model_fields)


class Manifest:
    """``manifest.json`` of one run, rewritten atomically at every change so it is valid JSON at
    every moment.

    Paths given to it (``recipe_path``, frame ``path``, ``final`` and any ``os.PathLike`` inside
    ``extra`` data) are read the way ``open`` reads them (relative to the current folder) and
    stored relative to the manifest's folder, with ``/`` separators, so a run folder can be moved.
    Non-finite numbers (a diverged energy) are stored as ``null``; numpy scalars and arrays become
    JSON numbers and lists.

    Parameters
    ----------
    path : str or os.PathLike
        Where ``manifest.json`` goes; written at once with status ``running``.
    name : str
        Run name.
    recipe_path : str or os.PathLike
    recipe_sha256 : str
        SHA-256 (hex) of the recipe file's bytes.
    seed : int
    parameters : dict
        The fully resolved recipe (every default filled in).
    versions : dict of str to str
        Usually :func:`versions`.
    command : list of str
        The command line, e.g. ``["growcli", "run", "recipes/demo.yaml", "--seed", "3"]``.
    """

    def __init__(self, path, *, name, recipe_path, recipe_sha256, seed, parameters: dict, versions: dict,
                 command: list[str]):  # fmt: skip
        self.path = Path(path)
        self._data: dict[str, Any] = {
            "manifest_version": MANIFEST_VERSION,
            "name": name,
            "status": "running",
            "reason": None,
            "recipe_path": self._rel(recipe_path),
            "recipe_sha256": recipe_sha256,
            "seed": seed,
            "parameters": self._json(parameters),
            "versions": self._json(versions),
            "command": [str(c) for c in command],
            "final": None,
            "frames": [],
            "extra": {},
        }
        self._write()

    # -- reading ---------------------------------------------------------------------------------

    @classmethod
    def load(cls, path) -> Manifest:
        """Open an existing manifest (for ``--resume``); later calls keep appending to it.

        Raises
        ------
        FileNotFoundError
            If there is no file at ``path``.
        ValueError
            If it is not JSON or does not match the schema (all problems listed).
        """
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ValueError(f"{path}: not a JSON manifest: {exc}") from exc
        errors = validate_manifest(data)
        if errors:
            raise ValueError(f"{path}: invalid manifest:\n  " + "\n  ".join(errors))
        self = cls.__new__(cls)
        self.path, self._data = path, data
        return self

    @property
    def status(self) -> str:
        """``running``, ``done``, ``failed`` or ``interrupted``."""
        return self._data["status"]

    @property
    def frames(self) -> list[dict[str, Any]]:
        """The frame entries, in index order (copies)."""
        return json.loads(json.dumps(self._data["frames"]))

    def as_dict(self) -> dict[str, Any]:
        """The whole manifest as JSON data (a copy)."""
        return json.loads(json.dumps(self._data))

    # -- changes ---------------------------------------------------------------------------------

    def add_frame(self, *, index, time, path, vertices, faces, energy, iterations, stop, seconds, **extra):
        """Record a written frame and rewrite the manifest.

        Frames stay sorted by index; a frame whose index is already recorded (a resumed run
        redoing it) replaces the old entry. Keyword arguments beyond the documented ones are stored
        in the frame entry as they are (after JSON conversion). The status becomes ``running``.
        """
        clash = _FRAME_KEYS & extra.keys()
        if clash:  # cannot happen through keywords, but a **dict could carry them twice
            raise ValueError(f"extra frame keys clash with standard ones: {sorted(clash)}")
        entry = {
            "index": int(index),
            "time": self._number(time),
            "path": self._rel(path),
            "vertices": int(vertices),
            "faces": int(faces),
            "energy": self._number(energy),
            "iterations": int(iterations),
            "stop": str(stop),
            "seconds": self._number(seconds),
        }
        entry.update(self._json(extra))
        frames = [f for f in self._data["frames"] if f["index"] != entry["index"]]
        frames.append(entry)
        frames.sort(key=lambda f: f["index"])
        self._data.update(frames=frames, status="running", reason=None, final=None)
        self._write()

    def finish(self, final, *, extra: dict | None = None) -> None:
        """Mark the run ``done`` with its final mesh path; ``extra`` (LOD and preview paths,
        totals, ...) is merged into the manifest's ``extra`` object."""
        self._data["extra"].update(self._json(dict(extra or {})))
        self._data.update(status="done", reason=None, final=self._rel(final))
        self._write()

    def interrupt(self, reason: str) -> None:
        """Mark the run ``interrupted`` (stopped by a signal, resumable): ``reason`` says by what."""
        reason = str(reason).strip()
        if not reason:
            raise ValueError("an interrupted run needs a reason")
        self._data.update(status="interrupted", reason=reason, final=None)
        self._write()

    def resume(self) -> None:
        """Mark a run that ``--resume`` continues ``running`` again."""
        self._data.update(status="running", reason=None, final=None)
        self._write()

    def fail(self, reason: str, *, extra: dict | None = None) -> None:
        """Mark the run ``failed`` with a reason; frames already recorded are kept, and ``extra``
        (what the run learnt before failing, e.g. its derivation) is merged into ``extra``."""
        reason = str(reason).strip()
        if not reason:
            raise ValueError("a failed run needs a reason")
        self._data["extra"].update(self._json(dict(extra or {})))
        self._data.update(status="failed", reason=reason, final=None)
        self._write()

    # -- helpers ---------------------------------------------------------------------------------

    def _write(self) -> None:
        errors = validate_manifest(self._data)
        if errors:  # a bug in the caller: refuse to write a manifest that breaks its own schema
            raise ValueError("manifest would be invalid:\n  " + "\n  ".join(errors))
        atomic_write_json(self.path, self._data)

    def _rel(self, p) -> str:
        base = os.path.abspath(self.path.parent)
        return Path(os.path.relpath(os.path.abspath(p), base)).as_posix()

    @staticmethod
    def _number(x) -> float | None:
        x = float(x)
        return x if math.isfinite(x) else None

    def _json(self, obj):
        """JSON-ready copy of ``obj`` (see the class notes)."""
        if isinstance(obj, Mapping):
            return {str(k): self._json(v) for k, v in obj.items()}
        if isinstance(obj, (list, tuple)):
            return [self._json(v) for v in obj]
        if isinstance(obj, np.ndarray):
            return self._json(obj.tolist())
        if isinstance(obj, os.PathLike):
            return self._rel(obj)
        if isinstance(obj, (bool, np.bool_)):
            return bool(obj)
        if isinstance(obj, (int, np.integer)):
            return int(obj)
        if isinstance(obj, (float, np.floating)):
            return self._number(obj)
        if obj is None or isinstance(obj, str):
            return obj
        raise TypeError(f"cannot store {type(obj).__name__} {obj!r} in the manifest")
