"""Selectors and regions: recipe ``at``/``select`` points and ``region`` vertex sets, resolved on a mesh.

A selector names one surface point (:func:`selector_point`); a region a set of vertices or, for a
``mask`` region, per-vertex weights (:func:`region_mask`). Each region type has one function,
registered in ``_REGIONS``. Tools, constraints and procedural fields all resolve their selections here
(docs/recipes.md, "Selectors and regions").
"""

from __future__ import annotations

import numpy as np

from .schema import sections as rc
from .geodesic import HeatSolver, closest_points
from .mesh import build_topology

__all__ = ["selector_point", "region_mask", "vertex_point", "apex_vertex", "unit", "sampled"]


def vertex_point(F: np.ndarray, v: int) -> tuple[int, np.ndarray]:
    """A vertex as a surface point: its lowest-index face, one-hot barycentrics."""
    rows, cols = np.nonzero(F == v)
    if len(rows) == 0:
        raise ValueError(f"vertex {v} is in no face")
    i = int(np.argmin(rows))
    b = np.zeros(3)
    b[cols[i]] = 1.0
    return int(rows[i]), b


def apex_vertex(V: np.ndarray, direction) -> int:
    d = np.asarray(direction, dtype=np.float64)
    return int(np.argmax(V @ (d / np.linalg.norm(d))))  # first of equals


def selector_point(sel, V: np.ndarray, F: np.ndarray, where: str = "selector") -> tuple[int, np.ndarray]:
    """Resolve a selector to a surface point ``(face, (3,) barycentrics)``.

    ``point``: the closest surface point; ``apex``: the vertex furthest along the direction (lowest
    index among equals); ``vertex``: that vertex. ``where`` (the recipe path) prefixes errors.
    """
    if isinstance(sel, rc.PointSel):
        f, b = closest_points(V, F, np.asarray(sel.point)[None])
        return int(f[0]), b[0]
    if isinstance(sel, rc.ApexSel):
        return vertex_point(F, apex_vertex(V, sel.apex))
    if isinstance(sel, rc.VertexSel):
        if sel.vertex >= len(V):
            raise ValueError(f"{where}.vertex: vertex {sel.vertex} does not exist (the mesh has {len(V)} vertices)")
        return vertex_point(F, sel.vertex)
    raise TypeError(f"{where}: {type(sel).__name__} is not a selector")  # the schema admits only the three above


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def _all(region: rc.AllRegion, V, F, uv, where) -> np.ndarray:
    return np.ones(len(V), dtype=bool)


def _boundary(region: rc.BoundaryRegion, V, F, uv, where) -> np.ndarray:
    n = len(V)
    bd = build_topology(F, n).boundary_vertices
    if not bd.any():
        raise ValueError(f"{where}.boundary: the mesh is closed (it has no boundary to measure from)")
    pts = [vertex_point(F, int(v)) for v in np.flatnonzero(bd)]
    d = HeatSolver(V, F).distance([p[0] for p in pts], [p[1] for p in pts], union=True)
    return d <= region.boundary.within


def _height(region: rc.HeightRegion, V, F, uv, where) -> np.ndarray:
    band = region.height
    c = V @ unit(band.axis)
    lo = -np.inf if band.min is None else band.min
    hi = np.inf if band.max is None else band.max
    return (c >= lo) & (c <= hi)


def _sector(region: rc.SectorRegion, V, F, uv, where) -> np.ndarray:
    sec = region.sector
    a = unit(sec.axis)
    ref = np.array([0.0, 1.0, 0.0]) if abs(a[0]) > 1 - 1e-9 else np.array([1.0, 0.0, 0.0])
    e1 = unit(ref - (ref @ a) * a)
    e2 = np.cross(a, e1)
    phi = np.degrees(np.arctan2(V @ e2, V @ e1))
    centres = sec.center + 360.0 * np.arange(sec.repeat) / sec.repeat
    off = np.abs((phi[:, None] - centres[None, :] + 180.0) % 360.0 - 180.0)
    return off.min(axis=1) <= sec.width / 2.0


def _sphere(region: rc.SphereRegion, V, F, uv, where) -> np.ndarray:
    return np.linalg.norm(V - np.asarray(region.sphere.center), axis=1) <= region.sphere.radius


def _box(region: rc.BoxRegion, V, F, uv, where) -> np.ndarray:
    half = 0.5 * np.asarray(region.box.size)
    return np.all(np.abs(V - np.asarray(region.box.center)) <= half, axis=1)


def _vertices(region: rc.VerticesRegion, V, F, uv, where) -> np.ndarray:
    n = len(V)
    ids = np.asarray(region.vertices, dtype=np.int64)
    if ids.max() >= n:
        raise ValueError(f"{where}.vertices: vertex {int(ids.max())} does not exist (the mesh has {n} vertices)")
    mask = np.zeros(n, dtype=bool)
    mask[ids] = True
    return mask


def _near(region: rc.NearRegion, V, F, uv, where) -> np.ndarray:
    f, b = selector_point(region.near.at, V, F, f"{where}.near.at")
    return HeatSolver(V, F).distance([f], [b])[0] <= region.near.radius


def _mask(region: rc.MaskRegion, V, F, uv, where) -> np.ndarray:
    from .paint import textures

    return sampled(textures.mask_values, region.mask, V, uv, f"{where}.mask")


# One line per region type of the schema (schema.sections._REGIONS).
_REGIONS = {
    rc.AllRegion: _all,
    rc.BoundaryRegion: _boundary,
    rc.HeightRegion: _height,
    rc.SectorRegion: _sector,
    rc.SphereRegion: _sphere,
    rc.BoxRegion: _box,
    rc.VerticesRegion: _vertices,
    rc.NearRegion: _near,
    rc.MaskRegion: _mask,
}


def region_mask(region, V: np.ndarray, F: np.ndarray, where: str = "region",
                uv: np.ndarray | None = None) -> np.ndarray:
    """``(n,) bool`` vertices of a region (docs/recipes.md, "Selectors and regions"), or for a ``mask``
    region ``(n,) float64`` in [0, 1] (:func:`growcli.paint.textures.mask_values`; ``uv`` the mesh's UVs,
    for its ``uv`` projection). Constraints select where it is ``>= 0.5``.

    ``boundary`` and ``near`` use the geodesic (heat) distance; ``sector`` angles are measured around
    the axis through the origin from the ``+x`` side (``+y`` if the axis is ``x``), counter-clockwise
    seen from the axis tip; a vertex is in if it is within ``width/2`` of one of the ``repeat``
    centres ``center + 360 k / repeat``.
    """
    return _REGIONS[type(region)](region, V, F, uv, where)


def sampled(fn, spec: rc.ImageProjection, V: np.ndarray, uv: np.ndarray | None, where: str):
    """``fn(spec, V, uv)`` (a :mod:`growcli.paint.textures` sampler), its errors prefixed with ``where``."""
    from .paint import textures

    problem = textures.uv_problem(uv) if spec.projection == "uv" else None
    if problem:
        raise ValueError(f"{where}.projection: {problem}")
    try:
        return fn(spec, V, uv)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from e

