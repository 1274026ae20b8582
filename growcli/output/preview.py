"""Headless preview pictures of meshes: a small software rasteriser and the ``render`` command.

Picture
    A fixed camera frames the mesh's bounding box: it looks at the box centre from the
    ``(+x, -y, +z)`` side (azimuth -45 degrees, elevation 30 degrees, ``+z`` up on screen), with a
    30 degree field of view, far enough that the bounding sphere (centred on the box centre, through
    the farthest vertex) fits with a 12% margin. So every mesh is in frame whatever its size, and
    shapes of the same size are framed alike.
    Surfaces are shaded smoothly (vertex normals interpolated with perspective-correct
    barycentrics) and two-sided: the side a face's normal points to is clay-coloured, the other side
    blue-grey, so the inside of an open shape reads as such. Faces marked as ``sheets`` (leaf
    blades: thin sheets with two outer sides) are clay-coloured on both sides, each side lit with
    its own normal. Light: a key light from the upper left,
    a weak fill from the lower right, a headlight, a little ambient and a rim term that outlines the
    silhouette, all fixed to the camera. With a per-vertex ``attribute``, both sides take the
    colour of the attribute through the viridis colour map instead (min to max of its values; the
    back side darker).
    Each pixel is the mean of ``supersample**2`` samples (anti-aliasing). The background is a flat
    neutral grey, and the picture is opaque (alpha 1 everywhere), so it looks the same in every
    viewer.
Files
    PNG: 8-bit, sRGB-encoded. EXR: half-float, linear, zip-compressed. Both written atomically, with
    nothing time-dependent in them (OpenImageIO's EXR ``DateTime`` is suppressed), so the same mesh
    gives the same bytes.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from numba import njit

from .atomic import atomic_write
from .meshfile import IMAGE_FORMATS, read_mesh
from .state import Manifest
from ..fields import LEAF
from ..mesh import MeshError, face_normals, vertex_normals

__all__ = ["BACKGROUND", "IMAGE_FORMATS", "VIEWS", "parse_views", "render", "render_command", "write_image"]

#: Linear RGB of the background (about 46% grey once sRGB-encoded).
BACKGROUND = np.array([0.18, 0.18, 0.18], dtype=np.float32)

MIN_SIZE, MAX_SIZE = 16, 8192
_FOV = math.radians(30.0)
_MARGIN = 1.12
_BAND_SAMPLES = 4 * 1024 * 1024
_AZIMUTH, _ELEVATION = math.radians(-45.0), math.radians(30.0)
_FRONT = np.array([0.62, 0.40, 0.27])  # linear albedo, clay
_BACK = np.array([0.26, 0.33, 0.45])  # linear albedo, blue-grey
_BACK_DIM = 0.65  # back side brightness relative to the front when coloured by an attribute
# viridis, sampled at 9 evenly spaced points (sRGB, 0..255)
_VIRIDIS = np.array(
    [[68, 1, 84], [72, 40, 120], [59, 82, 139], [44, 114, 142], [33, 145, 140],
     [40, 174, 128], [94, 201, 98], [173, 220, 48], [253, 231, 37]],
    dtype=np.float64,
) / 255.0  # fmt: skip


# --------------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------------


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] to linear light (IEC 61966-2-1)."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    """Linear light to sRGB-encoded values, clipped to [0, 1] (IEC 61966-2-1)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1.0 / 2.4) - 0.055)


def _colormap(t: np.ndarray) -> np.ndarray:
    """``(k,) in [0, 1]`` to ``(k, 3)`` linear RGB through viridis (interpolated in sRGB)."""
    x = np.clip(t, 0.0, 1.0) * (len(_VIRIDIS) - 1)
    i = np.minimum(x.astype(np.int64), len(_VIRIDIS) - 2)
    w = (x - i)[:, None]
    return srgb_to_linear((1.0 - w) * _VIRIDIS[i] + w * _VIRIDIS[i + 1])


# The map as a dense linear table: interpolating it linearly stays within 0.001 of the sRGB-space map.
_VIRIDIS_LINEAR = _colormap(np.linspace(0.0, 1.0, 65))


