"""How different are the seeded variants of a batch? (issue 11: 8 seeds, 8 visibly different plants)

    .venv/bin/python bench/plant_variants.py outputs/gallery-batch/plant [R0]

For every pair of variants: the symmetric Chamfer distance between their final meshes' vertex sets
(the mean, over both sets, of each vertex's distance to the nearest vertex of the other), in units of
the seed sphere's radius ``R0`` (default 0.5, that of recipes/plant.yaml). Prints the matrix and the
smallest pairwise distance; two runs of one seed give 0 (runs are deterministic).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from growcli.output import state as io



from growcli.output import meshfile
def chamfer(A: np.ndarray, B: np.ndarray) -> float:
    """Symmetric mean nearest-neighbour distance between point sets ``A : (n, 3)`` and ``B : (m, 3)``."""
    return 0.5 * (float(cKDTree(B).query(A)[0].mean()) + float(cKDTree(A).query(B)[0].mean()))


def main(root: str, r0: float = 0.5) -> None:
    meshes = []
    for m in sorted(Path(root).glob("*/manifest.json")):
        data = json.loads(m.read_text())
        if data["status"] not in io.FINISHED:
            continue
        V, _, _ = meshfile.read_mesh(m.parent / data["final"])
        meshes.append((m.parent.name, data["seed"], V))
    n = len(meshes)
    D = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            D[i, j] = D[j, i] = chamfer(meshes[i][2], meshes[j][2]) / r0
    for (name, seed, V), row in zip(meshes, D):
        print(f"{name:>14} seed {seed:>20} {len(V):>6} vertices  " + " ".join(f"{x:.3f}" for x in row))
    off = D[~np.eye(n, dtype=bool)]
    print(f"{n} variants; smallest pairwise distance {off.min():.3f} R0, median {np.median(off):.3f} R0")


if __name__ == "__main__":
    main(sys.argv[1], *(float(x) for x in sys.argv[2:3]))
