"""What makes a blade thick: per leaf blade of a mesh, its thickness / length split into the part a
quadric (a cup, a curl, a saddle of the whole blade) explains and the waves off it.

    .venv/bin/python bench/blade_shape.py MESH.ply [MESH.ply ...]

Blades are the mesh's connected components other than the largest (the stem); each line gives its
triangles, length and width (growcli.tools.leaves.blade_extents), thickness / length, the 2–98 %
range of the best quadric ``z(x, y)`` over its principal axes and of the height off it, both over
the length, and margin / outline perimeter (growcli.tools.leaves.margin_and_outline).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import trimesh
from scipy.sparse.csgraph import connected_components

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from growcli.tools.leaves import blade_extents, margin_and_outline


def spread(a: np.ndarray) -> float:
    return float(np.percentile(a, 98) - np.percentile(a, 2))


def main(paths: list[str]) -> None:
    for path in paths:
        m = trimesh.load(path, process=False)
        V, F = np.asarray(m.vertices), np.asarray(m.faces)
        A = sp.coo_matrix((np.ones(F.size), (F.ravel(), np.roll(F, 1, axis=1).ravel())), shape=(len(V), len(V)))
        lab = connected_components(A, directed=False)[1]
        stem = np.bincount(lab).argmax()
        print(path)
        for c in sorted(set(lab.tolist()) - {int(stem)}):
            idx = np.flatnonzero(lab == c)
            fb = F[np.isin(F[:, 0], idx)]
            L, W, T = blade_extents(V[idx])
            Q = V[idx] - V[idx].mean(axis=0)
            _, _, Vt = np.linalg.svd(Q, full_matrices=False)
            x, y, z = (Q @ Vt.T).T
            X = np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=1)
            zq = X @ np.linalg.lstsq(X, z, rcond=None)[0]
            margin, outline = margin_and_outline(V, fb)
            print(f"  blade {c}: triangles {len(fb)} length {L:.3f} width {W:.3f} thickness/length {T / L:.3f} "
                  f"quadric/length {spread(zq) / L:.3f} waves/length {spread(z - zq) / L:.3f} "
                  f"margin/outline {margin / outline:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
