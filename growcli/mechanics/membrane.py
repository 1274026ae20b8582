"""Membrane energy: constant-strain triangles with a St Venant-Kirchhoff material.

Green strain in a triangle is linear in the squared-length changes ``s_i = l_i² − l̄_i²`` of its three
edges, so the energy is the quadratic form ``E_t = ½ s_tᵀ K_t s_t`` whose 3x3 matrix ``K_t`` depends
only on the rest triangle. :func:`prepare` builds ``K_t`` once per rest-state change; the kernel then
costs a few dozen flops per triangle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..mesh import MIN_REST_SLACK, clamp_rest_triangles
from .term import EnergyTerm


@dataclass(frozen=True)
class MembraneParams:
    """Per-triangle constants of the membrane energy.

    Attributes
    ----------
    F : (m, 3) int64
        Faces.
    K : (m, 3, 3) float64
        Quadratic-form matrices; row/column ``i`` is the edge opposite corner ``i``.
    rest_sq : (m, 3) float64
        Squared rest lengths per face edge after clamping to a valid triangle.
    rest_area : (m,) float64
        Rest triangle areas.
    clamped : int
        Number of rest triangles that had to be clamped.
    """

    F: np.ndarray
    K: np.ndarray
    rest_sq: np.ndarray
    rest_area: np.ndarray
    clamped: int


def lame_plane_stress(young: float, poisson: float, thickness: float) -> tuple[float, float]:
    """Plane-stress Lamé parameters ``(λ, μ)`` of a sheet, integrated over its thickness."""
    lam = young * poisson / (1.0 - poisson**2) * thickness
    mu = young / (2.0 * (1.0 + poisson)) * thickness
    return lam, mu


def rest_layout(rest_len_face: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Lay rest triangles flat from their edge lengths, clamping invalid ones.

    Invalid triangles are clamped by :func:`growcli.mesh.clamp_rest_triangles` (the nearest valid,
    nearly flat triangle, whose stiffness stays finite).

    Parameters
    ----------
    rest_len_face : (m, 3) float64
        Rest length of the edge opposite each corner.

    Returns
    -------
    P : (m, 3, 2) float64
        2D corner positions; corner 0 at the origin, corner 1 on the +x axis.
    area : (m,) float64
    clamped : int
        Number of triangles that were clamped.
    """
    L, bad = clamp_rest_triangles(rest_len_face)
    l0, l1, l2 = L[:, 0], L[:, 1], L[:, 2]
    x = (l2**2 + l1**2 - l0**2) / (2.0 * l2)
    y = np.sqrt(np.maximum(l1**2 - x**2, 0.0))
    P = np.zeros((len(l0), 3, 2))
    P[:, 1, 0] = l2
    P[:, 2, 0] = x
    P[:, 2, 1] = y
    return P, 0.5 * l2 * y, int(bad.sum())


def prepare(F: np.ndarray, FE: np.ndarray, rest_len: np.ndarray, young: float, poisson: float,
            thickness: float, stiffness: np.ndarray | None = None) -> MembraneParams:
    """Build the per-triangle quadratic forms from the rest state.

    Parameters
    ----------
    F : (m, 3) int64
    FE : (m, 3) int64
        Edge opposite each corner (see :mod:`growcli.mesh`).
    rest_len : (k,) float64
    young, poisson, thickness : float
    stiffness : (m,) float64, optional
        Per-face multiplier of the material stiffness (rigid painted regions).
    """
    M, rest_sq, area, bad = layout_kernel(np.ascontiguousarray(rest_len[FE], dtype=np.float64), MIN_REST_SLACK)
    clamped = int(bad.sum())
    B = half_inverse_kernel(M)  # (m, 3 comps, 3 edges): column i is B_i
    lam, mu = lame_plane_stress(young, poisson, thickness)
    K = _forms_kernel(B, area, lam, 2.0 * mu)
    if stiffness is not None:
        K = K * np.asarray(stiffness, dtype=np.float64)[:, None, None]
    return MembraneParams(F=np.ascontiguousarray(F, dtype=np.int64), K=np.ascontiguousarray(K),
                          rest_sq=np.ascontiguousarray(rest_sq), rest_area=area, clamped=clamped)


