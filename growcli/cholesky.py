"""Sparse Cholesky factorisation of symmetric positive definite matrices.

The engine's sparse direct solvers, two kinds with one interface (an object whose ``solve``
applies ``A⁻¹``; :func:`factor` and :func:`try_factor` make the simplicial one,
:meth:`Supernodal.refactor` refactors the supernodal one in place):

- *simplicial* (CHOLMOD via cholespy, the default): the ``(n, n)`` stiffness Laplacian of the
  solver's preconditioner, the saddle probe's smoothing and the heat method's systems. Its solves
  with one to three right-hand sides are two to five times faster than SuperLU's on the same
  matrices and three to four times faster than CHOLMOD's supernodal solves; the solver makes
  hundreds of solves per factor (docs/engine.md, "Where the time goes" and "Gauss-Newton
  preconditioners"). The wheel runs on one thread whatever the environment says.
- *supernodal* (Intel MKL PARDISO, :class:`Supernodal`): the ``(3n, 3n)`` Newton matrices of
  ``solver.method: lbfgs_newton``, whose shell two-ring pattern fills far more. On those its factor
  is 3–10x cheaper than cholespy's and its solves no slower (docs/engine.md, "The Newton initial
  Hessian"), and one symbolic analysis serves every refactor of the same pattern. It runs on one
  thread whatever ``MKL_NUM_THREADS`` says: on two threads its results differ bit-wise from run to
  run, and on these shared two-core machines it was no faster.

Each is deterministic: the same matrix gives bit-identical solutions run to run.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import glob
import os
import sys

import cholespy
import numpy as np
import scipy.sparse as sp

__all__ = ["Cholesky", "Supernodal", "factor", "try_factor"]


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


_I32P = ctypes.POINTER(ctypes.c_int32)
_MKL: list[ctypes.CDLL] = []


def _pardiso() -> ctypes.CDLL:
    """MKL's runtime library (the ``mkl`` wheel puts it in the environment's ``lib``), loaded once,
    sequential."""
    if not _MKL:
        found = ctypes.util.find_library("mkl_rt")
        paths = [found] if found else sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmkl_rt.so*")), key=len)
        if not paths:
            raise ImportError("Intel MKL's libmkl_rt was not found (pip install mkl)")
        lib = ctypes.CDLL(paths[0])
        lib.pardiso.argtypes = [ctypes.c_void_p, _I32P, _I32P, _I32P, _I32P, _I32P, ctypes.c_void_p, _I32P,
                                _I32P, ctypes.c_void_p, _I32P, _I32P, _I32P, ctypes.c_void_p, ctypes.c_void_p, _I32P]
        lib.pardiso.restype = None
        # sequential MKL (1: MKL_THREADING_SEQUENTIAL), set before any other MKL call: one thread,
        # whatever MKL_NUM_THREADS says, and no second OpenMP runtime beside numba's
        lib.MKL_Set_Threading_Layer(1)
        _MKL.append(lib)
    return _MKL[0]


class Supernodal:
    """A supernodal Cholesky factor (MKL PARDISO, real SPD) that keeps its symbolic analysis.

    :meth:`refactor` factors a new matrix; when its pattern is the last one's (the Newton matrices
    of one mesh), only the numerical phase runs. ``solve`` as :class:`Cholesky`'s.
    """

    def __init__(self) -> None:
        self._lib = _pardiso()
        self._pt = np.zeros(64, dtype=np.int64)  # PARDISO's handle: must not move while it lives
        self._iparm = np.zeros(64, dtype=np.int32)
        self._iparm[[0, 1, 34]] = 1, 2, 1  # our settings; METIS nested dissection; zero-based indices
        self.n = 0
        self._indptr = np.zeros(1, dtype=np.int32)
        self._indices = np.zeros(0, dtype=np.int32)
        self._data = np.zeros(0)
        self._analysed = self._factored = False
        self.analyses = 0

    def _call(self, phase: int, B: np.ndarray | None = None, X: np.ndarray | None = None) -> int:
        error = ctypes.c_int32(0)
        one = ctypes.c_int32(1)
        nrhs = 1 if B is None or B.ndim == 1 else B.shape[1]
        self._lib.pardiso(self._pt.ctypes.data, ctypes.byref(one), ctypes.byref(one), ctypes.byref(ctypes.c_int32(2)),
                          ctypes.byref(ctypes.c_int32(phase)), ctypes.byref(ctypes.c_int32(self.n)),
                          self._data.ctypes.data, self._indptr.ctypes.data_as(_I32P),
                          self._indices.ctypes.data_as(_I32P), None, ctypes.byref(ctypes.c_int32(nrhs)),
                          self._iparm.ctypes.data_as(_I32P), ctypes.byref(ctypes.c_int32(0)),
                          None if B is None else B.ctypes.data, None if X is None else X.ctypes.data,
                          ctypes.byref(error))
        return error.value

    def refactor(self, A: sp.spmatrix) -> bool:
        """Factor the SPD matrix ``A : (n, n)`` (its upper triangle is read); False when it is not
        positive definite (PARDISO's zero or negative pivot), the analysis then kept for the next."""
        U = sp.triu(A, format="csr")
        U.sum_duplicates()
        U.sort_indices()
        if np.any(np.diff(U.indptr) == 0):  # an empty row: not SPD (and PARDISO would read past it)
            self._factored = False
            return False
        same = (self._analysed and U.shape[0] == self.n and np.array_equal(U.indptr, self._indptr)
                and np.array_equal(U.indices, self._indices))
        if not same:
            self.release()
            self.n = U.shape[0]
            self._indptr, self._indices = U.indptr.astype(np.int32), U.indices.astype(np.int32)
        self._data = np.ascontiguousarray(U.data, dtype=np.float64)
        if not same:
            err = self._call(11)
            if err != 0:
                raise np.linalg.LinAlgError(f"PARDISO analysis failed (error {err})")
            self._analysed, self.analyses = True, self.analyses + 1
        err = self._call(22)
        if err in (-4, -7):  # zero pivot; diagonal matrix is singular: not positive definite
            self._factored = False
            return False
        if err != 0:
            raise np.linalg.LinAlgError(f"PARDISO factorisation failed (error {err})")
        self._factored = True
        return True

    def solve(self, B: np.ndarray) -> np.ndarray:
        """``A⁻¹ B`` for ``B : (n,)`` or ``(n, k)`` float64; ``B`` is not modified."""
        if not self._factored:
            raise np.linalg.LinAlgError("PARDISO: no factor to solve with")
        B = np.asfortranarray(B, dtype=np.float64)
        X = np.zeros_like(B)
        err = self._call(33, B, X)
        if err != 0:
            raise np.linalg.LinAlgError(f"PARDISO solve failed (error {err})")
        return np.ascontiguousarray(X)

    def release(self) -> None:
        """Free PARDISO's memory for this factor (it is also freed when the object goes)."""
        if self._analysed:
            self._call(-1)
            self._analysed = self._factored = False

    def __reduce__(self):
        # a copy would share PARDISO's handle and free its memory twice
        raise TypeError("a PARDISO factor holds native memory: it cannot be copied or pickled")

    def __del__(self) -> None:
        try:
            self.release()
        except Exception:  # noqa: BLE001  at interpreter exit the library may already be gone
            pass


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
