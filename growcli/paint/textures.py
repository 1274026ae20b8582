"""Image textures for hot surfaces (paper §4.3, issue 4): read, sample, project, map channels.

A surface tool's ``texture`` (docs/recipes.md, "surface") paints per-vertex growth values from an
image. The image is read **once** with OpenImageIO into a float32 array ``(H, W, C)`` with values in
[0, 1] (cached by resolved path); it is sampled where the **initial** mesh's vertices project, and the
results are stored as surface fields (``tex:<tool>:<value>``) that remeshing carries, like the region
masks (:mod:`growcli.tools`).

Texture coordinates ``(s, t)``: ``s`` runs left to right, ``t`` bottom to top (the usual UV
convention: ``t = 1`` is the image's first row). Texel ``(i, j)`` (column ``i``, row ``j`` from the
top) has its centre at ``s = (i + 0.5) / W``, ``t = 1 − (j + 0.5) / H``. Sampling is bilinear
between the four nearest texel centres; ``wrap: repeat`` tiles the image (indices modulo the size),
``wrap: clamp`` repeats the edge texels beyond it.

Projections of a point ``p`` (``a`` the unit ``axis``; ``u`` = :func:`growcli.growth.tangent_frames`
of ``a`` — ``+x`` for ``a = +z`` — and ``v = a × u``; ``q = p − center``):

=============== ==================================================================================
planar          ``s = (q·u − offset[0]) / size[0]``, ``t = (q·v − offset[1]) / size[1]``
cylindrical     ``s = azimuth / 2π`` (azimuth of ``q`` around ``a`` from ``u`` towards ``v``, in
                ``[0, 2π)``), ``t = (q·a − offset[1]) / size[1]``
spherical       ``s = azimuth / 2π`` as above, ``t = 1 − polar / π`` (``polar`` the angle from ``+a``:
                ``t = 0`` at the ``−a`` pole, ``1`` at the ``+a`` pole)
uv              the mesh's per-vertex ``uv`` field ``(n, 2)``: ``s = u``, ``t = v`` (meshes read from
                files with UVs, and the flat primitives and the cylinder: :func:`growcli.primitives.primitive_uv`)
=============== ==================================================================================

Mask regions (``region: {mask: ...}``) sample one channel the same way: the mask is the clipped
value ``c`` (soft), or ``1`` where ``c >= threshold`` and ``0`` elsewhere (:func:`mask_values`).

Channel mapping: a channel value ``c``, clipped to ``[0, 1]`` (float images may hold more), maps to ``lo + c · (hi − lo)`` of the value's
``range``. A one-channel (grey) image gives that channel for ``r``, ``g`` and ``b``; a missing alpha
is an error. Channels are read as stored (alpha is not multiplied into the colours).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import growth

__all__ = [
    "VALUES",
    "DEFAULT_RANGES",
    "read_image",
    "image_problem",
    "MAX_TEXTURE_PIXELS",
    "sample",
    "project",
    "channel_index",
    "vertex_values",
    "mask_values",
    "uv_problem",
]

VALUES = ("d1", "d2", "angle", "intensity", "time_offset", "pace")  # the last two always with a range
DEFAULT_RANGES = {"d1": (1.0, 2.0), "d2": (1.0, 2.0), "angle": (0.0, 180.0), "intensity": (0.0, 1.0)}

_CACHE: dict[str, np.ndarray] = {}

#: Largest texture read, in pixels (16.8 M: 4096 x 4096, 268 MB as RGBA float32). A growth map is
#: sampled at mesh vertices, far fewer than this; a small compressed file can declare billions.
MAX_TEXTURE_PIXELS = 4096 * 4096


def image_problem(path: str | Path) -> str | None:
    """Why the image at ``path`` cannot be used as a texture, from its header alone (no pixels are
    decoded), or None: unreadable, or more than :data:`MAX_TEXTURE_PIXELS` pixels."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        return f"cannot read {path} as an image: {oiio.geterror().strip() or 'unknown format'}"
    try:
        spec = inp.spec()
        w, h = spec.width, spec.height
    finally:
        inp.close()
    if w * h > MAX_TEXTURE_PIXELS:
        return f"{path} is {w} x {h} pixels, over the {MAX_TEXTURE_PIXELS:,}-pixel texture limit (4096 x 4096)"
    return None