# prepare() in three compiled passes instead of a dozen (m, 3, 3) temporaries and numpy's batched
# inverse (LAPACK per 3x3 matrix: 31 of the 50 ms of a 12k-vertex set-up); the adjugate inverse
# agrees with it to ~1e-15 relative, not bit for bit.
@nb.njit(cache=True)
def layout_kernel(Lf, slack):
    """Per face: clamp (:func:`growcli.mesh.clamp_rest_triangles`), lay flat (:func:`rest_layout`),
    and the matrix ``M`` of :func:`prepare` (rows ``(ex², 2 ex ey, ey²)`` per edge)."""
    m = Lf.shape[0]
    M = np.empty((m, 3, 3))
    rest_sq = np.empty((m, 3))
    area = np.empty(m)
    bad = np.zeros(m, dtype=np.bool_)
    L = np.empty(3)
    ex = np.empty(3)
    ey = np.empty(3)
    for t in range(m):
        s = (Lf[t, 0] + Lf[t, 1]) + Lf[t, 2]
        for i in range(3):
            limit = (1.0 - slack) * (s - Lf[t, i])
            if Lf[t, i] > limit:
                bad[t] = True
            L[i] = min(Lf[t, i], limit)
        l0, l1, l2 = L[0], L[1], L[2]
        x = (l2 * l2 + l1 * l1 - l0 * l0) / (2.0 * l2)
        y = np.sqrt(max(l1 * l1 - x * x, 0.0))
        area[t] = 0.5 * l2 * y
        # corners (0, 0), (l2, 0), (x, y); edge i runs from corner i+1 to corner i+2
        ex[0], ey[0] = x - l2, y - 0.0
        ex[1], ey[1] = 0.0 - x, 0.0 - y
        ex[2], ey[2] = l2 - 0.0, 0.0
        for i in range(3):
            rest_sq[t, i] = ex[i] * ex[i] + ey[i] * ey[i]
            M[t, i, 0] = ex[i] * ex[i]
            M[t, i, 1] = 2.0 * ex[i] * ey[i]
            M[t, i, 2] = ey[i] * ey[i]
    return M, rest_sq, area, bad


@nb.njit(cache=True)
def half_inverse_kernel(M):
    """``0.5 M⁻¹`` of each ``M : (m, 3, 3)``, by the adjugate (the rows of a non-degenerate rest
    triangle's ``M`` are independent; a degenerate one is clamped before it gets here)."""
    m = M.shape[0]
    B = np.empty((m, 3, 3))
    for t in range(m):
        a, b, c = M[t, 0, 0], M[t, 0, 1], M[t, 0, 2]
        d, e, f = M[t, 1, 0], M[t, 1, 1], M[t, 1, 2]
        g, h, k = M[t, 2, 0], M[t, 2, 1], M[t, 2, 2]
        c00, c01, c02 = e * k - f * h, f * g - d * k, d * h - e * g
        s = 0.5 / (a * c00 + b * c01 + c * c02)
        B[t, 0, 0], B[t, 1, 0], B[t, 2, 0] = c00 * s, c01 * s, c02 * s
        B[t, 0, 1], B[t, 1, 1], B[t, 2, 1] = (c * h - b * k) * s, (a * k - c * g) * s, (b * g - a * h) * s
        B[t, 0, 2], B[t, 1, 2], B[t, 2, 2] = (b * f - c * e) * s, (c * d - a * f) * s, (a * e - b * d) * s
    return B


@nb.njit(cache=True)
def _forms_kernel(B, area, lam, two_mu):
    """``K_t = Ā_t (λ tr B_i tr B_j + 2μ tr(B_i B_j))`` from ``B : (m, 3 comps, 3 edges)``."""
    m = B.shape[0]
    K = np.empty((m, 3, 3))
    for t in range(m):
        for i in range(3):
            ti = B[t, 0, i] + B[t, 2, i]
            for j in range(3):
                tj = B[t, 0, j] + B[t, 2, j]
                bb = B[t, 0, i] * B[t, 0, j] + 2.0 * B[t, 1, i] * B[t, 1, j] + B[t, 2, i] * B[t, 2, j]
                K[t, i, j] = area[t] * (lam * ti * tj + two_mu * bb)
    return K


