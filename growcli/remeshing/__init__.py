"""Adaptive remeshing of a growing surface (:mod:`.remesh`) and its numba kernels (:mod:`.kernels`)."""