def read_image(path: str | Path) -> np.ndarray:
    """``(H, W, C)`` float32 pixels of an image file, read once per resolved path (then cached).

    Raises
    ------
    ValueError
        The file cannot be read as an image (OpenImageIO's message), or is larger than
        :data:`MAX_TEXTURE_PIXELS`.
    """
    key = str(Path(path).resolve())
    img = _CACHE.get(key)
    if img is None:
        import OpenImageIO as oiio

        problem = image_problem(key)
        if problem is not None:
            raise ValueError(f"cannot read texture {key}: {problem}")

        # channels as stored: OpenImageIO would otherwise premultiply colour by alpha (PNG, TIFF)
        config = oiio.ImageSpec()
        config.attribute("oiio:UnassociatedAlpha", 1)
        buf = oiio.ImageBuf(key, 0, 0, config)
        if buf.has_error:
            raise ValueError(f"cannot read texture {key}: {buf.geterror().strip()}")
        px = buf.get_pixels(oiio.FLOAT)
        if buf.has_error or px is None or np.size(px) == 0:
            raise ValueError(f"cannot read texture {key}: {buf.geterror().strip() or 'no pixels'}")
        spec = buf.spec()
        img = np.ascontiguousarray(np.asarray(px, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels))
        img.setflags(write=False)
        _CACHE[key] = img
    return img


def sample(img: np.ndarray, s: np.ndarray, t: np.ndarray, wrap: str = "repeat") -> np.ndarray:
    """Bilinear samples ``(n, C)`` of ``img : (H, W, C)`` (or ``(H, W)``: gives ``(n,)``) at ``(s, t)``.

    ``wrap`` is ``repeat`` (tiled) or ``clamp`` (edge texels extended); conventions in the module notes.
    """
    img = np.asarray(img)
    flat = img.ndim == 2
    if flat:
        img = img[:, :, None]
    H, W = img.shape[:2]
    x = np.asarray(s, dtype=np.float64) * W - 0.5
    y = (1.0 - np.asarray(t, dtype=np.float64)) * H - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    x0, y0 = x0.astype(np.int64), y0.astype(np.int64)
    x1, y1 = x0 + 1, y0 + 1
    if wrap == "repeat":
        x0, x1, y0, y1 = x0 % W, x1 % W, y0 % H, y1 % H
    elif wrap == "clamp":
        x0, x1 = np.clip(x0, 0, W - 1), np.clip(x1, 0, W - 1)
        y0, y1 = np.clip(y0, 0, H - 1), np.clip(y1, 0, H - 1)
    else:
        raise ValueError(f"wrap {wrap!r} (expected repeat or clamp)")
    img = img.astype(np.float64, copy=False)
    top = img[y0, x0] * (1 - fx) + img[y0, x1] * fx
    bottom = img[y1, x0] * (1 - fx) + img[y1, x1] * fx
    out = top * (1 - fy) + bottom * fy
    return out[:, 0] if flat else out