def _camera(V: np.ndarray, azimuth: float = _AZIMUTH, elevation: float = _ELEVATION) -> tuple[np.ndarray, np.ndarray]:
    """Eye position ``(3,)`` and world-to-camera rotation ``(3, 3)`` (rows: right, up, forward) for
    an eye in the direction ``(azimuth, elevation)`` (radians) from the box centre."""
    lo, hi = V.min(axis=0), V.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = float(np.sqrt(((V - centre) ** 2).sum(axis=1).max()))
    if not radius > 0.0:  # every vertex at one point: any scale frames it
        radius = 1.0
    to_eye = np.array([
        math.cos(elevation) * math.cos(azimuth),
        math.cos(elevation) * math.sin(azimuth),
        math.sin(elevation),
    ])  # fmt: skip
    eye = centre + to_eye * (_MARGIN * radius / math.sin(0.5 * _FOV))
    forward = -to_eye
    right = np.cross(forward, [0.0, 0.0, 1.0])
    norm = float(np.linalg.norm(right))
    # looking straight down (the top view) forward x z vanishes: its limit, so +y is up on screen
    right = right / norm if norm > 1e-9 else np.array([-math.sin(azimuth), math.cos(azimuth), 0.0])
    up = np.cross(right, forward)
    return eye, np.stack([right, up, forward])


@njit(cache=True, nogil=True)
def _rasterize(X, Y, IZ, F, width, row0, height):  # pragma: no cover
    """Z-buffered triangle rasterisation of sample rows ``row0 .. row0+height-1``, at sample centres.

    ``X, Y`` are screen positions in samples (``Y`` down), ``IZ`` the inverse view depth (larger is
    nearer) of each vertex. Returns per sample the face index (``-1`` for none) and the
    perspective-correct barycentric weights of corners 1 and 2. Ties keep the earlier face, so the
    result depends on nothing but the inputs.
    """
    depth = np.zeros((height, width), dtype=np.float64)
    face = np.full((height, width), -1, dtype=np.int32)
    bary = np.zeros((height, width, 2), dtype=np.float32)
    for f in range(F.shape[0]):
        a, b, c = F[f, 0], F[f, 1], F[f, 2]
        x0, y0, x1, y1, x2, y2 = X[a], Y[a], X[b], Y[b], X[c], Y[c]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        if abs(area) < 1e-12:
            continue  # degenerate on screen: seen edge-on, covers no sample
        inv = 1.0 / area
        xmin = max(int(math.floor(min(x0, x1, x2) - 0.5)), 0)
        xmax = min(int(math.ceil(max(x0, x1, x2) - 0.5)), width - 1)
        ymin = max(int(math.floor(min(y0, y1, y2) - 0.5)), row0)
        ymax = min(int(math.ceil(max(y0, y1, y2) - 0.5)), row0 + height - 1)
        iz0, iz1, iz2 = IZ[a], IZ[b], IZ[c]
        for py in range(ymin, ymax + 1):
            sy = py + 0.5
            ry = py - row0
            for px in range(xmin, xmax + 1):
                sx = px + 0.5
                l0 = ((x1 - sx) * (y2 - sy) - (x2 - sx) * (y1 - sy)) * inv
                l1 = ((x2 - sx) * (y0 - sy) - (x0 - sx) * (y2 - sy)) * inv
                l2 = 1.0 - l0 - l1
                if l0 < 0.0 or l1 < 0.0 or l2 < 0.0:
                    continue
                iz = l0 * iz0 + l1 * iz1 + l2 * iz2
                if iz <= depth[ry, px]:
                    continue
                depth[ry, px] = iz
                face[ry, px] = f
                bary[ry, px, 0] = l1 * iz1 / iz
                bary[ry, px, 1] = l2 * iz2 / iz
    return face, bary


# Light weights: ambient, key, fill, headlight (n . view) and rim ((1 - n . view)^3, untinted).
_AMBIENT, _KEY, _FILL, _HEAD, _RIM = 0.04, 0.85, 0.18, 0.10, 0.12


