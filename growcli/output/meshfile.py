"""Mesh files: the PLY, OBJ and GLB writers (STL by trimesh), the reader, frame and LOD names.

Every file is written with :func:`growcli.output.atomic.atomic_write`.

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
        provenance as ``#`` comments; the material in ``<stem>.mtl`` beside it (``mtllib``, ``usemtl``).
    ``stl``
        Binary, float32, per-face normals only, no attributes (STL has no place for them).

UV maps that wrap around (cylinder, sphere) jump from ``u ~ 1`` to 0 on a seam and have no ``u`` at
a pole: every writer and every LOD takes its per-corner UVs from :func:`unwrap_seam` (faces across the
seam use ``u + 1``, a pole's corner its face's mean); OBJ and USD index UVs per corner, PLY and GLB
copy the vertices that need a second UV (:func:`split_seam`), and :func:`read_mesh` welds them back.
"""

from __future__ import annotations

import json
import re
import struct
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import atomic_write_bytes
from ..mesh import merge_equal_vertices
from ..parts import PART, face_parts

__all__ = [
    "ATTRIBUTE_FORMATS",
    "CLAY",
    "FORMATS",
    "FileInfo",
    "LOD_NAMINGS",
    "Look",
    "PART_LOOKS",
    "Y_UP_FORMATS",
    "Z_UP_TO_Y_UP",
    "frame_path",
    "glb_json",
    "is_open_sheet",
    "lod_group_path",
    "lod_path",
    "mtl_text",
    "read_mesh",
    "split_seam",
    "unwrap_seam",
    "write_lods",
    "write_mesh",
]

FORMATS = ("ply", "obj", "glb", "stl")
#: Formats that keep per-vertex attributes.
ATTRIBUTE_FORMATS = ("ply", "glb")
#: the preview picture formats (`output.preview.format`, `growcli render --format`; growcli/output/preview.py)
IMAGE_FORMATS = ("png", "exr")