def _basis(axis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    u = growth.tangent_frames(a[None])[0]
    return a, u, np.cross(a, u)


def uv_problem(uv: np.ndarray | None) -> str | None:
    """Why a mesh's ``uv`` field cannot serve the ``uv`` projection (``None``: it can)."""
    if uv is None:
        return ("the mesh has no UV coordinates (uv projection needs a mesh with UVs: a file with UVs or a disc, "
                "rectangle, triangle or cylinder; an icosphere has none: use spherical)")
    seams = int(np.count_nonzero(~np.isfinite(np.asarray(uv, dtype=np.float64)).all(axis=1)))
    if seams:  # growcli.primitives.load_mesh marks the vertices a file gives several UVs
        return (f"the mesh's UV map has seams ({seams} vertices have several UVs in the file; uv projection needs "
                "a seam-free map: use planar, cylindrical or spherical)")
    return None


def project(P: np.ndarray, projection: str, axis=(0.0, 0.0, 1.0), center=(0.0, 0.0, 0.0),
            size=(1.0, 1.0), offset=(0.0, 0.0), uv: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Texture coordinates ``(s, t)`` of points ``P : (n, 3)`` (module notes).

    Raises
    ------
    ValueError
        ``uv`` projection without a ``uv`` array or with seams (non-finite rows), or an unknown projection.
    """
    P = np.asarray(P, dtype=np.float64)
    if projection == "uv":
        problem = uv_problem(uv)
        if problem:
            raise ValueError(problem)
        uv = np.asarray(uv, dtype=np.float64)
        return uv[:, 0].copy(), uv[:, 1].copy()
    a, u, v = _basis(axis)
    q = P - np.asarray(center, dtype=np.float64)
    qu, qv, qa = q @ u, q @ v, q @ a
    if projection == "planar":
        return (qu - offset[0]) / size[0], (qv - offset[1]) / size[1]
    azimuth = np.mod(np.arctan2(qv, qu), 2 * math.pi) / (2 * math.pi)
    if projection == "cylindrical":
        return azimuth, (qa - offset[1]) / size[1]
    if projection == "spherical":
        r = np.linalg.norm(q, axis=1)
        polar = np.arccos(np.clip(qa / np.where(r > 0, r, 1.0), -1.0, 1.0))
        return azimuth, 1.0 - polar / math.pi
    raise ValueError(f"projection {projection!r} (expected planar, cylindrical, spherical or uv)")


def channel_index(channel: str, n_channels: int) -> int:
    """Index of channel ``r|g|b|a`` in an image with ``n_channels`` channels (grey images: r = g = b).

    Raises
    ------
    ValueError
        The image has no such channel.
    """
    if n_channels in (1, 2) and channel in "rgb":
        return 0
    if n_channels == 2 and channel == "a":
        return 1
    i = "rgba".index(channel)
    if i >= n_channels:
        raise ValueError(f"channel {channel!r} is not in the image (it has {n_channels} channels)")
    return i


def _lookup(spec, P: np.ndarray, uv: np.ndarray | None) -> np.ndarray:
    """``(n, C)`` samples at ``P`` of the image of ``spec`` (a ``recipe.ImageProjection``), through its projection."""
    img = read_image(spec.file)
    s, t = project(P, spec.projection, spec.axis, spec.center, spec.size, spec.offset, uv)
    return sample(img, s, t, spec.wrap)


def vertex_values(tex, P: np.ndarray, uv: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Per-vertex values ``{value: (n,) float64}`` of a recipe texture (``recipe.Texture``) at ``P``.

    Only the values ``tex.channels`` maps are returned, each ``lo + c · (hi − lo)``.
    """
    px = _lookup(tex, P, uv)
    out = {}
    for name in VALUES:
        ch = getattr(tex.channels, name)
        if ch is None:
            continue
        lo, hi = ch.range if ch.range is not None else DEFAULT_RANGES[name]
        c = np.clip(px[:, channel_index(ch.channel, px.shape[1])], 0.0, 1.0)
        out[name] = lo + c * (hi - lo)
    return out


def mask_values(mask, P: np.ndarray, uv: np.ndarray | None = None) -> np.ndarray:
    """``(n,) float64`` in [0, 1]: a mask region's (``recipe.MaskImage``) channel at ``P``, clipped,
    or ``1`` where it is ``>= mask.threshold`` and ``0`` elsewhere."""
    px = _lookup(mask, P, uv)
    c = np.clip(px[:, channel_index(mask.channel, px.shape[1])], 0.0, 1.0)
    return c if mask.threshold is None else (c >= mask.threshold).astype(np.float64)
