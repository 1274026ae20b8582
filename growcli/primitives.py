"""Initial meshes for a growth run, and validation of meshes loaded from files.

Every builder returns ``(V, F)`` with ``V : (n, 3) float64`` and ``F : (m, 3) int64``, faces
counter-clockwise seen from the normal side (outward for closed meshes, ``+z`` for flat ones), and
triangles close to equilateral with edges close to the requested target length ``edge``.

Resolution choice
    Each builder picks its integer resolution so that the mean edge length is close to ``edge``.
    Resolutions are integers, so coarse meshes miss: once the radius (disc, sphere, cylinder),
    smaller side (rectangle) or side (triangle) spans 5 edges or more, the mean is within about 11%
    of ``edge``; from 20 edges, within about 4%. The triangles are locally Delaunay; the smallest
    angles (27-30 degrees) are in the half triangles along a rectangle's sides, elsewhere they
    exceed 43 degrees. ``edge`` larger than the shape's smallest extent is rejected, and so is any
    request for more than :data:`MAX_FACES` faces; both raise ``ValueError`` before anything is
    allocated.

Disc layout
    Ring ``i`` (radius ``i R / N``) holds ``6 i`` equally spaced vertices. Each ring is rotated by a
    golden-ratio fraction of its own spacing. Without that rotation, the spots where consecutive rings
    line up would stack into six straight radial seams (the hexagon's corners), and those seams
    favour six-fold buckling modes. With it, the spots are scattered, and the mesh has neither seams
    nor a preferred handedness.

Geometry and topology helpers live in :mod:`growcli.mesh`; :func:`check_mesh` reuses
:func:`growcli.mesh.build_topology` for the edge-based checks.
"""

from __future__ import annotations

import math
import numbers
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .mesh import MeshError, build_topology, face_areas, merge_equal_vertices

__all__ = [
    "MAX_FACES",
    "PRIMITIVES",
    "check_mesh",
    "cylinder",
    "disc",
    "icosphere",
    "load_mesh",
    "make_primitive",
    "primitive_uv",
    "rectangle",
    "triangle",
]

#: Largest face count a primitive may have (guards against typos such as ``edge: 1e-5``).
MAX_FACES = 2_000_000

# Icosahedron on the unit sphere, faces CCW seen from outside (same table as trimesh.creation).
_PHI = (1.0 + math.sqrt(5.0)) / 2.0
_ICO_V = np.array(
    [
        [-1, _PHI, 0], [1, _PHI, 0], [-1, -_PHI, 0], [1, -_PHI, 0],
        [0, -1, _PHI], [0, 1, _PHI], [0, -1, -_PHI], [0, 1, -_PHI],
        [_PHI, 0, -1], [_PHI, 0, 1], [-_PHI, 0, -1], [-_PHI, 0, 1],
    ],
    dtype=np.float64,
)  # fmt: skip
_ICO_V /= np.linalg.norm(_ICO_V, axis=1, keepdims=True)
_ICO_F = np.array(
    [
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ],
    dtype=np.int64,
)  # fmt: skip

# Side of the equilateral triangle whose area equals the mean face area, per unit of size/resolution.
# If that side equals ``edge``, the mean edge is within a few percent of ``edge``: for a fixed area,
# the equilateral triangle has the smallest perimeter, and these meshes are close to equilateral.
_SPHERE_SIDE = math.sqrt(16.0 * math.pi / (20.0 * math.sqrt(3.0)))  # 4 pi R^2 over 20 n^2 faces
_DISC_SIDE = math.sqrt(4.0 * math.pi / (6.0 * math.sqrt(3.0)))  # pi R^2 over 6 N^2 faces
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_SQRT3_2 = math.sqrt(3.0) / 2.0


# --------------------------------------------------------------------------------------------------
# Parameter validation
# --------------------------------------------------------------------------------------------------


