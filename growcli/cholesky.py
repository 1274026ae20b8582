"""Sparse Cholesky factorisation of symmetric positive definite matrices (CHOLMOD, via cholespy).

The engine's one sparse direct solver: the solver's preconditioner, the saddle probe's smoothing
and the heat method's systems all go through :func:`factor`. cholespy configures CHOLMOD for a
*simplicial* LLᵀ factor with nested-dissection ordering. Its solves with one to three right-hand
sides are two to five times faster than SuperLU's on the same matrices and three to four times
faster than CHOLMOD's supernodal solves, whose factor is about four to five times cheaper to build;
the solver makes hundreds of solves per factor (docs/engine.md, "Where the time goes" and
"Gauss-Newton preconditioners"). The wheel runs on one thread whatever the environment says, and
its results are reproducible.
"""

from __future__ import annotations

import os
import sys

import cholespy
import numpy as np
import scipy.sparse as sp

__all__ = ["Cholesky", "factor", "try_factor"]


class Cholesky:
    """``A⁻¹`` for one SPD matrix ``A : (n, n)``, applied to ``(n,)`` or ``(n, k)`` arrays."""

    def __init__(self, A: sp.spmatrix):
        L = sp.tril(A, format="csc")  # CHOLMOD reads the lower triangle of a symmetric matrix
        L.sum_duplicates()
        L.sort_indices()
        self.n = L.shape[0]
        # An empty column cannot be SPD, and CHOLMOD through cholespy corrupts the heap on one.
        if np.any(np.diff(L.indptr) == 0):
            raise np.linalg.LinAlgError("Cholesky factorisation: an empty column, the matrix is not positive definite")
        try:
            self._solver = cholespy.CholeskySolverD(self.n, L.indptr.astype(np.int32), L.indices.astype(np.int32),
                                                    np.ascontiguousarray(L.data, dtype=np.float64),
                                                    cholespy.MatrixType.CSC)
        except ValueError as e:  # cholespy's "not positive definite": a numerical failure, named as numpy names it
            raise np.linalg.LinAlgError(f"Cholesky factorisation: {e}") from e

    def solve(self, B: np.ndarray) -> np.ndarray:
        """``A⁻¹ B`` for ``B : (n,)`` or ``(n, k)`` float64; ``B`` is not modified."""
        B = np.ascontiguousarray(B, dtype=np.float64)
        X = np.empty_like(B)
        self._solver.solve(B, X)
        return X


def factor(A: sp.spmatrix) -> Cholesky:
    """Cholesky factor of the SPD matrix ``A : (n, n)`` (only its lower triangle is read)."""
    return Cholesky(A)


def try_factor(A: sp.spmatrix) -> Cholesky | None:
    """:func:`factor`, or None when ``A`` is not positive definite: a probe (the solver's blend
    ladder), so CHOLMOD's own warning, written to the process's stderr, is held back meanwhile."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            try:
                return Cholesky(A)
            except np.linalg.LinAlgError:
                return None
            finally:
                os.dup2(saved, 2)
    finally:
        os.close(saved)
