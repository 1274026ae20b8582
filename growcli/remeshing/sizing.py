"""Sizing field of adaptive remeshing: a target edge length per vertex from curvature and growth rate.

Where the surface bends, an edge should turn the normal by at most a fixed angle ``turning``, so the
target is ``turning / κ`` with ``κ`` the largest curvature at the vertex (current shape, or the rest
curvature the shape is being driven to, whichever is larger). Where the rest state grows fast the
surface is about to buckle before it has curved, so the target also falls with the growth rate:
geometrically from ``edge`` (not growing) to ``min_edge`` (growing at ``growth_rate`` per unit time or
faster). That refinement is for a band that has not curved yet: once it has buckled, its waves'
curvature sizes it, so the growth term can be limited to flat vertices (:func:`flatness`: full where
the surface is flat, none where the curvature term already asks for less than ``edge``) and a band
that keeps growing after it buckled coarsens to what its waves need. The field is clamped to
``[min_edge, edge]`` and graded: sizes of the two ends of an edge differ by at most the factor
``grading``, so refinement fades out over a few rings instead of leaving slivers between fine and
coarse triangles.

Pure array functions; :func:`growcli.remeshing.remesh.remesh` takes the result as its per-vertex ``target``.
"""

from __future__ import annotations

import numpy as np

from ..mechanics.membrane import rest_layout
from ..mechanics.shell import form_tensor
from ..mesh import Topology, face_areas, face_normals


def edge_curvature(V: np.ndarray, topo: Topology) -> np.ndarray:
    """Normal curvature across each interior edge: its dihedral angle over the distance it bends across.

    A cylinder of radius ``r`` meshed with an edge along its axis has dihedral ``θ`` across the
    distance ``(h0 + h1) / 3`` between the two face centroids (``h`` the faces' heights over the edge),
    so ``κ = 3 θ |e| / (2 (A0 + A1))`` gives ``1 / r``.

    Parameters
    ----------
    V : (n, 3) float64
    topo : Topology

    Returns
    -------
    (k,) float64
        ``>= 0``; 0 on boundary edges.
    """
    E, EF = topo.E, topo.EF
    out = np.zeros(len(E))
    inner = np.flatnonzero((EF[:, 0] >= 0) & (EF[:, 1] >= 0))
    if not len(inner):
        return out
    N = face_normals(V, topo.F, unit=True)
    A = face_areas(V, topo.F)
    n0, n1 = N[EF[inner, 0]], N[EF[inner, 1]]
    theta = np.arctan2(np.linalg.norm(np.cross(n0, n1), axis=1), np.einsum("ij,ij->i", n0, n1))
    length = np.linalg.norm(V[E[inner, 1]] - V[E[inner, 0]], axis=1)
    area = A[EF[inner, 0]] + A[EF[inner, 1]]
    out[inner] = np.divide(3.0 * theta * length, 2.0 * area, out=np.zeros(len(inner)), where=area > 0)
    return out


def vertex_curvature(V: np.ndarray, topo: Topology) -> np.ndarray:
    """Largest :func:`edge_curvature` over each vertex's edges, ``(n,) float64`` (an estimate of ``|κ_max|``)."""
    k = edge_curvature(V, topo)
    out = np.zeros(topo.n_vertices)
    np.maximum.at(out, topo.E[:, 0], k)
    np.maximum.at(out, topo.E[:, 1], k)
    return out


def rest_curvature(topo: Topology, rest_len: np.ndarray, rest_b: np.ndarray) -> np.ndarray:
    """Largest absolute principal rest curvature per vertex, over its faces, ``(n,) float64``.

    A face's principal rest curvatures are the eigenvalues of its rest second fundamental form
    ``b̄`` in an orthonormal frame of its rest metric: :func:`growcli.mechanics.shell.form_tensor` on
    the face's rest layout (isometric to ``ā``), as the shell bending reads it. An isotropic
    ``b̄ = H̄ ā`` gives ``|H̄|``.

    Parameters
    ----------
    topo : Topology
    rest_len : (k,) float64
    rest_b : (m, 3) float64
        ``q̄_i = b̄(ē_i, ē_i)`` per face (:mod:`growcli.mechanics.shell`).
    """
    out = np.zeros(topo.n_vertices)
    if not len(topo.F):
        return out
    P = rest_layout(np.asarray(rest_len, dtype=np.float64)[topo.FE])[0]
    B = form_tensor(P, np.asarray(rest_b, dtype=np.float64))
    kf = np.abs(np.linalg.eigvalsh(0.5 * (B + np.swapaxes(B, 1, 2)))).max(axis=1)
    for i in range(3):
        np.maximum.at(out, topo.F[:, i], kf)
    return out