def _positive(shape: str, name: str, value) -> float:
    """``value`` as a finite float > 0, else ``ValueError`` naming ``shape`` and ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{shape}: {name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{shape}: {name} must be a positive finite number, got {value!r}")
    return value


def _integer(shape: str, name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{shape}: {name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{shape}: {name} must be >= {minimum}, got {value!r}")
    return int(value)


def _edge_fits(shape: str, edge: float, extent: float, what: str) -> None:
    if edge > extent:
        raise ValueError(f"{shape}: edge {edge:g} is larger than the {what} ({extent:g})")


def _count(x: float, minimum: int = 1) -> int:
    """The integer nearest ``x`` in ratio (edge lengths scale as ``1 / count``), at least ``minimum``."""
    lo = max(minimum, int(math.floor(x)))
    hi = max(minimum, int(math.ceil(x)))
    return lo if x * x < lo * hi else hi  # x / lo < hi / x  <=>  x**2 < lo * hi


def _check_faces(shape: str, m: int) -> None:
    if m > MAX_FACES:
        raise ValueError(
            f"{shape}: these parameters would make {m:,} faces, more than the {MAX_FACES:,} limit; "
            f"use a larger edge"
        )


# --------------------------------------------------------------------------------------------------
# Building blocks
# --------------------------------------------------------------------------------------------------


def _triangle_grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Frequency-``n`` subdivision of the reference triangle ``(A, B, C)``.

    Returns
    -------
    W : (p, 3) int64
        Integer barycentric weights of the points on ``(A, B, C)``; they sum to ``n``.
        ``p = (n + 1)(n + 2) / 2``.
    T : (n**2, 3) int64
        Triangles over the rows of ``W``, with the orientation of ``(A, B, C)``.
    """
    # Point (i, j) = ((n-i-j) A + i B + j C) / n; row j holds i = 0 .. n-j.
    j = np.repeat(np.arange(n + 1), np.arange(n + 1, 0, -1))
    row_start = np.concatenate([[0], np.cumsum(np.arange(n + 1, 1, -1))])
    i = np.arange(len(j)) - row_start[j]
    W = np.stack([n - i - j, i, j], axis=1).astype(np.int64)

    def idx(ii, jj):
        return row_start[jj] + ii

    up = (i + j) <= n - 1  # (i,j), (i+1,j), (i,j+1)
    iu, ju = i[up], j[up]
    down = (i + j) <= n - 2  # (i+1,j), (i+1,j+1), (i,j+1)
    idn, jdn = i[down], j[down]
    T = np.concatenate(
        [
            np.stack([idx(iu, ju), idx(iu + 1, ju), idx(iu, ju + 1)], axis=1),
            np.stack([idx(idn + 1, jdn), idx(idn + 1, jdn + 1), idx(idn, jdn + 1)], axis=1),
        ]
    ).astype(np.int64)
    return W, T


def _stitch(a: np.ndarray, ta: np.ndarray, b: np.ndarray, tb: np.ndarray, closed: bool) -> np.ndarray:
    """Triangulate the band between two rows of vertices, taking row edges in midpoint order.

    Parameters
    ----------
    a, b : (p,), (q,) int64
        Vertex ids of the two rows, in order of increasing parameter.
    ta, tb : (p,), (q,) float64
        Their parameters (arc position or angle). ``b`` lies to the left of ``a``'s direction of
        travel, seen from the side the normals point to.
    closed : bool
        Rows are loops (angles in ``[0, 2 pi)``); otherwise both rows start together at ``a[0]``,
        ``b[0]`` and end together at ``a[-1]``, ``b[-1]``.

    Returns
    -------
    (p + q, 3) or (p + q - 2, 3) int64
        One triangle per advance along either row, counter-clockwise.
    """
    p, q = len(a), len(b)
    s = 0 if closed else 1
    # Each advance consumes one row edge; take them in order of their midpoints. (Ordering by the
    # vertex reached instead ties where both rows end together, and can then cut a sliver.)
    if closed:
        ma = 0.5 * (ta + np.concatenate([ta[-1:] - 2.0 * math.pi, ta[:-1]]))
        mb = 0.5 * (tb + np.concatenate([tb[-1:] - 2.0 * math.pi, tb[:-1]]))
    else:
        ma, mb = 0.5 * (ta[1:] + ta[:-1]), 0.5 * (tb[1:] + tb[:-1])
    t = np.concatenate([ma, mb])
    on_b = np.concatenate([np.zeros(p - s, dtype=bool), np.ones(q - s, dtype=bool)])
    k = np.concatenate([np.arange(s, p), np.arange(s, q)])
    order = np.argsort(t, kind="stable")  # ties: row a first, so the result is fixed
    on_b, k = on_b[order], k[order]
    na = np.cumsum(~on_b)  # advances along a so far
    nb = np.cumsum(on_b)
    if closed:  # before the first advance, each row sits on its last vertex
        cur_a, cur_b = (na - 1) % p, (nb - 1) % q
    else:
        cur_a, cur_b = na, nb
    T = np.empty((len(k), 3), dtype=np.int64)
    ea, eb = ~on_b, on_b
    ka, kb = k[ea], k[eb]
    T[ea] = np.stack([a[(ka - 1) % p], a[ka], b[cur_b[ea]]], axis=1)
    T[eb] = np.stack([a[cur_a[eb]], b[kb], b[(kb - 1) % q]], axis=1)
    return T


