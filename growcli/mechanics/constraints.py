"""Attachments: vertices pinned in 3D, moving in a plane (2D) or along a line (1D).

They are exact linear constraints, not penalties: each attached vertex's gradient (and so every
search direction) is multiplied by a 3x3 projector, so a feasible start stays feasible and nothing
has to be tuned. The projectors are ``0`` (pin), ``I − n nᵀ`` (plane with normal ``n``) and
``d dᵀ`` (line along ``d``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KINDS = ("pin", "plane", "line")


@dataclass(frozen=True)
class Attachments:
    """Attached vertices and their projectors.

    Attributes
    ----------
    vertices : (p,) int64
        Unique vertex ids, sorted.
    P : (p, 3, 3) float64
        Projector per attached vertex.
    """

    vertices: np.ndarray
    P: np.ndarray

    @staticmethod
    def empty() -> "Attachments":
        return Attachments(np.zeros(0, dtype=np.int64), np.zeros((0, 3, 3)))

    @staticmethod
    def build(n_vertices: int, items: list[tuple[str, np.ndarray, np.ndarray | None]]) -> "Attachments":
        """Combine ``(kind, vertex ids, direction)`` items into one set of projectors.

        A vertex named by several items gets the product of their projectors (a plane and a pin is a
        pin; two planes are a line).

        Parameters
        ----------
        n_vertices : int
        items : list of (str, (q,) int, (3,) float or None)
            ``direction`` is the plane normal or the line direction; ignored for pins.
        """
        P = {}
        for kind, ids, direction in items:
            if kind not in KINDS:
                raise ValueError(f"unknown attachment kind {kind!r} (expected one of {', '.join(KINDS)})")
            ids = np.asarray(ids, dtype=np.int64).ravel()
            if ids.size and (ids.min() < 0 or ids.max() >= n_vertices):
                raise ValueError(f"attachment vertex {int(ids[(ids < 0) | (ids >= n_vertices)][0])} out of range")
            if kind == "pin":
                Q = np.zeros((3, 3))
            else:
                d = np.asarray(direction, dtype=np.float64).reshape(3)
                norm = np.linalg.norm(d)
                if not np.isfinite(norm) or norm == 0:
                    raise ValueError(f"{kind} attachment needs a non-zero direction")
                d = d / norm
                Q = np.eye(3) - np.outer(d, d) if kind == "plane" else np.outer(d, d)
            for v in ids.tolist():
                P[v] = Q if v not in P else P[v] @ Q
        verts = np.array(sorted(P), dtype=np.int64)
        mats = np.array([P[v] for v in verts.tolist()]).reshape(-1, 3, 3)
        return Attachments(verts, mats)

    def project(self, G: np.ndarray) -> np.ndarray:
        """Project ``G : (n, 3)`` onto the feasible directions, in place; returns ``G``."""
        if len(self.vertices):
            G[self.vertices] = np.einsum("pij,pj->pi", self.P, G[self.vertices])
        return G

    @property
    def pinned(self) -> np.ndarray:
        """``(q,) int64`` vertices with no freedom left."""
        return self.vertices[np.abs(self.P).reshape(len(self.P), -1).max(axis=1) == 0] if len(self.P) else self.vertices
