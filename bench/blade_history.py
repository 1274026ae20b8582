"""Per frame, per leaf blade of a run: what shape it is in and what touches it, to find why a blade on
the plant bends or folds where a lone one (bench/lone_blade.py) stays flat.

    .venv/bin/python bench/blade_history.py RUN_DIR [LEAF_ID ...]

Reads RUN_DIR/frames/*.ply (run with ``--set time.frames.every=STEP`` for one frame per step; the
frames need ``leaf_id`` in ``output.attributes``). For each blade (all, or the ids given) and frame:
its length, thickness / length (growcli.tools.leaves.blade_extents), the part of it a quadric of the
whole blade explains and the waves off it (as bench/blade_shape.py), ``kink`` the angle in degrees
between its first fifth (from the base, the petiole) and the rest (a blade bent at its petiole),
``fold`` the angle between the normals of its two halves either side of the midline (a blade folded
about its midrib), ``stem`` the nearest stem vertex to the blade beyond its first fifth, ``other``
the nearest vertex of another blade (contact acts under ``contact.distance``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from growcli.tools.leaves import blade_extents


def spread(a: np.ndarray) -> float:
    return float(np.percentile(a, 98) - np.percentile(a, 2))


def plane_normal(P: np.ndarray) -> np.ndarray:
    return np.linalg.svd(P - P.mean(axis=0), full_matrices=False)[2][2]


def blade_state(V: np.ndarray, lid: np.ndarray, k: int) -> dict:
    P = V[lid == k]
    stem = V[lid == 0]
    near = cKDTree(stem).query(P)[0]
    base = P[near <= near.min() + 0.01].mean(axis=0)  # the base row, seated on the stem
    L, W, T = blade_extents(P)
    Q = P - P.mean(axis=0)
    Vt = np.linalg.svd(Q, full_matrices=False)[2]
    x, y, z = (Q @ Vt.T).T
    if np.dot((base - P.mean(axis=0)), Vt[0]) > 0:  # x from the base to the tip
        x, y = -x, -y
    X = np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=1)
    zq = X @ np.linalg.lstsq(X, z, rcond=None)[0]
    x0 = x.min() + 0.2 * np.ptp(x)
    pet, lam = P[x <= x0], P[x > x0]
    a = pet.mean(axis=0) - base
    b = lam.mean(axis=0) - pet.mean(axis=0)
    kink = np.degrees(np.arccos(np.clip(a @ b / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-300), -1, 1)))
    n1, n2 = plane_normal(lam[y[x > x0] > 0]), plane_normal(lam[y[x > x0] < 0])
    fold = np.degrees(np.arccos(min(1.0, abs(float(n1 @ n2)))))
    others = V[(lid != k) & (lid != 0)]
    d_other = cKDTree(others).query(lam)[0].min() if len(others) else np.inf
    return {"L": L, "T/L": T / L, "quad": spread(zq) / L, "waves": spread(z - zq) / L, "kink": kink,
            "fold": fold, "stem": cKDTree(stem).query(lam)[0].min(), "other": d_other, "n": len(P)}


def main(argv: list[str]) -> None:
    run = Path(argv[0])
    want = {int(a) for a in argv[1:]}
    for path in sorted((run / "frames").glob("*.ply")):
        m = trimesh.load(path, process=False)
        V = np.asarray(m.vertices)
        lid = np.rint(np.asarray(m.metadata["_ply_raw"]["vertex"]["data"]["leaf_id"])).astype(int)
        ks = sorted(set(lid.tolist()) - {0})
        for k in ks:
            if want and k not in want:
                continue
            s = blade_state(V, lid, k)
            print(f"{path.stem} blade {k}: " + " ".join(f"{a} {b:.3f}" if isinstance(b, float) else f"{a} {b}"
                                                       for a, b in s.items()), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
