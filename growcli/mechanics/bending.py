"""Bending energies built on signed dihedral angles.

Two forms share one reference state, the rest mean curvature ``H̄ : (n,)``:

- ``mean_curvature`` (the paper's): ``E = 2D Σ_v Ā_v (H_v − H̄_v)²`` with
  ``H_v = Σ_{e∋v} θ_e |ē| / (4 Ā_v)``;
- ``hinge`` (Discrete Shells): ``E = (3/2) D Σ_e (θ_e − θ̄_e)² |ē|² / Ā_e``, where the rest angle
  ``θ̄_e = ½(H̄_p + H̄_q) · 2Ā_e / (3|ē|)`` is the dihedral angle a surface of mean curvature ``H̄``
  makes across the edge.

``|ē|`` are rest lengths, ``Ā_e`` the rest area of the two triangles at edge ``e`` and
``Ā_v = Σ_{e∋v} Ā_e / 6`` (a third of the incident faces' area for an interior vertex; at a boundary
vertex only hinges count, so an open cylinder's rim has the right curvature). With these choices
``Σ_{e∋v} θ̄_e |ē| / (4Ā_v) = H̄_v`` exactly for uniform ``H̄``, and both forms equal the continuum
``2D ∫ H²`` on a sphere, so switching forms does not change the stiffness scale. Evaluating ``H`` with
rest lengths (which the membrane keeps close to current ones) makes both energies quadratic in the
angles, with exact and cheap gradients. ``D = E t³ / (12 (1 − ν²))``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..mesh import Topology, rest_triangle_areas

FORMS = ("hinge", "mean_curvature")


def bending_stiffness(young: float, poisson: float, thickness: float) -> float:
    """Plate bending stiffness ``D = E t³ / (12 (1 − ν²))``."""
    return young * thickness**3 / (12.0 * (1.0 - poisson**2))


@dataclass(frozen=True)
class BendingParams:
    """Constants of the bending energy for one rest state.

    Attributes
    ----------
    form : str
        ``"hinge"`` or ``"mean_curvature"``.
    hinges : (h, 4) int64
        ``[p, q, a, b]`` per interior edge: the edge ``p -> q`` as traversed by the face ``(p, q, a)``,
        and ``b`` the vertex opposite in the other face ``(q, p, b)``.
    weight : (h,) float64
        Hinge: ``3 D |ē|² / Ā_e`` (the energy is ``½ Σ weight (θ − θ̄)²``). Mean curvature:
        ``|ē| / (4 Ā_v)`` is folded into ``vcoef`` instead and ``weight = |ē| / 4``.
    theta_bar : (h,) float64
        Rest dihedral angles (hinge form).
    hinge_area : (n,) float64
        ``Ā_v``.
    rest_H : (n,) float64
    D : float
    """

    form: str
    hinges: np.ndarray
    weight: np.ndarray
    theta_bar: np.ndarray
    hinge_area: np.ndarray
    rest_H: np.ndarray
    D: float


def hinge_table(topo: Topology) -> tuple[np.ndarray, np.ndarray]:
    """``(hinges (h, 4) int64, edge ids (h,) int64)`` of the interior edges of ``topo``."""
    ids = np.flatnonzero(topo.interior_edges)
    H4 = np.stack([topo.E[ids, 0], topo.E[ids, 1], topo.EO[ids, 0], topo.EO[ids, 1]], axis=1)
    return np.ascontiguousarray(H4, dtype=np.int64), ids


def hinge_rest_geometry(topo: Topology, rest_len: np.ndarray):
    """Rest quantities shared by both forms.

    Returns
    -------
    hinges : (h, 4) int64
    ebar : (h,) float64
        Rest lengths of the hinge edges.
    Ae : (h,) float64
        Rest area of the two triangles of each hinge.
    Av : (n,) float64
        Hinge vertex areas ``Σ_{e∋v} Ā_e / 6``.
    """
    hinges, ids = hinge_table(topo)
    At = rest_triangle_areas(rest_len, topo.FE)
    Ae = At[topo.EF[ids, 0]] + At[topo.EF[ids, 1]]
    Av = np.bincount(hinges[:, 0], Ae / 6.0, topo.n_vertices) + np.bincount(hinges[:, 1], Ae / 6.0, topo.n_vertices)
    return hinges, rest_len[ids], Ae, Av


def prepare(topo: Topology, rest_len: np.ndarray, rest_H: np.ndarray, young: float, poisson: float,
            thickness: float, form: str = "hinge", stiffness: np.ndarray | None = None) -> BendingParams:
    """Build the bending constants for a rest state.

    Parameters
    ----------
    topo : Topology
    rest_len : (k,) float64
    rest_H : (n,) float64
    young, poisson, thickness : float
    form : {"hinge", "mean_curvature"}
    stiffness : (n,) float64, optional
        Per-vertex stiffness multiplier (rigid painted regions); a hinge takes the mean of its ends.
    """
    if form not in FORMS:
        raise ValueError(f"unknown bending form {form!r} (expected one of {', '.join(FORMS)})")
    D = bending_stiffness(young, poisson, thickness)
    hinges, ebar, Ae, Av = hinge_rest_geometry(topo, rest_len)
    Ae_safe = np.maximum(Ae, 1e-300)
    mult = 1.0 if stiffness is None else 0.5 * (stiffness[hinges[:, 0]] + stiffness[hinges[:, 1]])
    if form == "hinge":
        weight = 3.0 * D * ebar**2 / Ae_safe * mult
        theta_bar = 0.5 * (rest_H[hinges[:, 0]] + rest_H[hinges[:, 1]]) * 2.0 * Ae / (3.0 * np.maximum(ebar, 1e-300))
    else:
        weight = ebar / 4.0 * mult
        theta_bar = np.zeros(len(hinges))
    return BendingParams(form=form, hinges=hinges, weight=np.ascontiguousarray(weight),
                         theta_bar=np.ascontiguousarray(theta_bar), hinge_area=Av,
                         rest_H=np.asarray(rest_H, dtype=np.float64), D=D)


@nb.njit(cache=True, inline="always")
def _hinge_geometry(V, p, q, a, b):
    """Signed dihedral angle and the pieces of its gradient (Bridson et al. 2003)."""
    ex = V[q, 0] - V[p, 0]; ey = V[q, 1] - V[p, 1]; ez = V[q, 2] - V[p, 2]
    ax = V[a, 0] - V[p, 0]; ay = V[a, 1] - V[p, 1]; az = V[a, 2] - V[p, 2]
    bx = V[b, 0] - V[p, 0]; by = V[b, 1] - V[p, 1]; bz = V[b, 2] - V[p, 2]
    # n0 = e x a (face p,q,a), n1 = b x e (face q,p,b); both outward for a consistently oriented mesh
    n0x = ey * az - ez * ay; n0y = ez * ax - ex * az; n0z = ex * ay - ey * ax
    n1x = by * ez - bz * ey; n1y = bz * ex - bx * ez; n1z = bx * ey - by * ex
    el2 = ex * ex + ey * ey + ez * ez
    el = np.sqrt(el2)
    n0sq = n0x * n0x + n0y * n0y + n0z * n0z
    n1sq = n1x * n1x + n1y * n1y + n1z * n1z
    # sin θ ∝ (n0 x n1)·e, cos θ ∝ n0·n1: θ > 0 where the surface turns away from its normal (convex)
    cx = n0y * n1z - n0z * n1y; cy = n0z * n1x - n0x * n1z; cz = n0x * n1y - n0y * n1x
    sin_t = (cx * ex + cy * ey + cz * ez) / el
    cos_t = n0x * n1x + n0y * n1y + n0z * n1z
    theta = np.arctan2(sin_t, cos_t)
    # projections of the opposite vertices on the edge, as fractions of |e|
    ta = (ax * ex + ay * ey + az * ez) / el2
    tb = (bx * ex + by * ey + bz * ez) / el2
    w0 = el / n0sq
    w1 = el / n1sq
    return theta, n0x, n0y, n0z, n1x, n1y, n1z, w0, w1, ta, tb


@nb.njit(cache=True, inline="always")
def _add_dtheta(G, p, q, a, b, c, n0x, n0y, n0z, n1x, n1y, n1z, w0, w1, ta, tb):
    """G += c ∇θ for one hinge."""
    ga = -c * w0
    gb = -c * w1
    # translation invariance splits the opposite vertices' terms between p and q by projection
    gp0 = -(1.0 - ta) * ga
    gp1 = -(1.0 - tb) * gb
    gq0 = -ta * ga
    gq1 = -tb * gb
    G[a, 0] += ga * n0x; G[a, 1] += ga * n0y; G[a, 2] += ga * n0z
    G[b, 0] += gb * n1x; G[b, 1] += gb * n1y; G[b, 2] += gb * n1z
    G[p, 0] += gp0 * n0x + gp1 * n1x; G[p, 1] += gp0 * n0y + gp1 * n1y; G[p, 2] += gp0 * n0z + gp1 * n1z
    G[q, 0] += gq0 * n0x + gq1 * n1x; G[q, 1] += gq0 * n0y + gq1 * n1y; G[q, 2] += gq0 * n0z + gq1 * n1z


@nb.njit(cache=True)
def _hinge_kernel(V, H4, weight, theta_bar, G):
    E = 0.0
    for h in range(H4.shape[0]):
        p, q, a, b = H4[h, 0], H4[h, 1], H4[h, 2], H4[h, 3]
        theta, n0x, n0y, n0z, n1x, n1y, n1z, w0, w1, ta, tb = _hinge_geometry(V, p, q, a, b)
        d = theta - theta_bar[h]
        E += 0.5 * weight[h] * d * d
        _add_dtheta(G, p, q, a, b, weight[h] * d, n0x, n0y, n0z, n1x, n1y, n1z, w0, w1, ta, tb)
    return E


@nb.njit(cache=True)
def _angles_kernel(V, H4, out):
    for h in range(H4.shape[0]):
        out[h] = _hinge_geometry(V, H4[h, 0], H4[h, 1], H4[h, 2], H4[h, 3])[0]


@nb.njit(cache=True)
def _mean_curvature_kernel(V, H4, weight, Av, rest_H, D, G):
    n = Av.shape[0]
    S = np.zeros(n)
    for h in range(H4.shape[0]):
        theta = _hinge_geometry(V, H4[h, 0], H4[h, 1], H4[h, 2], H4[h, 3])[0]
        S[H4[h, 0]] += weight[h] * theta
        S[H4[h, 1]] += weight[h] * theta
    # r_v = H_v − H̄_v with H_v = S_v / Ā_v; E = 2D Σ Ā_v r_v²
    E = 0.0
    for v in range(n):
        if Av[v] > 0.0:
            S[v] = S[v] / Av[v] - rest_H[v]
            E += 2.0 * D * Av[v] * S[v] * S[v]
        else:
            S[v] = 0.0
    for h in range(H4.shape[0]):
        p, q, a, b = H4[h, 0], H4[h, 1], H4[h, 2], H4[h, 3]
        theta, n0x, n0y, n0z, n1x, n1y, n1z, w0, w1, ta, tb = _hinge_geometry(V, p, q, a, b)
        c = 4.0 * D * weight[h] * (S[p] + S[q])
        _add_dtheta(G, p, q, a, b, c, n0x, n0y, n0z, n1x, n1y, n1z, w0, w1, ta, tb)
    return E


def dihedral_angles(V: np.ndarray, hinges: np.ndarray) -> np.ndarray:
    """``(h,) float64`` signed dihedral angles (positive where convex w.r.t. the face normals)."""
    out = np.empty(len(hinges))
    _angles_kernel(np.ascontiguousarray(V, dtype=np.float64), hinges, out)
    return out


def mean_curvature(V: np.ndarray, topo: Topology, rest_len: np.ndarray) -> np.ndarray:
    """``(n,) float64`` discrete mean curvature ``Σ θ_e |ē| / (4 Ā_v)`` (rest lengths and areas).

    With ``rest_len`` the current lengths this measures the rest curvature of an initial mesh.
    """
    hinges, ebar, _, Av = hinge_rest_geometry(topo, rest_len)
    theta = dihedral_angles(V, hinges)
    S = np.bincount(hinges[:, 0], theta * ebar / 4.0, topo.n_vertices) + np.bincount(
        hinges[:, 1], theta * ebar / 4.0, topo.n_vertices)
    return np.divide(S, Av, out=np.zeros_like(S), where=Av > 0)


def energy(V: np.ndarray, params: BendingParams, G: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """Bending energy and its gradient (added into ``G`` when given).

    Parameters
    ----------
    V : (n, 3) float64
    params : BendingParams
    G : (n, 3) float64, optional
    """
    if G is None:
        G = np.zeros_like(V)
    if params.form == "hinge":
        E = _hinge_kernel(V, params.hinges, params.weight, params.theta_bar, G)
    else:
        E = _mean_curvature_kernel(V, params.hinges, params.weight, params.hinge_area, params.rest_H, params.D, G)
    return E, G


def hinge_energy_numpy(V: np.ndarray, params: BendingParams) -> tuple[float, np.ndarray]:
    """The hinge energy in plain vectorised numpy: the benchmark's baseline and a test oracle."""
    p, q, a, b = params.hinges.T
    e = V[q] - V[p]
    ea = V[a] - V[p]
    eb = V[b] - V[p]
    n0 = np.cross(e, ea)
    n1 = np.cross(eb, e)
    el2 = np.einsum("ij,ij->i", e, e)
    el = np.sqrt(el2)
    n0sq = np.einsum("ij,ij->i", n0, n0)
    n1sq = np.einsum("ij,ij->i", n1, n1)
    sin_t = np.einsum("ij,ij->i", np.cross(n0, n1), e) / el
    cos_t = np.einsum("ij,ij->i", n0, n1)
    theta = np.arctan2(sin_t, cos_t)
    d = theta - params.theta_bar
    E = 0.5 * float(np.sum(params.weight * d * d))
    c = params.weight * d
    ta = np.einsum("ij,ij->i", ea, e) / el2
    tb = np.einsum("ij,ij->i", eb, e) / el2
    ga = (-c * el / n0sq)[:, None] * n0
    gb = (-c * el / n1sq)[:, None] * n1
    G = np.zeros_like(V)
    np.add.at(G, a, ga)
    np.add.at(G, b, gb)
    np.add.at(G, p, -(1.0 - ta)[:, None] * ga - (1.0 - tb)[:, None] * gb)
    np.add.at(G, q, -ta[:, None] * ga - tb[:, None] * gb)
    return E, G
