"""Ties: springs that hold one vertex at a fixed offset from another inside the solve.

A leaf blade is its own sheet; its base row must follow the stem it grows from while the stem
swells or moves during a solve (a base pinned in place is passed through by a stem that swells
under it). A tie ``j`` joins vertex ``a_j`` (a blade's base vertex) to vertex ``b_j`` (its stem
point) and keeps their difference at ``d_j``, the difference when the solve starts:

    E_tie = ½ k Σ_j |x_a − x_b − d_j|²,      ∂E/∂x_a = k r_j = −∂E/∂x_b,   r_j = x_a − x_b − d_j.

Internal (forces sum to zero), quadratic, its Hessian ``k Σ_j (e_a − e_b)(e_a − e_b)ᵀ ⊗ I₃`` a
graph Laplacian over the tie pairs, which the preconditioner adds whole (:meth:`TieTerm.pair_laplacian`):
the pairs join separate sheets, which the membrane's edge Laplacian alone leaves unconnected.
``k = TIE_STIFFNESS · Y t`` (force per length), a hundred times a membrane edge's ``~Y t``: under
the forces a growing blade puts on its base the tie stretches by well under its gap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .term import EnergyTerm

__all__ = ["TIE_STIFFNESS", "Tied", "TieTerm", "tie_energy", "tie_laplacian"]

#: tie stiffness in units of ``Y t`` (a membrane edge's stiffness is of that order)
TIE_STIFFNESS = 100.0


@dataclass(frozen=True)
class Tied:
    """The ties of one solve.

    Attributes
    ----------
    pairs : (k, 2) int64
        ``(a, b)``: the tied vertex and the vertex it follows.
    offset : (k, 3) float64
        ``d = x_a − x_b`` to keep (measured when the solve starts).
    stiffness : float
        ``k`` per tie, force per length.
    """

    pairs: np.ndarray
    offset: np.ndarray
    stiffness: float

    @classmethod
    def at(cls, V: np.ndarray, pairs: np.ndarray, stiffness: float) -> Tied:
        """Ties of ``pairs`` holding the offsets they have at ``V : (n, 3)``."""
        P = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        return cls(P, V[P[:, 0]] - V[P[:, 1]], float(stiffness))


def tie_energy(V: np.ndarray, pairs: np.ndarray, offset: np.ndarray, k: float,
               G: np.ndarray | None = None) -> tuple[float, np.ndarray | None]:
    """``½ k Σ_j |V[a_j] − V[b_j] − d_j|²``, adding its gradient into ``G`` when given.

    Parameters
    ----------
    V : (n, 3) float64
    pairs : (t, 2) int64
    offset : (t, 3) float64
    k : float
    G : (n, 3) float64 or None

    Returns
    -------
    E : float
    G : the same ``G``, the gradient added (None when not given)
    """
    r = V[pairs[:, 0]] - V[pairs[:, 1]] - offset
    if G is not None:
        f = k * r
        np.add.at(G, pairs[:, 0], f)
        np.add.at(G, pairs[:, 1], -f)
    return float(0.5 * k * np.einsum("ij,ij->", r, r)), G


def tie_laplacian(pairs: np.ndarray, k: float, n: int) -> sp.csr_matrix:
    """``(n, n)`` the ties' Hessian per axis: ``k`` times the graph Laplacian of ``pairs``."""
    a, b = pairs[:, 0], pairs[:, 1]
    w = np.full(len(pairs), float(k))
    W = sp.csr_matrix((np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(n, n))
    return (sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsr()


class TieTerm(EnergyTerm):
    """The ties of ``obj.tied`` (:class:`Tied`; None or empty: no term)."""

    name = "ties"

    def __init__(self, tied: Tied, n: int):
        self.tied = tied
        self.n = n

    @classmethod
    def build(cls, obj):
        tied = getattr(obj, "tied", None)
        return None if tied is None or not len(tied.pairs) else cls(tied, obj.topo.n_vertices)

    def energy(self, V, G):
        t = self.tied
        return tie_energy(V, t.pairs, t.offset, t.stiffness, G)[0]

    def pair_laplacian(self, obj) -> sp.csr_matrix:
        t = self.tied
        return tie_laplacian(t.pairs, t.stiffness, self.n)