# --------------------------------------------------------------------------------------------------
# Primitives
# --------------------------------------------------------------------------------------------------


# The grid counts each builder derives from its sizes and target edge, shared with mesh_size so
# a recipe's mesh can be sized (and refused) before anything is allocated.
def _icosphere_n(radius: float, edge: float) -> int:
    return _count(_SPHERE_SIDE * radius / edge)


def _disc_n(radius: float, edge: float) -> int:
    return _count(_DISC_SIDE * radius / edge)


def _rectangle_n(width: float, height: float, edge: float) -> tuple[int, int]:
    nx = _count(width / edge)
    # Row spacing sqrt(3)/2 of the column spacing makes the triangles equilateral.
    return nx, _count(height / (_SQRT3_2 * width / nx))


def _cylinder_n(radius: float, height: float, edge: float) -> tuple[int, int]:
    k = _count(2.0 * math.pi * radius / edge, minimum=3)
    chord = 2.0 * radius * math.sin(math.pi / k)
    return k, _count(height / (_SQRT3_2 * chord))


def blade_size(length: float, width: float, edge: float, petiole: float = 0.0) -> int:
    """An upper bound of the vertices :func:`growcli.tools.leaves.blade_mesh` makes, without
    building anything: its rows (``edge`` apart along ``petiole + length``) times the most
    vertices a row across ``width`` holds."""
    rows = max(3, math.ceil((petiole + length) / edge)) + 1
    return int(rows * (max(1, math.ceil(width / edge)) + 1))


