"""Measurements only the tests make: a closed mesh's volume, one-shot geodesic distances."""

from __future__ import annotations

import numpy as np

from growcli.geodesic import HeatSolver


def volume(V: np.ndarray, F: np.ndarray) -> float:
    """Signed enclosed volume of a closed, outward-oriented mesh (divergence theorem)."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def distances(V: np.ndarray, F: np.ndarray, source_faces: np.ndarray, source_bary: np.ndarray,
              union: bool = False, t_factor: float = 1.0) -> np.ndarray:
    """One-shot :meth:`HeatSolver.distance`: ``(s, n)`` distances, or ``(n,)`` with ``union=True``."""
    return HeatSolver(V, F, t_factor).distance(source_faces, source_bary, union=union)