def flatness(kappa: np.ndarray, *, edge: float, turning: float) -> np.ndarray:
    """How far from buckled each vertex is, ``(n,) float64`` in ``[0, 1]``: ``1 − κ edge / turning``.

    1 where the surface is flat; 0 once its curvature ``κ : (n,)`` (the current shape's) asks the
    curvature term for a target below ``edge``, i.e. once it has curved enough for that term to
    resolve it.
    """
    return np.clip(1.0 - np.asarray(kappa, dtype=np.float64) * edge / turning, 0.0, 1.0)


def growth_rate(logM: np.ndarray) -> np.ndarray:
    """Largest absolute principal rate of a growth field, ``(n,) float64`` per unit time.

    Parameters
    ----------
    logM : (n, 3, 3) float64
        Symmetric logarithmic growth per unit time (:mod:`growcli.growth`).
    """
    logM = np.asarray(logM, dtype=np.float64)
    return np.abs(np.linalg.eigvalsh(0.5 * (logM + np.swapaxes(logM, 1, 2)))).max(axis=1)


def grade(size: np.ndarray, E: np.ndarray, factor: float) -> np.ndarray:
    """Smallest field ``<= size`` whose values at the ends of every edge differ by at most ``factor``.

    Each sweep lowers every vertex to ``factor`` times its smallest neighbour; a vertex's final value
    is ``min over u of size[u] · factor^(ring distance)``, reached once no sweep changes anything.

    Parameters
    ----------
    size : (n,) float64
        ``> 0``.
    E : (k, 2) int
    factor : float
        ``> 1``.

    Returns
    -------
    (n,) float64
    """
    if not factor > 1.0:
        raise ValueError(f"grading factor must be > 1, got {factor}")
    h = np.array(size, dtype=np.float64)
    a, b = E[:, 0], E[:, 1]
    # at most log(max/min)/log(factor) + 1 sweeps change anything: further rings are past the max
    sweeps = int(np.ceil(np.log(max(h.max() / h.min(), 1.0)) / np.log(factor))) + 2 if len(h) else 0
    for _ in range(sweeps):
        lim = np.full_like(h, np.inf)
        np.minimum.at(lim, a, h[b] * factor)
        np.minimum.at(lim, b, h[a] * factor)
        new = np.minimum(h, lim)
        if np.array_equal(new, h):
            break
        h = new
    return h


def sizing_field(
    kappa: np.ndarray,
    rate: np.ndarray | None,
    E: np.ndarray,
    *,
    edge: float,
    min_edge: float,
    turning: float,
    grading: float,
    growth_rate: float | None = None,
    flat: np.ndarray | None = None,
) -> np.ndarray:
    """Target edge length per vertex.

    Parameters
    ----------
    kappa : (n,) float64
        Largest curvature per vertex (``>= 0``).
    rate : (n,) float64 or None
        Growth rate per unit time (:func:`growth_rate`); None: no growth term.
    E : (k, 2) int
        Edges, for the grading.
    edge, min_edge : float
        Bounds: flat, still regions get ``edge``, nothing goes below ``min_edge``.
    turning : float
        Largest normal turn per edge (radians): target ``turning / κ``.
    grading : float
        Largest ratio of the targets at the two ends of an edge (``> 1``).
    growth_rate : float, optional
        Rate at which the target reaches ``min_edge`` (geometric in between from ``edge`` at rate 0).
    flat : (n,) float64, optional
        :func:`flatness` in ``[0, 1]``: scales the growth term's exponent, so it refines only where
        the surface has not curved yet. None: everywhere.

    Returns
    -------
    (n,) float64
        In ``[min_edge, edge]``.
    """
    if not 0 < min_edge <= edge:
        raise ValueError(f"sizing: need 0 < min_edge <= edge, got {min_edge}, {edge}")
    kappa = np.asarray(kappa, dtype=np.float64)
    with np.errstate(divide="ignore"):
        h = np.where(kappa > 0, turning / np.maximum(kappa, 1e-300), np.inf)
    if rate is not None and growth_rate is not None:
        s = np.clip(np.asarray(rate, dtype=np.float64) / growth_rate, 0.0, 1.0)
        if flat is not None:
            s = s * np.clip(np.asarray(flat, dtype=np.float64), 0.0, 1.0)
        h = np.minimum(h, edge * (min_edge / edge) ** s)
    h = np.clip(h, min_edge, edge)
    return grade(h, E, grading)
