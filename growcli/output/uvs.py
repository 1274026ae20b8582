"""Texture coordinates of the output meshes, carried from the initial surface through growth.

A primitive's vertices carry the field ``origin``: the point of the initial surface they came from
(set at the start, interpolated by remeshing like any field, so a split vertex gets the midpoint of
its edge's origins). The output UVs are the primitive's own map of that point, so they stay right
through any number of splits and collapses and never blend across a seam of the map: remeshing
interpolates positions on the initial surface, and the map is only evaluated afterwards. A mesh read
from a file carries its UVs directly (field ``uv``, :func:`growcli.primitives.load_mesh`); one
whose map has seams (a vertex with several UVs) gets none in the outputs, since a per-vertex UV
cannot hold two values.

Maps (``u, v`` in ``[0, 1]``, origin at the bottom left):

- ``disc``, ``rectangle``, ``triangle``, ``cylinder``: :func:`growcli.primitives.primitive_uv`;
- ``icosphere``: :func:`sphere_uv`, longitude and latitude.
"""

from __future__ import annotations

import math

import numpy as np

from ..fields import ORIGIN, UV

__all__ = ["output_uv", "sphere_uv"]


def sphere_uv(P: np.ndarray) -> np.ndarray:
    """Equirectangular UVs of points around the origin: ``u`` the longitude from ``+x`` towards
    ``+y`` (one turn = 1, in ``[0, 1)``), ``v`` the latitude from the south pole (0) to the north
    pole (1) along ``+z``.

    Parameters
    ----------
    P : (n, 3) float64
        Points (any distance from the origin; the direction is what counts).

    Returns
    -------
    (n, 2) float64
    """
    P = np.asarray(P, dtype=np.float64)
    r = np.linalg.norm(P, axis=1)
    u = np.mod(np.arctan2(P[:, 1], P[:, 0]), 2.0 * math.pi) / (2.0 * math.pi)
    v = 0.5 + np.arcsin(np.clip(P[:, 2] / np.where(r > 0, r, 1.0), -1.0, 1.0)) / math.pi
    return np.stack([np.where(u >= 1.0, 0.0, u), v], axis=1)


def output_uv(shape: str | None, params: dict, fields: dict) -> np.ndarray | None:
    """The UVs to write for a surface, or ``None`` when it has none.

    Parameters
    ----------
    shape : str or None
        The recipe's primitive (``icosphere``, ``disc``, ...), ``None`` for a mesh file.
    params : dict
        The primitive's parameters (``radius``, ``width``, ...).
    fields : dict of str to ndarray
        The surface's per-vertex fields (``origin (n, 3)`` for a primitive, ``uv (n, 2)`` for a
        file).

    Returns
    -------
    (n, 2) float64 or None
    """
    from ..primitives import primitive_uv

    if shape is None:
        uv = fields.get(UV)
        if uv is None or not np.isfinite(uv).all():
            return None
        return np.asarray(uv, dtype=np.float64)
    origin = fields.get(ORIGIN)
    if origin is None:
        return None
    if shape == "icosphere":
        return sphere_uv(origin)
    return primitive_uv(shape, origin, **params)
