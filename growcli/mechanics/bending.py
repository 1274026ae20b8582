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
from .term import EnergyTerm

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


# atan(t)/t = P(t²) on |t| <= tan(π/8): the degree-9 Chebyshev interpolant in u = t² of
# atan(√u)/√u (numpy.polynomial.Chebyshev.interpolate, converted to the power basis). A polynomial,
# unlike a libm call, lets LLVM vectorise the hinge loop; tests/test_energies.py bounds its error
# (< 1e-15 on the reduced range, < 2e-15 rad for atan2 overall).
ATAN_P = (1.0000000000000002, -0.3333333333329829, 0.19999999986905082, -0.14285713037727155,
           0.1111105729264439, -0.09089635745239827, 0.07674293373806314, -0.06508962196078655,
           0.05030301131043289, -0.025345761550124208)
TAN_PI_8 = 0.41421356237309503


@nb.njit(cache=True, fastmath={"contract", "arcp"}, error_model="numpy", inline="always")
def fast_atan2(y, x):
    """``atan2(y, x)`` from a polynomial; branch-free enough to vectorise."""
    ax = abs(x)
    ay = abs(y)
    num = min(ax, ay)
    den = max(ax, ay)
    t = 0.0 if den == 0.0 else num / den
    big = t > TAN_PI_8
    t = (t - 1.0) / (t + 1.0) if big else t
    u = t * t
    P = ATAN_P[9]
    P = P * u + ATAN_P[8]
    P = P * u + ATAN_P[7]
    P = P * u + ATAN_P[6]
    P = P * u + ATAN_P[5]
    P = P * u + ATAN_P[4]
    P = P * u + ATAN_P[3]
    P = P * u + ATAN_P[2]
    P = P * u + ATAN_P[1]
    P = P * u + ATAN_P[0]
    r = t * P + (0.7853981633974483 if big else 0.0)
    r = 1.5707963267948966 - r if ay > ax else r
    r = 3.141592653589793 - r if x < 0.0 else r
    r = -r if y < 0.0 else r
    return r + 0.0 * (x + y)  # min/max drop NaNs: this puts them back (inf too)


# Hinges are processed in chunks: gather the chunk's edge vectors into contiguous rows, compute
# angles and gradients in a loop LLVM vectorises (it cannot across scattered indices), then
# scatter. 3x faster than one fused scalar loop on a 100k-face mesh.
_CHUNK = 256
MODE_HINGE, MODE_COEF, MODE_ANGLES = 0, 1, 2


@nb.njit(cache=True, fastmath={"contract", "arcp"}, error_model="numpy")
def _chunk_angles(X, theta, C, m):
    """Angles and gradient pieces for ``m`` gathered hinges.

    ``X`` rows: edge ``e = q − p``, ``a − p``, ``b − p`` (9 rows). ``C`` rows: ``∇_a θ`` (3),
    ``∇_b θ`` (3), ``t_a``, ``t_b`` (projections of the opposite vertices on the edge, which split
    their gradients between the edge ends by translation invariance; Bridson et al. 2003).
    """
    for h in range(m):
        ex = X[0, h]; ey = X[1, h]; ez = X[2, h]
        ax = X[3, h]; ay = X[4, h]; az = X[5, h]
        bx = X[6, h]; by = X[7, h]; bz = X[8, h]
        # n0 = e x a (face p,q,a), n1 = b x e (face q,p,b): both face normals of an oriented mesh
        n0x = ey * az - ez * ay; n0y = ez * ax - ex * az; n0z = ex * ay - ey * ax
        n1x = by * ez - bz * ey; n1y = bz * ex - bx * ez; n1z = bx * ey - by * ex
        el2 = ex * ex + ey * ey + ez * ez
        inv_el2 = 1.0 / el2
        el = np.sqrt(el2)
        # θ > 0 where the surface turns away from its normal (convex)
        cx = n0y * n1z - n0z * n1y; cy = n0z * n1x - n0x * n1z; cz = n0x * n1y - n0y * n1x
        theta[h] = fast_atan2((cx * ex + cy * ey + cz * ez) * el * inv_el2, n0x * n1x + n0y * n1y + n0z * n1z)
        w0 = -el / (n0x * n0x + n0y * n0y + n0z * n0z)
        w1 = -el / (n1x * n1x + n1y * n1y + n1z * n1z)
        C[0, h] = w0 * n0x; C[1, h] = w0 * n0y; C[2, h] = w0 * n0z
        C[3, h] = w1 * n1x; C[4, h] = w1 * n1y; C[5, h] = w1 * n1z
        C[6, h] = (ax * ex + ay * ey + az * ez) * inv_el2
        C[7, h] = (bx * ex + by * ey + bz * ez) * inv_el2