_ATTR_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
# PLY vertex property names trimesh reads as geometry, colour or texture coordinates.
_PLY_RESERVED = frozenset(
    "x y z nx ny nz red green blue alpha s t u v texture_u texture_v".split()
)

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
    node_name : str or None
        The GLB node's and mesh's name (an engine-named LOD's ``<name>_LOD1``); ``None``: the
        provenance's ``name``.
    """

    meters_per_unit: float = 1.0
    provenance: Mapping[str, Any] = field(default_factory=dict)
    node_name: str | None = None  # GLB's node and mesh name; None: provenance ``name``

    def extras(self) -> dict[str, Any]:
        return {**{k: self.provenance[k] for k in sorted(self.provenance)}, "meters_per_unit": self.meters_per_unit}

    def comment_lines(self, up: str = "Z") -> list[str]:
        lines = [f"growcli {k} {v}" for k, v in self.extras().items()]
        return lines + [f"growcli up_axis {up}"]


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


def _wrapped(d: np.ndarray) -> np.ndarray:
    """A step of ``u`` taken the short way round (in ``[-0.5, 0.5]``)."""
    return d - np.round(d)


def _poles(F: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: the vertices around which ``u`` turns once, summed along the edges opposite
    them (0 for any other vertex, on the seam, on a cylinder's rim or a sheet's border): at a pole
    of the map or next to one inside a face."""
    u = uv[:, 0]
    steps = _wrapped(u[F[:, [2, 0, 1]]] - u[F[:, [1, 2, 0]]])
    return np.abs(np.bincount(F.ravel(), weights=steps.ravel(), minlength=len(u))) > 0.5


def _unwrapped(u: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Corner ``u`` ``(m, 3)`` within half a turn of each face's first corner with a longitude
    (``known``), the others at the mean of those, the face moved up a turn if a corner is below 0."""
    ref = u[np.arange(len(u)), np.argmax(known, axis=1)]
    u = ref[:, None] + _wrapped(u - ref[:, None])
    count = known.sum(axis=1, keepdims=True)
    mean = np.where(known, u, 0.0).sum(axis=1, keepdims=True) / np.maximum(count, 1)
    u = np.where(known, u, mean)
    return u + (u.min(axis=1, keepdims=True) < 0)


def unwrap_seam(F: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-corner UVs for a wrapped map, right on faces across the ``u = 0 / 1`` seam and at poles.

    A per-vertex map that goes round a cylinder or a sphere jumps from ``u ~ 1`` back to 0; a face
    with corners on both sides would interpolate ``u`` the long way round, across the whole texture.
    Each face's corners are instead taken within half a turn of its first corner, then moved up by
    one turn if one is below 0 (the same texel under glTF's default ``REPEAT`` wrapping).

    A pole of the map (a sphere's, a grown tip) has no ``u`` of its own: a vertex around which ``u``
    turns once (:func:`_poles`) is one, and so is a corner on the map's top or bottom edge (``v = 0``
    or 1) of a face that still spans more than half a turn (the one face of a tip, seen alone). A
    pole's corner takes the mean of its face's other corners, so the face spans its own share of
    the turn; a face of poles only, or around which ``u`` turns with no pole corner, has the pole
    inside it, and all its corners take one ``u`` (no ``u`` fits it; a span of the whole texture
    would streak). Every writer goes through this (PLY and GLB copy the vertices, OBJ and USD index
    UVs per corner), and so does every LOD; a map without seam or pole comes back unchanged.

    Parameters
    ----------
    F : (m, 3) int64
    uv : (n, 2) float64

    Returns
    -------
    src : (k,) int64
        The vertices that get a copy; copy ``j`` is vertex ``n + j``.
    F_uv : (m, 3) int64
        ``F`` with the corners that need another UV pointing at the copies.
    uv_all : (n + k, 2) float64
        ``uv`` followed by the copies' UVs; a vertex none of whose corners keeps its own ``u`` (a
        pole) takes its first new one, so that every vertex stays in use.
    """
    F = np.asarray(F, dtype=np.int64)
    uv = np.asarray(uv, dtype=np.float64)
    u0 = uv[F, 0]
    edge = (uv[F, 1] <= 0.0) | (uv[F, 1] >= 1.0)
    pole = _poles(F, uv)[F]
    u = _unwrapped(u0, ~pole | (pole.all(axis=1, keepdims=True) & (np.arange(3) == 0)))
    turns = np.round(_wrapped(u0[:, [1, 2, 0]] - u0).sum(axis=1))
    wide = ((turns != 0) & ~pole.any(axis=1)) | (np.ptp(u, axis=1) > 0.5)
    if wide.any():  # a pole the topology does not show (a face alone), or one inside the face
        pole = edge[wide]
        inside = ~pole.any(axis=1) | pole.all(axis=1)  # all corners take the first one's u
        u[wide] = _unwrapped(u0[wide], np.where(inside[:, None], np.arange(3) == 0, ~pole))
    changed = u != u0
    keys, inverse = np.unique(np.stack([F[changed].astype(np.float64), u[changed]], axis=1), axis=0,
                              return_inverse=True)
    inverse = inverse.reshape(-1)
    vertex = keys[:, 0].astype(np.int64)
    # a vertex none of whose corners keeps its u (a pole) takes its first new u itself: no vertex
    # is left unused (trimesh drops those, validators warn)
    kept = np.zeros(len(uv), dtype=bool)
    kept[F[~changed]] = True
    first = np.ones(len(keys), dtype=bool)
    first[1:] = vertex[1:] != vertex[:-1]
    takes = first & ~kept[vertex]
    uv_all = uv.copy()
    uv_all[vertex[takes], 0] = keys[takes, 1]
    slot = np.where(takes, vertex, len(uv) + np.cumsum(~takes) - 1)
    F_uv = F.copy()
    F_uv[changed] = slot[inverse]
    src = vertex[~takes]
    return src, F_uv, np.concatenate([uv_all, np.stack([keys[~takes, 1], uv[src, 1]], axis=1)])


def split_seam(V, F, attributes: Mapping[str, np.ndarray], uv, N=None):
    """A mesh whose vertices each have one UV (PLY and GLB): :func:`unwrap_seam`'s copies appended
    to ``V``, ``attributes`` and the normals ``N`` (when given).

    Returns
    -------
    V : (n + k, 3), F : (m, 3), attributes : dict of (n + k,), uv : (n + k, 2), N : (n + k, 3) or None
    """
    src, F, uv = unwrap_seam(F, uv)
    V = np.concatenate([V, V[src]])
    attributes = {k: np.concatenate([x, x[src]]) for k, x in attributes.items()}
    return V, F, attributes, uv, None if N is None else np.concatenate([N, N[src]])


def _ply_bytes(V, F, attributes, uv, info: FileInfo) -> bytes:
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if uv is not None:  # PLY UVs are per vertex: faces across the seam use copies
        V, F, attributes, uv, _ = split_seam(V, F, attributes, uv)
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


def _obj_bytes(V, F, uv, info: FileInfo, mtl: str) -> bytes:
    lines = [f"# {line}" for line in info.comment_lines(up="Y")]
    lines += [f"mtllib {mtl}", f"usemtl {CLAY.name}"]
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
@dataclass(frozen=True)
class Look:
    """The one material description every format gets: GLB ``pbrMetallicRoughness``, OBJ a ``.mtl``
    beside the file (:func:`mtl_text`), USD a bound ``UsdPreviewSurface`` (:mod:`growcli.output.usd`).

    Attributes
    ----------
    name : str
    base_color : tuple of 3 float
        Linear RGB.
    metallic, roughness : float
        In ``[0, 1]``, as glTF and UsdPreviewSurface mean them.
    """

    name: str
    base_color: tuple[float, float, float]
    metallic: float
    roughness: float


#: The clay of the previews.
CLAY = Look(name="growcli_clay", base_color=(0.604, 0.404, 0.300), metallic=0.0, roughness=0.8)
#: The material of each part (:data:`growcli.parts.PARTS`, indexed by part code): clay stems, green
#: leaves, pink petals.
PART_LOOKS = (CLAY, Look(name="growcli_leaf", base_color=(0.165, 0.36, 0.08), metallic=0.0, roughness=0.6),
              Look(name="growcli_petal", base_color=(0.85, 0.36, 0.55), metallic=0.0, roughness=0.5))


def mtl_text(look: Look = CLAY) -> str:
    """The ``.mtl`` of an OBJ: diffuse ``Kd``, the PBR extension's ``Pr`` / ``Pm``, and an ``Ns``
    that gives the same roughness to readers without it (Blender's ``roughness = 1 - sqrt(Ns /
    1000)``); Blender reads the colour and roughness back (tests/test_pipeline.py)."""
    r, g, b = look.base_color
    ns = 1000.0 * (1.0 - look.roughness) ** 2
    return (f"# growcli material (GLB and USD carry the same)\nnewmtl {look.name}\nKa 0 0 0\n"
            f"Kd {r:.6g} {g:.6g} {b:.6g}\nKs 0.5 0.5 0.5\nNs {ns:.6g}\nd 1\nillum 2\n"
            f"Pr {look.roughness:.6g}\nPm {look.metallic:.6g}\n")


def _glb_bytes(parts, info: FileInfo, group: str | None = None) -> bytes:
    """Binary glTF 2.0: one node and mesh per part ``(name, V, F, attributes, uv)``, one material,
    one buffer; Y up, metres (see module notes). With ``group``, the part nodes are the children of
    a node of that name (a LOD group: ``NAME_LOD0``, ``NAME_LOD1``, ...)."""
    from ..mesh import vertex_normals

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

    meshes, open_sheet, used = [], False, 1
    for name, V, F, attributes, uv in parts:
        N = vertex_normals(V, F)  # of the connected surface, before any seam copy: smooth across the seam
        open_sheet |= is_open_sheet(F)  # seen from both sides
        if uv is not None:  # glTF attributes are per vertex: faces across the seam use copies
            V, F, attributes, uv, N = split_seam(V, F, attributes, uv, N)
        P = (V @ Z_UP_TO_Y_UP.T * info.meters_per_unit).astype(np.float32)
        N = (N @ Z_UP_TO_Y_UP.T).astype(np.float32)
        norm = np.linalg.norm(N, axis=1, keepdims=True)
        # glTF requires unit normals: a vertex without area (none in a valid mesh) gets +Y
        N = np.where(norm > 0.5, N / np.where(norm > 0, norm, 1), np.float32([0, 1, 0])).astype(np.float32)
        attrs = {"POSITION": add(P, "VEC3", _GL_FLOAT, _GL_ARRAY_BUFFER, bounds=True),
                 "NORMAL": add(N, "VEC3", _GL_FLOAT, _GL_ARRAY_BUFFER)}
        if uv is not None:  # glTF puts the texture origin at the top left: t = 1 - v
            st = np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=1).astype(np.float32)
            attrs["TEXCOORD_0"] = add(st, "VEC2", _GL_FLOAT, _GL_ARRAY_BUFFER)
        for aname, values in attributes.items():
            attrs[f"_{aname}"] = add(values, "SCALAR", _GL_FLOAT, _GL_ARRAY_BUFFER)
        if PART in attributes:  # one primitive per part, on the shared vertices, with that part's material
            code = face_parts(attributes[PART], F)
            groups = [(int(c), F[code == c]) for c in np.unique(code)]
        else:
            groups = [(0, F)]
        prims = []
        for c, Fp in groups:
            indices = add(Fp.astype(np.uint32).ravel(), "SCALAR", _GL_UNSIGNED_INT, _GL_ELEMENT_ARRAY_BUFFER)
            prims.append({"attributes": attrs, "indices": indices, "material": c, "mode": 4})
            used = max(used, c + 1)
        meshes.append({"name": name, "primitives": prims})
    from .. import __version__

    nodes = [{"mesh": i, "name": m["name"]} for i, m in enumerate(meshes)]
    if group is not None:
        nodes = [{"name": group, "children": list(range(1, len(nodes) + 1))}, *nodes]
    doc = {
        "asset": {"version": "2.0", "generator": f"growcli {__version__}", "extras": {"growcli": info.extras()}},
        "scene": 0,
        "scenes": [{"nodes": [0] if group is not None else list(range(len(nodes)))}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": [{"name": look.name, "doubleSided": open_sheet,
                       "pbrMetallicRoughness": {"baseColorFactor": [*look.base_color, 1.0],
                                                "metallicFactor": look.metallic,
                                                "roughnessFactor": look.roughness}}
                      for look in PART_LOOKS[:used]],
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


def _export_mesh(fmt: str, V, F, attributes: dict[str, np.ndarray], uv, info: FileInfo, mtl: str = "") -> bytes:
    """File bytes of a mesh in ``fmt`` (arguments already checked; ``mtl`` the OBJ's ``.mtl`` name)."""
    if fmt == "ply":
        return _ply_bytes(V, F, attributes, uv, info)
    if fmt == "glb":
        return _glb_bytes([(info.node_name or str(info.provenance.get("name", "mesh")), V, F, attributes, uv)], info)
    if fmt == "obj":
        return _obj_bytes(V, F, uv, info, mtl)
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

    An OBJ comes with its material, ``<stem>.mtl`` beside it (:func:`mtl_text`), named by its
    ``mtllib`` and ``usemtl`` lines; GLB carries the same :data:`CLAY` in its ``materials``.

    Raises
    ------
    ValueError
        Unknown suffix, malformed arrays, non-finite values or bad attribute names.
    """
    path = Path(path)
    fmt = _mesh_format(path)
    V, F = _checked_mesh(V, F)
    attrs = _checked_attributes(attributes, len(V))
    mtl = path.with_suffix(".mtl")
    if fmt == "obj":  # first, so that no OBJ names a material file that is not there
        atomic_write_bytes(mtl, mtl_text().encode("ascii"))
    atomic_write_bytes(path, _export_mesh(fmt, V, F, attrs, _checked_uv(uv, len(V)), info or FileInfo(), mtl.name))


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
    from ..primitives import read_trimesh

    path = Path(path)
    mesh = read_trimesh(path)
    V = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    F = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    fmt = path.suffix.lower().lstrip(".")
    keep = None
    # STL repeats each corner per face, PLY, GLB and OBJ copy the vertices on a UV seam: share equal positions
    if fmt in ("stl", "ply", "glb", "obj"):
        keep, new = merge_equal_vertices(V)
        V, F = V[keep], new[F]
    if fmt in Y_UP_FORMATS or fmt == "gltf":
        V = V @ Z_UP_TO_Y_UP  # the inverse (transpose) of the rotation, applied to row vectors
    if fmt == "glb":
        extras = glb_json(path).get("asset", {}).get("extras", {}).get("growcli", {})
        V = V / float(extras.get("meters_per_unit", FileInfo.meters_per_unit))
    attributes: dict[str, np.ndarray] = {}
    n_file = len(mesh.vertices)
    raw = mesh.metadata.get("_ply_raw")
    if raw is not None and "vertex" in raw:  # PLY: extra vertex properties
        data = raw["vertex"]["data"]
        for name in data.dtype.names or ():
            column = data[name]
            if name not in _PLY_RESERVED and column.shape == (n_file,):
                attributes[name] = (column if keep is None else column[keep]).astype(np.float64)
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


#: LOD file names (``output.lod_names``): ``engine`` ``<name>_LOD1.glb`` ... (the suffixes game
#: engines name LOD levels with; the final ``<name>.glb`` is LOD 0, and ``<name>.lodgroup.glb`` holds
#: every level as the sibling nodes Unity imports as a LOD Group), ``percent`` ``<name>.lod25pct.glb``
#: (no sequence tool reads it as a frame).
LOD_NAMINGS = ("engine", "percent")


def lod_path(out_dir, name: str, ratio: float, fmt: str = "ply", *, level: int | None = None,
             naming: str = "percent") -> Path:
    """Path of the LOD keeping ``ratio`` of the faces.

    ``percent``: ``out_dir/<name>.lod25pct.ply`` for 0.25; the share is written in percent (up to 6
    significant digits) followed by letters, so that no sequence tool (fileseq, Houdini, Blender)
    reads a LOD as a frame of the ``<name>`` sequence. ``engine``: ``out_dir/<name>_LOD<level>.ply``
    (``level`` 1 for the finest LOD), game engines' naming of LOD levels; fileseq and Houdini do
    read those as a numbered sequence ``<name>_LOD#``.
    """
    if fmt not in FORMATS:
        raise ValueError(f"unknown mesh format {fmt!r} (expected one of {', '.join(FORMATS)})")
    if naming == "engine":
        if level is None or level < 1:
            raise ValueError(f"an engine LOD name needs a level >= 1, got {level!r}")
        return Path(out_dir) / f"{name}_LOD{level}.{fmt}"
    if naming != "percent":
        raise ValueError(f"unknown LOD naming {naming!r} (expected one of {', '.join(LOD_NAMINGS)})")
    return Path(out_dir) / f"{name}.lod{float(ratio) * 100:.6g}pct.{fmt}"


def _carried_u(F: np.ndarray, uv: np.ndarray, owner: np.ndarray, n_lod: int) -> np.ndarray:
    """``u`` of each LOD vertex ``(n_lod,)``: the mean over the vertices merged into it (``owner``
    ``(n,)``), each taken within half a turn of the group's first vertex with a longitude (a mean
    across the seam of 0.98 and 0.01 is 0.995, not 0.5), the poles (:func:`_poles`) left out
    unless the group has nothing else; back in ``[0, 1]``."""
    n = len(uv)
    pole = _poles(F, uv)  # a pole's u means nothing (unwrap_seam)
    first = np.full(n_lod, 2 * n, dtype=np.int64)
    np.minimum.at(first, owner, np.arange(n) + n * pole)  # a vertex with a longitude first
    ref = uv[first % n, 0]
    w = np.where(first[owner] < n, ~pole, True).astype(np.float64)
    du = uv[:, 0] - ref[owner]
    du -= np.round(du)
    u = ref + np.bincount(owner, w * du, minlength=n_lod) / np.maximum(np.bincount(owner, w, minlength=n_lod), 1e-300)
    return np.where((u < 0) | (u > 1), u - np.floor(u), u)


def lod_group_path(out_dir, name: str) -> Path:
    """Path of the GLB holding every level (:func:`write_lods` with ``engine`` names):
    ``out_dir/<name>.lodgroup.glb``."""
    return Path(out_dir) / f"{name}.lodgroup.glb"


MIN_LOD_FACES = 4  # a LOD smaller than a tetrahedron is no mesh


def lod_problem(ratio: float, faces: int) -> str:
    """Why keeping ``ratio`` of ``faces`` triangles gives no mesh ('' when it gives one)."""
    keep = round(float(ratio) * faces)
    if keep >= MIN_LOD_FACES:
        return ""
    return (f"{ratio:g} of {faces:,} triangles keeps {keep}, fewer than the {MIN_LOD_FACES} a mesh needs "
            f"(expected a share of at least {MIN_LOD_FACES / max(faces, 1):.3g})")


def write_lods(out_dir, name: str, V, F, ratios, formats, attributes: Mapping[str, np.ndarray] | None = None,
               *, uv=None, info: FileInfo | None = None, naming: str = "percent") -> list[Path]:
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
        (the decimation's vertex map), ``u`` taken across the seam the short way and without the
        poles (:func:`_carried_u`); written as :func:`write_mesh` writes them (:func:`unwrap_seam`).
    info : FileInfo, optional
    naming : str
        ``percent`` or ``engine`` (:func:`lod_path`; the levels rank the ratios, largest first). An
        engine-named GLB's node and mesh are named after the file (``<name>_LOD1``), and with GLB
        among the formats every level also goes into one file, :func:`lod_group_path`: a node
        ``<name>`` whose children ``<name>_LOD0`` (the full mesh), ``<name>_LOD1``, ... are the
        levels, the layout Unity turns into a LOD Group on import (sibling meshes named
        ``_LOD0 .. _LODn``).

    Returns
    -------
    list of Path
        The files written, ratio by ratio, formats in the given order (then the group GLB).
    """
    import fast_simplification  # heavy import, only needed here

    V, F = _checked_mesh(V, F)
    attrs = _checked_attributes(attributes, len(V))
    uv = _checked_uv(uv, len(V))
    formats = list(formats)
    for fmt in formats:
        if fmt not in FORMATS:
            raise ValueError(f"unknown mesh format {fmt!r} (expected one of {', '.join(FORMATS)})")
    ratios = [float(r) for r in ratios]
    levels = {r: 1 + sorted(ratios, reverse=True).index(r) for r in ratios}
    names = [lod_path(out_dir, name, r, level=levels[r], naming=naming).name for r in ratios]
    if len(set(names)) != len(names):
        raise ValueError(f"LOD ratios {list(ratios)} give the same file name twice")
    written: list[Path] = []
    group: list[tuple] = []  # (level, node name, V, F, attributes, uv) of each LOD, for the group GLB
    for ratio in ratios:
        if not 0.0 < ratio < 1.0:
            raise ValueError(f"LOD ratio must be in (0, 1), got {ratio!r}")
        problem = lod_problem(ratio, len(F))
        if problem:
            raise ValueError(problem)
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
        lod_uv = None if uv is None else np.stack([_carried_u(F, uv, owner, len(Vs)), carried(uv[:, 1])[:, 0]],
                                                    axis=1)
        lod_info = info or FileInfo()
        if naming == "engine":
            lod_info = replace(lod_info, node_name=f"{name}_LOD{levels[ratio]}")
        Vs, Fs = np.asarray(Vs, dtype=np.float64), np.asarray(Fs, dtype=np.int64)
        group.append((levels[ratio], f"{name}_LOD{levels[ratio]}", Vs, Fs, lod_attrs, lod_uv))
        for fmt in formats:
            path = lod_path(out_dir, name, ratio, fmt, level=levels[ratio], naming=naming)
            write_mesh(path, Vs, Fs, lod_attrs, uv=lod_uv, info=lod_info)
            written.append(path)
    if naming == "engine" and "glb" in formats and ratios:  # every level in one file: a LOD group
        path = lod_group_path(out_dir, name)
        parts = [(f"{name}_LOD0", V, F, attrs, uv)] + [g[1:] for g in sorted(group, key=lambda g: g[0])]
        atomic_write_bytes(path, _glb_bytes(parts, info or FileInfo(), group=name))
        written.append(path)
    return written
