"""Finite-difference helpers shared by the gradient tests."""

import numpy as np


def fd_gradient(f, X, h):
    """Central-difference gradient of scalar ``f`` at every coordinate of ``X``."""
    G = np.zeros_like(X)
    for idx in np.ndindex(X.shape):
        Xp = X.copy()
        Xm = X.copy()
        Xp[idx] += h
        Xm[idx] -= h
        G[idx] = (f(Xp) - f(Xm)) / (2 * h)
    return G