@nb.njit(cache=True, error_model="numpy")
def _bend_kernel(V, H4, mode, weight, theta_bar, coef, theta_out, G):
    """One pass over all hinges.

    ``mode``: ``MODE_HINGE`` returns ``½ Σ weight (θ − θ̄)²`` and adds its gradient to ``G``;
    ``MODE_COEF`` adds ``Σ coef ∇θ`` to ``G``; ``MODE_ANGLES`` only fills ``theta_out``.
    """
    X = np.empty((9, _CHUNK))
    C = np.empty((8, _CHUNK))
    theta = np.empty(_CHUNK)
    E = 0.0
    nh = H4.shape[0]
    for start in range(0, nh, _CHUNK):
        m = min(_CHUNK, nh - start)
        for i in range(m):
            h = start + i
            p, q, a, b = H4[h, 0], H4[h, 1], H4[h, 2], H4[h, 3]
            for k in range(3):
                X[k, i] = V[q, k] - V[p, k]
                X[3 + k, i] = V[a, k] - V[p, k]
                X[6 + k, i] = V[b, k] - V[p, k]
        _chunk_angles(X, theta, C, m)
        if mode == MODE_ANGLES:
            theta_out[start:start + m] = theta[:m]
            continue
        for i in range(m):
            h = start + i
            if mode == MODE_HINGE:
                d = theta[i] - theta_bar[h]
                c = weight[h] * d
                E += 0.5 * c * d
            else:
                c = coef[h]
            p, q, a, b = H4[h, 0], H4[h, 1], H4[h, 2], H4[h, 3]
            ta = C[6, i]
            tb = C[7, i]
            for k in range(3):
                da = c * C[k, i]
                db = c * C[3 + k, i]
                G[a, k] += da
                G[b, k] += db
                G[p, k] -= (1.0 - ta) * da + (1.0 - tb) * db
                G[q, k] -= ta * da + tb * db
    return E


_EMPTY = np.zeros(0)
_EMPTY_G = np.zeros((0, 3))


def dihedral_angles(V: np.ndarray, hinges: np.ndarray) -> np.ndarray:
    """``(h,) float64`` signed dihedral angles (positive where convex w.r.t. the face normals)."""
    theta = np.empty(len(hinges))
    _bend_kernel(np.ascontiguousarray(V, dtype=np.float64), hinges, MODE_ANGLES, _EMPTY, _EMPTY, _EMPTY,
                 theta, _EMPTY_G)
    return theta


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
        E = _bend_kernel(V, params.hinges, MODE_HINGE, params.weight, params.theta_bar, _EMPTY, _EMPTY, G)
        return E, G
    theta = dihedral_angles(V, params.hinges)
    n = len(params.hinge_area)
    H4 = params.hinges
    wt = params.weight * theta
    S = np.bincount(H4[:, 0], wt, n) + np.bincount(H4[:, 1], wt, n)
    Av = params.hinge_area
    r = np.divide(S, Av, out=np.zeros(n), where=Av > 0) - np.where(Av > 0, params.rest_H, 0.0)
    E = 2.0 * params.D * float(np.dot(Av, r * r))
    coef = 4.0 * params.D * params.weight * (r[H4[:, 0]] + r[H4[:, 1]])
    _bend_kernel(V, H4, MODE_COEF, _EMPTY, _EMPTY, coef, _EMPTY, G)
    return E, G


def _hinge_pieces(V: np.ndarray, hinges: np.ndarray):
    """``θ (h,)``, the wings' gradients ``∇_a θ, ∇_b θ (h, 3)`` and the wings' projections
    ``t_a, t_b (h, 1)`` on the edge, which split their gradients between the edge's ends."""
    p, q, a, b = hinges.T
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
    ta = (np.einsum("ij,ij->i", ea, e) / el2)[:, None]
    tb = (np.einsum("ij,ij->i", eb, e) / el2)[:, None]
    ga = (-el / n0sq)[:, None] * n0
    gb = (-el / n1sq)[:, None] * n1
    return theta, ga, gb, ta, tb


def hinge_angle_gradients(V: np.ndarray, hinges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dihedral angles and their gradients in plain numpy.

    Parameters
    ----------
    V : (n, 3) float64
    hinges : (h, 4) int64
        ``[p, q, a, b]`` as in :class:`BendingParams`.

    Returns
    -------
    theta : (h,) float64
    grad : (h, 4, 3) float64
        ``∂θ/∂x`` of the hinge's vertices ``p, q, a, b``.
    """
    theta, ga, gb, ta, tb = _hinge_pieces(V, hinges)
    return theta, np.stack([-(1.0 - ta) * ga - (1.0 - tb) * gb, -ta * ga - tb * gb, ga, gb], axis=1)


def hinge_energy_numpy(V: np.ndarray, params: BendingParams) -> tuple[float, np.ndarray]:
    """The hinge energy in plain vectorised numpy: the benchmark's baseline and a test oracle."""
    theta, ga, gb, ta, tb = _hinge_pieces(V, params.hinges)
    d = theta - params.theta_bar
    E = 0.5 * float(np.sum(params.weight * d * d))
    c = (params.weight * d)[:, None]
    ga, gb = c * ga, c * gb
    p, q, a, b = params.hinges.T
    G = np.zeros_like(V)
    np.add.at(G, a, ga)
    np.add.at(G, b, gb)
    np.add.at(G, p, -(1.0 - ta) * ga - (1.0 - tb) * gb)
    np.add.at(G, q, -ta * ga - tb * gb)
    return E, G


class BendingTerm(EnergyTerm):
    """The bending energy of ``Objective.bending``: the shell form (growcli/mechanics/shell.py) or a
    dihedral-angle form of this module."""

    name = "bending"

    def __init__(self, params):
        from . import shell

        self.params = params
        self._energy = shell.energy if isinstance(params, shell.ShellParams) else energy

    @classmethod
    def build(cls, obj):
        return cls(obj.bending)

    def energy(self, V, G):
        return self._energy(V, self.params, G)[0]