@nb.njit(cache=True)
def _membrane_kernel(V, F, K, rest_sq, G):
    E = 0.0
    for t in range(F.shape[0]):
        i0, i1, i2 = F[t, 0], F[t, 1], F[t, 2]
        # edge opposite corner 0: i1->i2, opposite 1: i2->i0, opposite 2: i0->i1
        e0x = V[i2, 0] - V[i1, 0]; e0y = V[i2, 1] - V[i1, 1]; e0z = V[i2, 2] - V[i1, 2]
        e1x = V[i0, 0] - V[i2, 0]; e1y = V[i0, 1] - V[i2, 1]; e1z = V[i0, 2] - V[i2, 2]
        e2x = V[i1, 0] - V[i0, 0]; e2y = V[i1, 1] - V[i0, 1]; e2z = V[i1, 2] - V[i0, 2]
        s0 = e0x * e0x + e0y * e0y + e0z * e0z - rest_sq[t, 0]
        s1 = e1x * e1x + e1y * e1y + e1z * e1z - rest_sq[t, 1]
        s2 = e2x * e2x + e2y * e2y + e2z * e2z - rest_sq[t, 2]
        q0 = K[t, 0, 0] * s0 + K[t, 0, 1] * s1 + K[t, 0, 2] * s2
        q1 = K[t, 1, 0] * s0 + K[t, 1, 1] * s1 + K[t, 1, 2] * s2
        q2 = K[t, 2, 0] * s0 + K[t, 2, 1] * s1 + K[t, 2, 2] * s2
        E += 0.5 * (s0 * q0 + s1 * q1 + s2 * q2)
        # dE/dx: ds_i/d(head of edge i) = 2 e_i, d(tail) = -2 e_i
        q0 *= 2.0; q1 *= 2.0; q2 *= 2.0
        G[i0, 0] += q1 * e1x - q2 * e2x
        G[i0, 1] += q1 * e1y - q2 * e2y
        G[i0, 2] += q1 * e1z - q2 * e2z
        G[i1, 0] += q2 * e2x - q0 * e0x
        G[i1, 1] += q2 * e2y - q0 * e0y
        G[i1, 2] += q2 * e2z - q0 * e0z
        G[i2, 0] += q0 * e0x - q1 * e1x
        G[i2, 1] += q0 * e0y - q1 * e1y
        G[i2, 2] += q0 * e0z - q1 * e1z
    return E


def energy(V: np.ndarray, params: MembraneParams, G: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """Membrane energy and its gradient.

    Parameters
    ----------
    V : (n, 3) float64
    params : MembraneParams
    G : (n, 3) float64, optional
        Gradient accumulator; the gradient is *added* to it (lets terms share one buffer).

    Returns
    -------
    E : float
    G : (n, 3) float64
    """
    if G is None:
        G = np.zeros_like(V)
    E = _membrane_kernel(V, params.F, params.K, params.rest_sq, G)
    return E, G


def energy_numpy(V: np.ndarray, params: MembraneParams) -> tuple[float, np.ndarray]:
    """The same energy in plain vectorised numpy: the benchmark's baseline and a test oracle."""
    F = params.F
    e = V[F[:, [2, 0, 1]]] - V[F[:, [1, 2, 0]]]  # (m, 3, 3)
    s = np.einsum("tij,tij->ti", e, e) - params.rest_sq
    q = np.einsum("tij,tj->ti", params.K, s)
    E = 0.5 * float(np.einsum("ti,ti->", s, q))
    ge = 2.0 * q[:, :, None] * e  # gradient wrt the head of each edge
    G = np.zeros_like(V)
    heads, tails = F[:, [2, 0, 1]], F[:, [1, 2, 0]]
    np.add.at(G, heads.ravel(), ge.reshape(-1, 3))
    np.add.at(G, tails.ravel(), -ge.reshape(-1, 3))
    return E, G


class MembraneTerm(EnergyTerm):
    """The membrane energy of ``Objective.membrane``; the preconditioner's edge weights are its."""

    name = "membrane"

    def __init__(self, params: MembraneParams):
        self.params = params

    @classmethod
    def build(cls, obj):
        return cls(obj.membrane)

    def energy(self, V, G):
        return energy(V, self.params, G)[0]

    def edge_stiffness(self, obj):
        """The stiffness along each edge at rest: edge ``e`` of face ``t`` contributes
        ``4 K_t[i,i] l̄_i²``, the Hessian of ``½ K s²`` along the edge."""
        mp = self.params
        w_face = 4.0 * np.einsum("tii->ti", mp.K) * mp.rest_sq  # (m, 3), per edge opposite each corner
        return np.maximum(np.bincount(obj.topo.FE.ravel(), w_face.ravel(), len(obj.topo.E)), 0.0)
