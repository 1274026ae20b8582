"""The ``shell`` bending energy: a discrete Kirchhoff–Love shell on per-face fundamental forms.

Each face carries its rest metric ``ā`` (from its three rest lengths, as the membrane) and a rest
second fundamental form ``b̄``, stored as its values on the face's three rest edge vectors,
``q̄_i = b̄(ē_i, ē_i)`` (the way rest lengths store ``ā``: ``l̄_i² = ā(ē_i, ē_i)``). The current
``b`` comes from mid-edge normals (the averaged-normal variant of the mid-edge shells): on edge
``e`` the normal ``m_e`` is the mean of its two faces' unit normals ``u = n_f + n_g`` scaled to
``2 u / |u|²`` (a boundary edge takes its face's own), interpolated linearly between the face's edge
midpoints. The scaling makes its component in a face's plane, across the edge, ``tan(θ/2)`` for a
dihedral turn ``θ`` (the normalised mean gives ``sin(θ/2)``; the two agree to ``O(θ³)``, the
continuum limit): with ``sin`` the cost of a crease saturates as ``θ → π``, so a compressed sheet
could fold a triangle pair flat onto itself at a finite energy, where ``u → 0`` leaves the normal
undefined and the gradient ``∝ 1/|u|`` blows up (sphere_spot_branching's crotch, t = 3.8: the
line search stalled there); with ``tan`` a full fold costs infinite energy. This gives

    ``q_i = b(e_i, e_i) = 2 (m_{i+1} − m_{i+2}) · e_i``

with ``e_i`` the edge opposite corner ``i`` (from corner ``i+1`` to ``i+2``, :mod:`growcli.mesh`).
``q > 0`` where the surface turns away from its normal, as a sphere with outward normals
(``b = ā / R``), the sign of the other forms' ``H̄``. With ``X = ā⁻¹ (b − b̄)`` the energy is the
St Venant–Kirchhoff bending density

    ``E = Σ_t Ā_t t³/12 (λ/2 (tr X)² + μ tr X²)``

with the membrane's plane-stress Lamé constants per unit thickness, so a cylinder of curvature
``κ`` costs ``D κ² / 2`` and a sphere ``D (1 + ν) κ²`` per area, and ν holds in bending. ``X`` is
linear in ``d = q − q̄`` through the same rest-triangle inverse as the membrane's Green strain
(``ε = ½ (a − ā)`` is linear in ``l² − l̄²``), so ``E = ½ Σ_t d_tᵀ K_t d_t`` with
``K_t = (t² / 3) K_t^membrane`` (:func:`growcli.mechanics.membrane.prepare`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..mesh import Topology
from . import membrane


@dataclass(frozen=True)
class ShellParams:
    """Constants of the shell bending energy for one rest state.

    Attributes
    ----------
    F, FE : (m, 3) int64
    EF : (k, 2) int64
    K : (m, 3, 3) float64
        Per-face quadratic forms of ``d = q − q̄``.
    rest_b : (m, 3) float64
        ``q̄``: the rest second fundamental form on the face's rest edges.
    """

    F: np.ndarray
    FE: np.ndarray
    EF: np.ndarray
    K: np.ndarray
    rest_b: np.ndarray


def isotropic_rest_b(topo: Topology, rest_len: np.ndarray, rest_H: np.ndarray) -> np.ndarray:
    """``(m, 3) float64`` the rest form ``b̄ = H̄ ā`` of a per-vertex rest mean curvature
    ``H̄ : (n,)`` (each face the mean of its vertices'): ``q̄_i = H̄_f l̄_i²``."""
    Hf = np.asarray(rest_H, dtype=np.float64)[topo.F].mean(axis=1)
    return Hf[:, None] * np.asarray(rest_len, dtype=np.float64)[topo.FE] ** 2


def prepare(topo: Topology, rest_len: np.ndarray, rest_b: np.ndarray, young: float, poisson: float,
            thickness: float, stiffness: np.ndarray | None = None) -> ShellParams:
    """Build the shell constants for a rest state.

    Parameters
    ----------
    topo : Topology
    rest_len : (k,) float64
    rest_b : (m, 3) float64
    young, poisson, thickness : float
    stiffness : (n,) float64, optional
        Per-vertex stiffness multiplier (rigid painted regions); a face takes its vertices' mean.
    """
    mult = None if stiffness is None else np.asarray(stiffness, dtype=np.float64)[topo.F].mean(axis=1)
    mem = membrane.prepare(topo.F, topo.FE, rest_len, young, poisson, thickness, mult)
    return ShellParams(F=mem.F, FE=np.ascontiguousarray(topo.FE, dtype=np.int64),
                       EF=np.ascontiguousarray(topo.EF, dtype=np.int64),
                       K=np.ascontiguousarray(mem.K * (thickness**2 / 3.0)),
                       rest_b=np.ascontiguousarray(rest_b, dtype=np.float64))


@nb.njit(cache=True, fastmath={"contract", "arcp"}, error_model="numpy")
def _normals(V, F, EF, Nf, Af, Me, Ue):
    """Unit face normals ``Nf``, their un-normalised lengths ``Af`` (twice the area), mid-edge
    normals ``Me`` and the lengths ``Ue`` of the sums they normalise (0 on a boundary edge)."""
    for t in range(F.shape[0]):
        i0, i1, i2 = F[t, 0], F[t, 1], F[t, 2]
        ax = V[i1, 0] - V[i0, 0]; ay = V[i1, 1] - V[i0, 1]; az = V[i1, 2] - V[i0, 2]
        bx = V[i2, 0] - V[i0, 0]; by = V[i2, 1] - V[i0, 1]; bz = V[i2, 2] - V[i0, 2]
        nx = ay * bz - az * by; ny = az * bx - ax * bz; nz = ax * by - ay * bx
        a = np.sqrt(nx * nx + ny * ny + nz * nz)
        s = 1.0 / max(a, 1e-300)
        Nf[t, 0] = nx * s; Nf[t, 1] = ny * s; Nf[t, 2] = nz * s
        Af[t] = a
    for e in range(EF.shape[0]):
        f, g = EF[e, 0], EF[e, 1]
        if f < 0 or g < 0:
            h = f if f >= 0 else g
            Me[e, 0] = Nf[h, 0]; Me[e, 1] = Nf[h, 1]; Me[e, 2] = Nf[h, 2]
            Ue[e] = 0.0
            continue
        ux = Nf[f, 0] + Nf[g, 0]; uy = Nf[f, 1] + Nf[g, 1]; uz = Nf[f, 2] + Nf[g, 2]
        u = np.sqrt(ux * ux + uy * uy + uz * uz)
        s = 2.0 / max(u * u, 1e-300)  # 2 u / |u|²: in-plane component tan(θ/2), not sin(θ/2)
        Me[e, 0] = ux * s; Me[e, 1] = uy * s; Me[e, 2] = uz * s
        Ue[e] = u


@nb.njit(cache=True, fastmath={"contract", "arcp"}, error_model="numpy")
def _shell_kernel(V, F, FE, EF, K, rest_b, want_grad, Q, G):
    """Energy; fills ``Q (m, 3)`` with the current ``q``; adds the gradient to ``G`` if
    ``want_grad``. The gradient runs back through the mid-edge normals to the face normals
    (``∂n̂/∂x_i · δ = P (e_i × δ) / |N|``, ``P = I − n̂ n̂ᵀ``)."""
    m = F.shape[0]
    k = EF.shape[0]
    Nf = np.empty((m, 3))
    Af = np.empty(m)
    Me = np.empty((k, 3))
    Ue = np.empty(k)
    _normals(V, F, EF, Nf, Af, Me, Ue)
    Gm = np.zeros((k, 3)) if want_grad else np.zeros((0, 3))
    e = np.empty((3, 3))
    E = 0.0
    for t in range(m):
        for i in range(3):
            a = F[t, (i + 1) % 3]
            b = F[t, (i + 2) % 3]
            for c in range(3):
                e[i, c] = V[b, c] - V[a, c]
        d0 = 0.0; d1 = 0.0; d2 = 0.0
        for i in range(3):
            ep = FE[t, (i + 1) % 3]
            eq = FE[t, (i + 2) % 3]
            q = 2.0 * ((Me[ep, 0] - Me[eq, 0]) * e[i, 0] + (Me[ep, 1] - Me[eq, 1]) * e[i, 1]
                       + (Me[ep, 2] - Me[eq, 2]) * e[i, 2])
            Q[t, i] = q
            if i == 0:
                d0 = q - rest_b[t, 0]
            elif i == 1:
                d1 = q - rest_b[t, 1]
            else:
                d2 = q - rest_b[t, 2]
        c0 = K[t, 0, 0] * d0 + K[t, 0, 1] * d1 + K[t, 0, 2] * d2
        c1 = K[t, 1, 0] * d0 + K[t, 1, 1] * d1 + K[t, 1, 2] * d2
        c2 = K[t, 2, 0] * d0 + K[t, 2, 1] * d1 + K[t, 2, 2] * d2
        E += 0.5 * (d0 * c0 + d1 * c1 + d2 * c2)
        if not want_grad:
            continue
        for i in range(3):
            ci = c0 if i == 0 else (c1 if i == 1 else c2)
            a = F[t, (i + 1) % 3]
            b = F[t, (i + 2) % 3]
            ep = FE[t, (i + 1) % 3]
            eq = FE[t, (i + 2) % 3]
            for c in range(3):
                w = 2.0 * ci * (Me[ep, c] - Me[eq, c])  # ∂q_i/∂e_i
                G[b, c] += w
                G[a, c] -= w
                w = 2.0 * ci * e[i, c]  # ∂q_i/∂m
                Gm[ep, c] += w
                Gm[eq, c] -= w
    if not want_grad:
        return E
    # back through the normalisation of the mid-edge normals, onto the face normals
    Gn = np.zeros((m, 3))
    for j in range(k):
        f, g = EF[j, 0], EF[j, 1]
        if f < 0 or g < 0:
            h = f if f >= 0 else g
            for c in range(3):
                Gn[h, c] += Gm[j, c]
            continue
        # d(2 u / |u|²) = 2 / |u|² (I − 2 û ûᵀ) du, û = Me |u| / 2
        r = max(Ue[j], 1e-300)
        h = 0.5 * r
        mg = (Me[j, 0] * Gm[j, 0] + Me[j, 1] * Gm[j, 1] + Me[j, 2] * Gm[j, 2]) * h
        s = 2.0 / (r * r)
        for c in range(3):
            w = (Gm[j, c] - 2.0 * mg * Me[j, c] * h) * s
            Gn[f, c] += w
            Gn[g, c] += w
    for t in range(m):
        nx, ny, nz = Nf[t, 0], Nf[t, 1], Nf[t, 2]
        ng = nx * Gn[t, 0] + ny * Gn[t, 1] + nz * Gn[t, 2]
        s = 1.0 / max(Af[t], 1e-300)
        px = (Gn[t, 0] - ng * nx) * s; py = (Gn[t, 1] - ng * ny) * s; pz = (Gn[t, 2] - ng * nz) * s
        for i in range(3):
            a = F[t, (i + 1) % 3]
            b = F[t, (i + 2) % 3]
            v = F[t, i]
            ex = V[b, 0] - V[a, 0]; ey = V[b, 1] - V[a, 1]; ez = V[b, 2] - V[a, 2]
            G[v, 0] += py * ez - pz * ey
            G[v, 1] += pz * ex - px * ez
            G[v, 2] += px * ey - py * ex
    return E


def _edges_2d(P: np.ndarray) -> np.ndarray:
    """``(t, 3, 2)`` edge vectors ``e_i = P_{i+2} − P_{i+1}`` of 2D triangles ``P : (t, 3, 2)``."""
    return P[:, [2, 0, 1]] - P[:, [1, 2, 0]]


def form_tensor(P: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``(t, 2, 2)`` the symmetric form ``B`` with ``e_iᵀ B e_i = q_i`` on the edges of the 2D
    triangles ``P : (t, 3, 2)`` (a rest layout), ``q : (t, 3)``."""
    e = _edges_2d(P)
    M = np.stack([e[..., 0] ** 2, 2.0 * e[..., 0] * e[..., 1], e[..., 1] ** 2], axis=-1)
    x = np.linalg.solve(M, q[..., None])[..., 0]
    return np.stack([x[:, :2], x[:, 1:]], axis=1)


def form_values(P: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``(t, 3)`` ``q_i = e_iᵀ B e_i`` on the edges of the 2D triangles ``P : (t, 3, 2)``."""
    e = _edges_2d(P)
    return np.einsum("tia,tab,tib->ti", e, B, e)


_EMPTY_G = np.zeros((0, 3))
_EMPTY_K = np.zeros((0, 3, 3))


def second_form(V: np.ndarray, topo: Topology) -> np.ndarray:
    """``(m, 3) float64`` current ``q_i = b(e_i, e_i)`` per face (see the module docstring).

    With the current lengths as rest lengths this is the rest curvature of an initial mesh.
    """
    m = len(topo.F)
    Q = np.empty((m, 3))
    _shell_kernel(np.ascontiguousarray(V, dtype=np.float64), np.ascontiguousarray(topo.F, dtype=np.int64),
                  np.ascontiguousarray(topo.FE, dtype=np.int64), np.ascontiguousarray(topo.EF, dtype=np.int64),
                  np.zeros((m, 3, 3)), np.zeros((m, 3)), False, Q, _EMPTY_G)
    return Q


def energy(V: np.ndarray, params: ShellParams, G: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """Shell bending energy and its gradient (added into ``G`` when given).

    Parameters
    ----------
    V : (n, 3) float64
    params : ShellParams
    G : (n, 3) float64, optional
    """
    if G is None:
        G = np.zeros_like(V)
    Q = np.empty((len(params.F), 3))
    E = _shell_kernel(V, params.F, params.FE, params.EF, params.K, params.rest_b, True, Q, G)
    return E, G