@njit(cache=True, nogil=True)
def _shade(face, bary, F, V, VN, FN, t, sheet, eye, lights, front_albedo, back_albedo, cmap, background, ss):  # pragma: no cover
    """Shade every sample of a band and average ``ss x ss`` blocks into pixels: ``(h, w, 3) float64``.

    ``t`` holds each vertex's colour-map coordinate in [0, 1], or -1 for the fixed front/back
    albedos. Faces seen from behind show their back side, normal turned to the viewer; on a
    ``sheet`` face the back side has the front's albedo.
    """
    out = np.zeros((face.shape[0] // ss, face.shape[1] // ss, 3))
    w = 1.0 / (ss * ss)
    nc = cmap.shape[0]
    for py in range(face.shape[0]):
        for px in range(face.shape[1]):
            f = face[py, px]
            oy, ox = py // ss, px // ss
            if f < 0:
                for k in range(3):
                    out[oy, ox, k] += w * background[k]
                continue
            a, b, c = F[f, 0], F[f, 1], F[f, 2]
            b1 = np.float64(bary[py, px, 0])
            b2 = np.float64(bary[py, px, 1])
            b0 = 1.0 - b1 - b2
            vx = eye[0] - (b0 * V[a, 0] + b1 * V[b, 0] + b2 * V[c, 0])
            vy = eye[1] - (b0 * V[a, 1] + b1 * V[b, 1] + b2 * V[c, 1])
            vz = eye[2] - (b0 * V[a, 2] + b1 * V[b, 2] + b2 * V[c, 2])
            vl = math.sqrt(vx * vx + vy * vy + vz * vz)
            vx, vy, vz = vx / vl, vy / vl, vz / vl
            front = FN[f, 0] * vx + FN[f, 1] * vy + FN[f, 2] * vz >= 0.0
            nx = b0 * VN[a, 0] + b1 * VN[b, 0] + b2 * VN[c, 0]
            ny = b0 * VN[a, 1] + b1 * VN[b, 1] + b2 * VN[c, 1]
            nz = b0 * VN[a, 2] + b1 * VN[b, 2] + b2 * VN[c, 2]
            nl = math.sqrt(nx * nx + ny * ny + nz * nz)
            if nl > 0.0:
                nx, ny, nz = nx / nl, ny / nl, nz / nl
            if not front:
                nx, ny, nz = -nx, -ny, -nz
            ndv = min(max(nx * vx + ny * vy + nz * vz, 0.0), 1.0)
            key = max(nx * lights[0, 0] + ny * lights[0, 1] + nz * lights[0, 2], 0.0)
            fill = max(nx * lights[1, 0] + ny * lights[1, 1] + nz * lights[1, 2], 0.0)
            light = _AMBIENT + _KEY * key + _FILL * fill + _HEAD * ndv
            rim = _RIM * (1.0 - ndv) ** 3
            if t[a] < 0.0:
                for k in range(3):
                    albedo = front_albedo[k] if front or sheet[f] else back_albedo[k]
                    out[oy, ox, k] += w * (albedo * light + rim)
            else:
                x = min(max(b0 * t[a] + b1 * t[b] + b2 * t[c], 0.0), 1.0) * (nc - 1)
                i = min(int(x), nc - 2)
                u = x - i
                dim = 1.0 if front or sheet[f] else _BACK_DIM
                for k in range(3):
                    albedo = dim * ((1.0 - u) * cmap[i, k] + u * cmap[i + 1, k])
                    out[oy, ox, k] += w * (albedo * light + rim)
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0.0, n, 1.0)


def render(V, F, *, size: int = 512, attribute=None, supersample: int = 3, sheets=None,
           view: tuple[float, float] | None = None) -> np.ndarray:
    """Shaded preview picture of a triangle mesh (see the module notes for camera and light).

    Parameters
    ----------
    V : (n, 3) float
        Finite vertex positions.
    F : (m, 3) int
        Faces, ``m >= 1``.
    size : int
        Width and height in pixels, 16 to 8192.
    attribute : (n,) float, optional
        Per-vertex scalar shown through the viridis colour map, from its minimum to its maximum.
    supersample : int
        Samples per pixel along each axis, 1 to 4.
    sheets : (m,) bool, optional
        Faces with two outer sides (leaf blades): their back side is coloured like the front.
    view : (azimuth, elevation) in degrees, optional
        Where the eye is seen from the box centre (:data:`VIEWS`); default the three-quarter view
        ``(-45, 30)``. The lights stay fixed to the camera.

    Returns
    -------
    (size, size, 4) float32
        Linear RGBA, row 0 at the top; opaque (alpha 1).
    """
    V = np.asarray(V)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3 or not np.issubdtype(V.dtype, np.number):
        raise ValueError(f"V must be an (n, 3) float array, got shape {V.shape}")
    if F.ndim != 2 or F.shape[1] != 3 or not np.issubdtype(F.dtype, np.integer) or len(F) == 0:
        raise ValueError(f"F must be a non-empty (m, 3) integer array, got shape {F.shape}")
    V = V.astype(np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    if F.min() < 0 or F.max() >= len(V):
        raise ValueError(f"F refers to vertices outside 0..{len(V) - 1}")
    if not np.isfinite(V).all():
        raise ValueError("V holds NaN or infinite coordinates")
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or not MIN_SIZE <= size <= MAX_SIZE:
        raise ValueError(f"size must be an integer from {MIN_SIZE} to {MAX_SIZE}, got {size!r}")
    if isinstance(supersample, bool) or supersample not in (1, 2, 3, 4):
        raise ValueError(f"supersample must be 1, 2, 3 or 4, got {supersample!r}")
    if attribute is not None:
        attribute = np.asarray(attribute, dtype=np.float64)
        if attribute.shape != (len(V),) or not np.isfinite(attribute).all():
            raise ValueError(f"attribute must be ({len(V)},) finite numbers, got shape {attribute.shape}")
    if sheets is None:
        sheets = np.zeros(len(F), dtype=np.bool_)
    sheets = np.asarray(sheets)
    if sheets.shape != (len(F),) or sheets.dtype != np.bool_:
        raise ValueError(f"sheets must be ({len(F)},) booleans, got {sheets.dtype} of shape {sheets.shape}")
    size, ss = int(size), int(supersample)
    res = size * ss

    # Project. The camera is outside the bounding sphere, so every vertex is in front of it.
    eye, R = _camera(V) if view is None else _camera(V, math.radians(view[0]), math.radians(view[1]))
    C = (V - eye) @ R.T  # camera coordinates: right, up, forward (depth)
    IZ = 1.0 / C[:, 2]
    scale = 0.5 * res / math.tan(0.5 * _FOV)
    X = 0.5 * res + scale * C[:, 0] * IZ
    Y = 0.5 * res - scale * C[:, 1] * IZ
    # Per-vertex albedo: the colour map of the attribute, or a flag for the fixed front/back colours.
    if attribute is None:
        t = np.full(len(V), -1.0)
    else:
        lo, hi = attribute.min(), attribute.max()
        t = (attribute - lo) / (hi - lo) if hi > lo else np.full(len(V), 0.5)
    right, up, forward = R
    lights = np.stack([
        _unit(-0.6 * right + 0.65 * up - 0.45 * forward),  # key: upper left, in front
        _unit(0.75 * right - 0.25 * up - 0.3 * forward),  # fill: right, a little below
    ])  # fmt: skip
    VN, FN, bg = vertex_normals(V, F), face_normals(V, F), BACKGROUND.astype(np.float64)
    out = np.ones((size, size, 4), dtype=np.float32)
    # Bands of rows bound the sample buffers' memory (about 100 MB), whatever the picture size.
    band = max(1, _BAND_SAMPLES // (res * ss))
    for top in range(0, size, band):
        rows = min(band, size - top)
        face, bary = _rasterize(X, Y, IZ, F, res, top * ss, rows * ss)
        out[top : top + rows, :, :3] = _shade(
            face, bary, F, V, VN, FN, t, sheets, eye, lights, _FRONT, _BACK, _VIRIDIS_LINEAR, bg, ss
        )
    return out


# --------------------------------------------------------------------------------------------------
# Image files
# --------------------------------------------------------------------------------------------------


def write_image(path, rgba) -> None:
    """Write a linear RGB(A) picture with OpenImageIO, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        ``.png``: 8-bit, sRGB-encoded colour (alpha stays linear). ``.exr``: half-float, linear,
        zip compression.
    rgba : (h, w, 3) or (h, w, 4) float
        Linear values; PNG clips them to [0, 1].
    """
    import OpenImageIO as oiio  # heavy import, only needed here

    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in IMAGE_FORMATS:
        raise ValueError(f"{path}: unknown image format {path.suffix!r} (expected .png or .exr)")
    rgba = np.asarray(rgba, dtype=np.float32)
    if rgba.ndim != 3 or rgba.shape[2] not in (3, 4) or 0 in rgba.shape:
        raise ValueError(f"expected an (h, w, 3) or (h, w, 4) picture, got shape {rgba.shape}")
    if not np.isfinite(rgba).all():
        raise ValueError("the picture holds NaN or infinite values")
    h, w, c = rgba.shape
    if fmt == "png":
        pixels = np.empty((h, w, c), dtype=np.uint8)
        pixels[..., :3] = np.rint(linear_to_srgb(rgba[..., :3]) * 255.0)
        if c == 4:
            pixels[..., 3] = np.rint(np.clip(rgba[..., 3], 0.0, 1.0) * 255.0)
        spec = oiio.ImageSpec(w, h, c, oiio.UINT8)
        spec.attribute("oiio:ColorSpace", "sRGB")
    else:
        pixels = np.ascontiguousarray(rgba)
        spec = oiio.ImageSpec(w, h, c, oiio.HALF)
        spec.attribute("compression", "zip")
        spec.attribute("DateTime", "")  # an empty DateTime keeps the write time out of the file

    def write(tmp: Path) -> None:
        out = oiio.ImageOutput.create(str(tmp))
        if out is None:
            raise OSError(f"{path}: OpenImageIO cannot write {fmt}: {oiio.geterror()}")
        try:
            if not out.open(str(tmp), spec) or not out.write_image(pixels):
                raise OSError(f"{path}: OpenImageIO failed to write: {out.geterror()}")
        finally:
            out.close()

    atomic_write(path, write)


# --------------------------------------------------------------------------------------------------
# growcli render
# --------------------------------------------------------------------------------------------------


class _InputError(Exception):
    """A bad target or option: reported on stderr, exit code 2."""


def _run_meshes(folder: Path, with_frames: bool) -> list[Path]:
    """Meshes to render for a run folder: its final mesh (or, for a run without one, its last
    frame), then with ``with_frames`` every frame's mesh."""
    manifest_path = folder / "manifest.json"
    if not manifest_path.is_file():
        raise _InputError(f"{folder}: not a run folder (no manifest.json); give a mesh file or a run folder")
    try:
        data = Manifest.load(manifest_path).as_dict()
    except ValueError as exc:  # not JSON, or not the documented schema
        raise _InputError(str(exc)) from None
    from .runfolder import FolderRefused, inside

    try:  # a manifest is input too: its paths stay inside its folder (the pictures go beside them)
        frames = [inside(folder, fr["path"], f"{manifest_path}: frames.{i}.path") for i, fr in enumerate(data["frames"])]
        final = None if data["final"] is None else inside(folder, data["final"], f"{manifest_path}: final")
    except FolderRefused as exc:
        raise _InputError(str(exc)) from None
    meshes = []
    if final is not None:
        meshes.append(final)
    elif not with_frames:
        if not frames:
            status = data["status"]
            raise _InputError(f"{folder}: the run ({status}) has no final mesh and no frames to render")
        print(f"growcli render: {folder}: the run is {data['status']}, rendering its last frame", file=sys.stderr)
        meshes.append(frames[-1])
    if with_frames:
        meshes.extend(frames)
    return meshes


def _plan(args) -> list[tuple[Path, Path]]:
    """(mesh, image) pairs for the command line, or raise _InputError before anything is written."""
    size = args.size
    if not MIN_SIZE <= size <= MAX_SIZE:
        raise _InputError(f"--size {size}: expected {MIN_SIZE} to {MAX_SIZE} pixels")
    out = Path(args.output) if args.output is not None else None
    out_file = out is not None and out.suffix.lower().lstrip(".") in IMAGE_FORMATS
    fmt = args.format
    if out_file:
        suffix = out.suffix.lower().lstrip(".")
        if fmt is not None and fmt != suffix:
            raise _InputError(f"-o {out} is a .{suffix} file but --format is {fmt}")
        fmt = suffix
    elif out is not None and out.exists() and not out.is_dir():
        raise _InputError(f"-o {out}: exists and is not a folder (name a folder, or a .png/.exr file)")
    fmt = fmt or "png"

    meshes: list[Path] = []
    for target in map(Path, args.targets):
        if target.is_dir():
            meshes.extend(_run_meshes(target, args.frames))
        elif target.is_file():
            meshes.append(target)
        else:
            raise _InputError(f"{target}: no such file or folder")
    if out_file:
        if len(meshes) != 1:
            many = f"there are {len(meshes)} meshes to render"
            raise _InputError(f"-o {out} names one picture but {many}; give a folder")
        return [(meshes[0], out)]
    pairs = [(m, (out if out is not None else m.parent) / f"{m.stem}.{fmt}") for m in meshes]
    seen: dict[Path, Path] = {}
    for mesh, image in pairs:
        key = image.resolve()
        if key in seen and seen[key] != mesh.resolve():
            raise _InputError(f"{seen[key]} and {mesh} would both be rendered to {image}")
        seen[key] = mesh.resolve()
    return list(dict.fromkeys(pairs))  # the same mesh named twice is rendered once


# --------------------------------------------------------------------------------------------------
# Views (``--views``)
# --------------------------------------------------------------------------------------------------

#: Named views: (azimuth, elevation) in degrees of the eye seen from the box centre, azimuth from
#: ``+x`` towards ``+y``: ``front`` from ``-y`` (Blender's front view), ``side`` from ``+x`` (its
#: right view), ``top`` from ``+z`` (``+y`` up on screen), ``three_quarter`` the default picture's.
VIEWS = {"front": (-90.0, 0.0), "side": (0.0, 0.0), "top": (-90.0, 90.0), "three_quarter": (-45.0, 30.0)}
#: ``turntable[:N]``: N azimuths (default 8) a full turn apart from the front, at this elevation.
TURNTABLE = "turntable"
TURNTABLE_STEPS, TURNTABLE_ELEVATION, MAX_TURNTABLE = 8, 20.0, 72


def parse_views(spec: str) -> list[list[tuple[str, float, float]]]:
    """``front,side,top,three_quarter,turntable:12`` as rows of ``(label, azimuth, elevation)``: the
    named views in one row, in the order given, and a turntable's azimuths in a row of their own.

    Raises
    ------
    ValueError
        An unknown name (with the closest known one), a repeated one, or a bad turntable count.
    """
    from ..recipe.messages import did_you_mean

    named: list[tuple[str, float, float]] = []
    turn: list[tuple[str, float, float]] = []
    names = [x.strip() for x in spec.split(",")]
    for name in names:
        base, _, count = name.partition(":")
        if base == TURNTABLE:
            try:
                n = int(count) if count else TURNTABLE_STEPS
            except ValueError:
                raise ValueError(f"{name!r}: expected turntable or turntable:N with N a whole number") from None
            if not 2 <= n <= MAX_TURNTABLE or turn:
                raise ValueError(f"{name!r}: expected one turntable of 2 to {MAX_TURNTABLE} azimuths")
            turn = [(f"az {a:g}", a, TURNTABLE_ELEVATION)
                    for a in (round(VIEWS["front"][0] + 360.0 * k / n, 6) for k in range(n))]
        elif name in VIEWS:
            if any(v[0] == name for v in named):
                raise ValueError(f"{name!r} is listed twice")
            named.append((name, *VIEWS[name]))
        else:
            known = [*VIEWS, TURNTABLE]
            raise ValueError(f"unknown view {name!r} ({did_you_mean(name, known)}expected one of: {', '.join(known)})")
    return [row for row in (named, turn) if row]


def _views_sheet(path: Path, V, F, views, size: int, values, sheets) -> None:
    """Every view of the mesh, labelled, on one PNG (:func:`growcli.output.sheet.write_sheet`)."""
    from .sheet import Cell, write_sheet

    cells = []
    for r, row in enumerate(views):
        for c, (label, az, el) in enumerate(row):
            rgba = render(V, F, size=size, attribute=values, sheets=sheets, view=(az, el))
            pic = np.rint(linear_to_srgb(np.clip(rgba[..., :3], 0, 1)) * 255).astype(np.uint8)
            cells.append(Cell(r, c, label, f"az {az:g} el {el:g}", (f"{az:g}", f"{el:g}"), pic))
    write_sheet(cells, path, tile=size)


def blade_faces(fields, F) -> np.ndarray | None:
    """``(m,) bool`` the faces on leaf blades (a ``leaf_id`` field or attribute above 0), or None."""
    lid = fields.get(LEAF)
    if lid is None:
        return None
    return np.rint(np.asarray(lid, dtype=np.float64))[np.asarray(F)].max(axis=1) > 0


def _view_pairs(args, pairs: list[tuple[Path, Path]], views) -> list[tuple[Path, Path]]:
    """The pictures of ``--views``: one view is ``<stem>.<view>.<format>``, several a sheet
    ``<stem>.views.png`` (a PNG: the sheet's labels are 8-bit), unless ``-o`` names the file."""
    many = len(views) > 1 or len(views[0]) > 1
    named = args.output is not None and Path(args.output).suffix.lower().lstrip(".") in IMAGE_FORMATS
    if many and (args.format == "exr" or (named and Path(args.output).suffix.lower() != ".png")):
        raise _InputError("--views with several views writes a PNG sheet (no --format exr)")
    if named:
        return pairs
    tag = "views" if many else views[0][0][0]
    return [(m, image.with_name(f"{m.stem}.{tag}{'.png' if many else image.suffix}")) for m, image in pairs]


def render_command(args) -> int:
    """``growcli render MESH_OR_DIR... [-o OUT] [--size N] [--format png|exr] [--frames]
    [--attribute NAME] [--views front,side,top,three_quarter,turntable[:N]]``.

    A mesh file gives ``<stem>.<format>`` next to it; a run folder gives its final mesh's picture
    and, with ``--frames``, one per frame. ``-o`` puts the pictures in the folder ``OUT`` instead,
    or names the picture when there is one (``-o shot.png``). ``--views`` renders from the named
    sides (:data:`VIEWS`): one view gives ``<stem>.<view>.<format>``, several one labelled sheet
    ``<stem>.views.png`` (each view a ``--size`` tile; a turntable's azimuths in a row of their
    own). Written paths are printed on stdout.

    Returns
    -------
    int
        0 when every picture was written; 2 for a bad target or option, a file that is not a
        readable mesh or a picture that cannot be written (the others are still rendered).
    """
    views = None
    try:
        if getattr(args, "views", None) is not None:
            try:
                views = parse_views(args.views)
            except ValueError as exc:
                raise _InputError(f"--views {args.views}: {exc}") from None
        pairs = _plan(args)
        if views is not None:
            pairs = _view_pairs(args, pairs, views)
    except _InputError as exc:
        print(f"growcli render: {exc}", file=sys.stderr)
        return 2
    failed = False
    for mesh, image in pairs:
        try:
            V, F, attributes = read_mesh(mesh)
            values = None
            if args.attribute is not None:
                if args.attribute not in attributes:
                    have = ", ".join(attributes) or "none"
                    raise _InputError(f"{mesh}: no attribute {args.attribute!r} (the file has: {have})")
                values = attributes[args.attribute]
            sheets = blade_faces(attributes, F)
            if views is not None and (len(views) > 1 or len(views[0]) > 1):
                _views_sheet(image, V, F, views, args.size, values, sheets)
            else:
                view = None if views is None else views[0][0][1:]
                write_image(image, render(V, F, size=args.size, attribute=values, sheets=sheets, view=view))
        except (FileNotFoundError, MeshError, _InputError) as exc:
            print(f"growcli render: {exc}", file=sys.stderr)
            failed = True
            continue
        except ValueError as exc:  # a readable file whose content cannot be drawn (NaN, bad indices)
            print(f"growcli render: {mesh}: cannot render: {exc}", file=sys.stderr)
            failed = True
            continue
        except OSError as exc:  # e.g. an output folder that cannot be written
            print(f"growcli render: cannot write {image}: {exc}", file=sys.stderr)
            failed = True
            continue
        print(image)
    return 2 if failed else 0