def mesh_size(shape: str, edge: float, **sizes: float) -> tuple[int, int]:
    """The vertex and face counts :func:`make_primitive` gives for these parameters, without
    building anything.

    Parameters
    ----------
    shape : str
        One of :data:`PRIMITIVES`.
    edge : float
        Target edge length (> 0).
    **sizes
        The shape's sizes (``radius``, ``width``, ``height``, ``size``), all > 0.

    Returns
    -------
    (int, int)
        ``(vertices, faces)``.
    """
    if shape == "icosphere":
        n = _icosphere_n(sizes["radius"], edge)
        return 10 * n * n + 2, 20 * n * n
    if shape == "disc":
        n = _disc_n(sizes["radius"], edge)
        return 3 * n * (n + 1) + 1, 6 * n * n
    if shape == "rectangle":
        nx, ny = _rectangle_n(sizes["width"], sizes["height"], edge)
        return (ny // 2 + 1) * (nx + 1) + (ny + 1) // 2 * (nx + 2), ny * (2 * nx + 1)
    if shape == "cylinder":
        k, nz = _cylinder_n(sizes["radius"], sizes["height"], edge)
        return (nz + 1) * k, 2 * k * nz
    if shape == "triangle":
        n = _count(sizes["size"] / edge)
        return (n + 1) * (n + 2) // 2, n * n
    raise ValueError(f"unknown primitive {shape!r}; expected one of {', '.join(PRIMITIVES)}")


def icosphere(
    radius: float,
    edge: float | None = None,
    *,
    subdivisions: int | None = None,
    frequency: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Geodesic sphere: each icosahedron face split into ``frequency**2`` triangles, projected.

    Parameters
    ----------
    radius : float
        Sphere radius; every vertex lies on it up to rounding.
    edge : float, optional
        Target edge length. The frequency (any integer >= 1) is chosen from it.
    subdivisions : int, optional
        Number of edge-halving steps, counted as in ``trimesh.creation.icosphere`` (same face
        count ``20 * 4**subdivisions``; vertices differ slightly): ``frequency = 2**subdivisions``.
    frequency : int, optional
        Number of segments each icosahedron edge is cut into.

    Exactly one of ``edge``, ``subdivisions`` and ``frequency`` must be given.

    Returns
    -------
    V : (n, 3) float64
        ``n = 10 f**2 + 2``.
    F : (20 f**2, 3) int64
        Outward oriented.
    """
    shape = "icosphere"
    radius = _positive(shape, "radius", radius)
    given = [name for name, v in (("edge", edge), ("subdivisions", subdivisions),
                                  ("frequency", frequency)) if v is not None]  # fmt: skip
    if len(given) != 1:
        raise ValueError(
            f"{shape}: give exactly one of edge, subdivisions, frequency (got {given or 'none'})"
        )
    if edge is not None:
        edge = _positive(shape, "edge", edge)
        _edge_fits(shape, edge, 2.0 * radius, "sphere's diameter")
        n = _icosphere_n(radius, edge)
    elif subdivisions is not None:
        s = _integer(shape, "subdivisions", subdivisions, 0)
        _check_faces(shape, 20 * 4**s)
        n = 2**s
    else:
        n = _integer(shape, "frequency", frequency, 1)
    _check_faces(shape, 20 * n * n)

    W, T = _triangle_grid(n)
    # Per face point: its (corner, weight) pairs, sorted by corner, zero weights replaced by a
    # sentinel corner 12 sorted last. Points shared by faces (on icosahedron edges and vertices)
    # then get the same key, and the same coordinates bit for bit.
    corners = np.repeat(_ICO_F[:, None, :], len(W), axis=1)  # (20, p, 3)
    weights = np.broadcast_to(W[None], corners.shape)
    corners = np.where(weights > 0, corners, 12)
    order = np.argsort(corners, axis=2, kind="stable")
    corners = np.take_along_axis(corners, order, axis=2).reshape(-1, 3)
    weights = np.take_along_axis(weights, order, axis=2).reshape(-1, 3)
    # One int64 per point, ordered like its (corners, weights) row; n <= 317 under MAX_FACES.
    keys = (corners[:, 0] * 13 + corners[:, 1]) * 13 + corners[:, 2]
    for col in weights.T:
        keys = keys * (n + 1) + col
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    c, w = corners[first], weights[first]
    base = np.vstack([_ICO_V, np.zeros((1, 3))])
    P = (w[:, 0, None] * base[c[:, 0]] + w[:, 1, None] * base[c[:, 1]]
         + w[:, 2, None] * base[c[:, 2]]) / n  # fmt: skip
    V = radius * (P / np.linalg.norm(P, axis=1, keepdims=True))
    F = inverse.reshape(20, len(W))[:, T].reshape(-1, 3).astype(np.int64)
    return np.ascontiguousarray(V, dtype=np.float64), F


def disc(radius: float, edge: float) -> tuple[np.ndarray, np.ndarray]:
    """Flat disc in ``z = 0`` centred at the origin, with concentric rings of vertices.

    The centre vertex comes first. Ring ``i = 1 .. N`` has radius ``i * radius / N`` and ``6 i``
    vertices (see the module notes for their rotation); ring ``N`` lies on the circle up to rounding.

    Parameters
    ----------
    radius : float
        Disc radius.
    edge : float
        Target edge length (at most the diameter).

    Returns
    -------
    V : (3 N (N + 1) + 1, 3) float64
    F : (6 N**2, 3) int64
        Normals ``+z``.
    """
    shape = "disc"
    radius = _positive(shape, "radius", radius)
    edge = _positive(shape, "edge", edge)
    _edge_fits(shape, edge, 2.0 * radius, "disc's diameter")
    N = _disc_n(radius, edge)
    _check_faces(shape, 6 * N * N)

    ring = np.arange(1, N + 1)
    counts = 6 * ring
    start = np.concatenate([[1], 1 + np.cumsum(counts)[:-1]])
    theta, r = [np.zeros(1)], [np.zeros(1)]
    for i, c in zip(ring, counts):
        offset = (int(i) * _GOLDEN) % 1.0
        theta.append((np.arange(c) + offset) * (2.0 * math.pi / c))
        r.append(np.full(c, radius * (int(i) / N)))
    theta, r = np.concatenate(theta), np.concatenate(r)
    V = np.stack([r * np.cos(theta), r * np.sin(theta), np.zeros_like(r)], axis=1)

    ids = [np.arange(s, s + c, dtype=np.int64) for s, c in zip(start, counts)]
    k = np.arange(6)
    faces = [np.stack([np.zeros(6, dtype=np.int64), ids[0][k], ids[0][(k + 1) % 6]], axis=1)]
    for i in range(1, N):
        inner, outer = ids[i - 1], ids[i]
        # Walking the outer ring counter-clockwise, the inner ring is on the left.
        faces.append(_stitch(outer, theta[outer], inner, theta[inner], closed=True))
    return V, np.concatenate(faces).astype(np.int64)


def rectangle(width: float, height: float, edge: float) -> tuple[np.ndarray, np.ndarray]:
    """Flat rectangle in ``z = 0`` centred at the origin, rows of near-equilateral triangles.

    Rows are ``height / ny`` apart; every other row is shifted by half a spacing and closed by a
    vertex on each side edge, so the boundary is exactly the rectangle (the half triangles there have
    a 30-60-90 shape).

    Parameters
    ----------
    width, height : float
        Extent along ``x`` and ``y``.
    edge : float
        Target edge length (at most the smaller side).

    Returns
    -------
    V : (n, 3) float64
    F : (ny (2 nx + 1), 3) int64
        Normals ``+z``.
    """
    shape = "rectangle"
    width = _positive(shape, "width", width)
    height = _positive(shape, "height", height)
    edge = _positive(shape, "edge", edge)
    _edge_fits(shape, edge, min(width, height), "rectangle's smaller side")
    nx, ny = _rectangle_n(width, height, edge)
    _check_faces(shape, ny * (2 * nx + 1))

    even = width * (np.arange(nx + 1) / nx - 0.5)
    odd = np.concatenate([[-0.5 * width], width * ((np.arange(nx) + 0.5) / nx - 0.5), [0.5 * width]])
    xs = [even if j % 2 == 0 else odd for j in range(ny + 1)]
    sizes = np.array([len(x) for x in xs])
    start = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    x = np.concatenate(xs)
    y = np.repeat(height * (np.arange(ny + 1) / ny - 0.5), sizes)
    V = np.stack([x, y, np.zeros_like(x)], axis=1)
    faces = []
    for j in range(ny):
        lo = np.arange(start[j], start[j] + sizes[j], dtype=np.int64)
        hi = np.arange(start[j + 1], start[j + 1] + sizes[j + 1], dtype=np.int64)
        faces.append(_stitch(lo, x[lo], hi, x[hi], closed=False))  # +x along lo, hi on the left
    return V, np.concatenate(faces).astype(np.int64)


def cylinder(radius: float, height: float, edge: float) -> tuple[np.ndarray, np.ndarray]:
    """Open cylinder (no caps) around the ``z`` axis from ``z = 0`` to ``z = height``.

    ``nz + 1`` rings of ``k`` vertices each; odd rings are rotated by half a spacing so the triangles
    between rings are near equilateral.

    Parameters
    ----------
    radius, height : float
        Cylinder radius and length.
    edge : float
        Target edge length (at most the height and the diameter).

    Returns
    -------
    V : ((nz + 1) k, 3) float64
        Ring ``j`` is rows ``j k .. (j + 1) k - 1``.
    F : (2 k nz, 3) int64
        Outward oriented.
    """
    shape = "cylinder"
    radius = _positive(shape, "radius", radius)
    height = _positive(shape, "height", height)
    edge = _positive(shape, "edge", edge)
    _edge_fits(shape, edge, height, "cylinder's height")
    _edge_fits(shape, edge, 2.0 * radius, "cylinder's diameter")
    k, nz = _cylinder_n(radius, height, edge)
    _check_faces(shape, 2 * k * nz)

    j = np.repeat(np.arange(nz + 1), k)
    theta = (np.tile(np.arange(k, dtype=np.float64), nz + 1) + 0.5 * (j % 2)) * (2.0 * math.pi / k)
    z = height * (j / nz)
    V = np.stack([radius * np.cos(theta), radius * np.sin(theta), z], axis=1)
    ring = np.arange(k, dtype=np.int64)
    faces = []
    for r in range(nz):
        lo, hi = r * k + ring, (r + 1) * k + ring
        # Seen from outside, walking a ring counter-clockwise (about +z), the next ring is on the left.
        faces.append(_stitch(lo, theta[lo], hi, theta[hi], closed=True))
    return V, np.concatenate(faces).astype(np.int64)


def triangle(size: float, edge: float) -> tuple[np.ndarray, np.ndarray]:
    """Equilateral triangle of side ``size`` in ``z = 0``, split into ``n**2`` equal triangles.

    The centroid is at the origin, with one corner on ``+y``.

    Parameters
    ----------
    size : float
        Side length.
    edge : float
        Target edge length (at most ``size``).

    Returns
    -------
    V : ((n + 1)(n + 2) / 2, 3) float64
    F : (n**2, 3) int64
        Normals ``+z``.
    """
    shape = "triangle"
    size = _positive(shape, "size", size)
    edge = _positive(shape, "edge", edge)
    _edge_fits(shape, edge, size, "triangle's side")
    n = _count(size / edge)
    _check_faces(shape, n * n)
    h = size * math.sqrt(3.0) / 6.0  # inradius: centroid to each side
    corners = np.array([[-0.5 * size, -h, 0.0], [0.5 * size, -h, 0.0], [0.0, 2.0 * h, 0.0]])
    W, T = _triangle_grid(n)
    V = (W @ corners) / n
    return np.ascontiguousarray(V, dtype=np.float64), T


#: Shape name -> (builder, accepted parameters, required parameters).
_BUILDERS = {
    "icosphere": (icosphere, ("radius", "edge", "subdivisions", "frequency"), ("radius",)),
    "disc": (disc, ("radius", "edge"), ("radius", "edge")),
    "rectangle": (rectangle, ("width", "height", "edge"), ("width", "height", "edge")),
    "cylinder": (cylinder, ("radius", "height", "edge"), ("radius", "height", "edge")),
    "triangle": (triangle, ("size", "edge"), ("size", "edge")),
}
PRIMITIVES = tuple(_BUILDERS)


def make_primitive(shape: str, **params) -> tuple[np.ndarray, np.ndarray]:
    """Build the primitive called ``shape`` from keyword parameters.

    Parameters
    ----------
    shape : str
        One of :data:`PRIMITIVES`.
    **params
        The builder's parameters, e.g. ``radius=1.0, edge=0.05``.

    Returns
    -------
    V : (n, 3) float64
    F : (m, 3) int64

    Raises
    ------
    ValueError
        Unknown shape, unknown or missing parameter, non-positive size or edge, edge larger than
        the shape, more than :data:`MAX_FACES` faces.
    """
    if shape not in _BUILDERS:
        raise ValueError(f"unknown primitive {shape!r}; expected one of {', '.join(PRIMITIVES)}")
    builder, accepted, required = _BUILDERS[shape]
    unknown = [p for p in params if p not in accepted]
    if unknown:
        raise ValueError(
            f"{shape}: unknown parameter(s) {', '.join(sorted(unknown))}; "
            f"accepted: {', '.join(accepted)}"
        )
    missing = [p for p in required if p not in params]
    if missing:
        raise ValueError(f"{shape}: missing parameter(s) {', '.join(missing)}")
    return builder(**params)


# --------------------------------------------------------------------------------------------------
# Validation and loading
# --------------------------------------------------------------------------------------------------


def check_mesh(V: np.ndarray, F: np.ndarray, *, area_tol: float = 1e-10) -> None:
    """Raise :class:`~growcli.mesh.MeshError` unless ``(V, F)`` can be simulated.

    Checks, in this order, each naming the first offending element: array shapes and types,
    non-finite coordinates (vertex), face indices out of range (face), faces repeating a vertex
    (face), faces of near-zero area (face), duplicate faces with the same vertex set (both faces),
    unreferenced vertices (vertex), edges with more than two faces (edge, face count), inconsistent
    orientation (faces, edge), non-manifold vertices whose faces form several fans (vertex).

    Parameters
    ----------
    V : (n, 3) float
        Vertex positions.
    F : (m, 3) int
        Faces, ``m >= 1``.
    area_tol : float
        A face is degenerate if its area is at most ``area_tol`` times the mean face area.
    """
    V = np.asarray(V)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"vertices must have shape (n, 3), got {V.shape}")
    if F.ndim != 2 or F.shape[1] != 3:
        raise MeshError(f"faces must have shape (m, 3), got {F.shape}")
    if not (np.issubdtype(V.dtype, np.floating) or np.issubdtype(V.dtype, np.integer)):
        raise MeshError(f"vertices must be numbers, got dtype {V.dtype}")
    if not np.issubdtype(F.dtype, np.integer):
        raise MeshError(f"face indices must be integers, got dtype {F.dtype}")
    n, m = len(V), len(F)
    if m == 0:
        raise MeshError("mesh has no faces")

    bad = ~np.isfinite(V).all(axis=1)
    if bad.any():
        v = int(np.argmax(bad))
        raise MeshError(f"vertex {v} has a non-finite coordinate {tuple(V[v].tolist())}")

    out = ((F < 0) | (F >= n)).any(axis=1)
    if out.any():
        f = int(np.argmax(out))
        raise MeshError(
            f"face {f} {tuple(F[f].tolist())} refers to a vertex out of range "
            f"(valid indices are 0..{n - 1})"
        )
    F = F.astype(np.int64)
    V = V.astype(np.float64)

    rep = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    if rep.any():
        f = int(np.argmax(rep))
        raise MeshError(f"degenerate face {f} {tuple(F[f].tolist())} repeats a vertex")

    A = face_areas(V, F)
    mean = float(A.mean())
    if not np.isfinite(mean):  # squared coordinates past about 1e154 overflow
        raise MeshError(f"coordinates up to {np.abs(V).max():.3g} in size overflow the face areas; scale the mesh")
    small = A <= area_tol * mean
    if small.any():
        f = int(np.argmax(small))
        raise MeshError(
            f"degenerate face {f} {tuple(F[f].tolist())}: area {A[f]:.3g} is near zero "
            f"(mean face area {mean:.3g})"
        )

    S = np.sort(F, axis=1)
    order = np.lexsort((S[:, 2], S[:, 1], S[:, 0]))  # stable: equal rows keep face order
    same = np.zeros(m, dtype=bool)
    same[1:] = (S[order[1:]] == S[order[:-1]]).all(axis=1)
    if same.any():
        group_first = order[np.maximum.accumulate(np.where(same, 0, np.arange(m)))]
        dup = np.flatnonzero(same)
        p = dup[np.argmin(order[dup])]  # the lowest-numbered face that repeats an earlier one
        f0, f1 = int(group_first[p]), int(order[p])
        raise MeshError(f"duplicate faces {f0} and {f1} (both use vertices {tuple(S[f1].tolist())})")

    used = np.bincount(F.ravel(), minlength=n) > 0
    if not used.all():
        raise MeshError(f"vertex {int(np.argmin(used))} is not used by any face")

    topo = build_topology(F, n)  # non-manifold edges and inconsistent orientation

    # Fans: corners (face, vertex) linked across each interior edge, for both of its endpoints.
    # A vertex whose corners fall into more than one component is a pinch (bow tie) point.
    e = np.flatnonzero(topo.interior_edges)
    f0, f1 = topo.EF[e, 0], topo.EF[e, 1]
    rows, cols = [], []
    for end in (0, 1):
        v = topo.E[e, end][:, None]
        rows.append(3 * f0 + np.argmax(F[f0] == v, axis=1))
        cols.append(3 * f1 + np.argmax(F[f1] == v, axis=1))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * m, 3 * m))
    n_comp, label = connected_components(graph, directed=False)
    comp_vertex = np.empty(n_comp, dtype=np.int64)
    comp_vertex[label] = F.ravel()
    fans = np.bincount(comp_vertex, minlength=n)
    if (fans > 1).any():
        v = int(np.argmax(fans > 1))
        raise MeshError(
            f"non-manifold vertex {v}: its faces form {int(fans[v])} separate fans"
        )


def read_trimesh(path):
    """``trimesh.Trimesh`` of a mesh file, unprocessed (no merging, no reordering).

    The one place files become meshes: :func:`load_mesh` (simulation input) and
    :func:`growcli.output.meshfile.read_mesh` (outputs, with attributes) both start here.

    Raises
    ------
    FileNotFoundError
        If ``path`` is not a file.
    MeshError
        If trimesh cannot parse it or it holds no triangles; the message starts with the path.
    """
    import trimesh  # heavy import, only needed here

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such mesh file")
    try:
        loaded = trimesh.load(str(path), process=False)
        # Materials are dropped before a scene is flattened: only their UVs are used, and they
        # move to vertex_attributes["uv"].
        parts = loaded.geometry.values() if isinstance(loaded, trimesh.Scene) else [loaded]
        for g in parts:
            uv = getattr(getattr(g, "visual", None), "uv", None)
            if isinstance(g, trimesh.Trimesh) and uv is not None:
                g.visual = trimesh.visual.ColorVisuals(g)
                if len(uv) == len(g.vertices):
                    g.vertex_attributes["uv"] = np.asarray(uv, dtype=np.float64)
        mesh = loaded.to_mesh() if isinstance(loaded, trimesh.Scene) else loaded
    except Exception as exc:  # trimesh raises many types for malformed files
        raise MeshError(f"{path}: cannot read mesh: {exc}") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshError(f"{path}: the file holds no triangle mesh")
    return mesh


def _weld(V: np.ndarray, F: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge bit-equal vertices (first-occurrence order); a merged vertex whose copies disagree on
    their UV gets a NaN UV (a seam)."""
    keep, new = merge_equal_vertices(V)
    out_uv = uv[keep].copy()
    seam = np.zeros(len(keep), dtype=bool)
    np.logical_or.at(seam, new, np.any(uv != out_uv[new], axis=1))
    out_uv[seam] = np.nan
    return V[keep], new[F], out_uv


def load_mesh(path, uv: bool = False):
    """Read a triangle mesh with trimesh (no processing) and :func:`check_mesh` it.

    Files with UVs (OBJ ``vt``, PLY ``s, t``, glTF ``TEXCOORD_0``) store a vertex that has several UVs
    (on a seam of the UV map) as copies at the same position; they are welded back, or the surface
    would tear along the seam. Vertices at bit-equal positions are merged then, and those whose
    copies have different UVs get ``NaN`` UVs (the ``uv`` projection refuses such a map,
    :func:`growcli.paint.textures.uv_problem`).

    Parameters
    ----------
    path : str or os.PathLike
        Any format trimesh reads (PLY, OBJ, STL, GLB, ...); scenes are concatenated, polygons
        triangulated.
    uv : bool
        Also return the UVs.

    Returns
    -------
    V : (n, 3) float64
    F : (m, 3) int64
    uv : (n, 2) float64 or None
        Only with ``uv=True``; ``None`` when the file has none.

    Raises
    ------
    FileNotFoundError
        If ``path`` is not a file.
    MeshError
        If the file cannot be parsed, holds no triangles, or fails :func:`check_mesh`; the message
        starts with the path.
    """
    path = Path(path)
    mesh = read_trimesh(path)
    V = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
    F = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    tex = mesh.vertex_attributes.get("uv")
    if tex is not None:
        tex = np.asarray(tex, dtype=np.float64)
        if tex.shape != (len(V), 2) or not np.isfinite(tex).all():
            raise MeshError(f"{path}: the UVs are malformed (expected ({len(V)}, 2) finite numbers, "
                            f"got shape {tex.shape})")
        V, F, tex = _weld(V, F, tex)
    try:
        check_mesh(V, F)
    except MeshError as exc:
        raise MeshError(f"{path}: {exc}") from None
    return (V, F, tex) if uv else (V, F)


def primitive_uv(shape: str, V: np.ndarray, **params) -> np.ndarray | None:
    """Natural UVs ``(n, 2)`` of a primitive's vertices ``V`` (built with ``params``), or ``None``.

    ``disc``, ``rectangle``, ``triangle``: planar, the shape's bounding square / rectangle mapped onto
    ``[0, 1]²`` (``u`` along ``+x``, ``v`` along ``+y``); seam-free, so remeshing interpolates them
    exactly. ``cylinder``: ``u`` the azimuth from ``+x`` (one turn = 1, in ``[0, 1)``), ``v = z /
    height``; ``u`` jumps from ~1 back to 0 across the ``+x`` side (exact at the vertices, where
    textures are sampled). ``icosphere``: none (no UV map of a sphere is free of seams and poles;
    the ``spherical`` projection serves it).
    """
    V = np.asarray(V, dtype=np.float64)
    if shape == "disc":
        r = params.get("radius", 1.0)
        return np.stack([V[:, 0] / (2 * r) + 0.5, V[:, 1] / (2 * r) + 0.5], axis=1)
    if shape == "rectangle":
        return np.stack([V[:, 0] / params["width"] + 0.5, V[:, 1] / params["height"] + 0.5], axis=1)
    if shape == "triangle":
        size = params["size"]
        h = size * math.sqrt(3.0) / 6.0  # inradius: the base is at y = -h, the top corner at 2h
        return np.stack([V[:, 0] / size + 0.5, (V[:, 1] + h) / (3.0 * h)], axis=1)
    if shape == "cylinder":
        u = np.mod(np.arctan2(V[:, 1], V[:, 0]), 2.0 * math.pi) / (2.0 * math.pi)
        return np.stack([np.where(u >= 1.0, 0.0, u), V[:, 2] / params["height"]], axis=1)
    return None
