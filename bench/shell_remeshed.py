"""How accurate the ``shell`` bending energy is on the meshes remeshing makes.

A flat disc is grown in its plane the way a recipe grows a sheet, non-uniformly (each round
stretches it radially by ``1 + 0.15 r²/R²`` and remeshes it to the target edge, 8 rounds), so its
triangles are the remesher's (splits, collapses, flips), not a grid's. On it, as
tests/test_shell.py does on regular and jittered grids, the energy of imposed cylinders (bent at
0-90 degrees to the x axis) and a sphere, pure bending (rest lengths the bent ones), over the
continuum plate's (``D κ² / 2`` and ``D (1 + ν) κ²``), on the faces off the boundary; first on the disc primitive the recipes start from::

    .venv/bin/python bench/shell_remeshed.py
"""

from __future__ import annotations

import numpy as np

from growcli.mechanics import shell
from growcli.mesh import build_topology, edge_lengths, rest_triangle_areas
from growcli.primitives import disc
from growcli.remeshing.remesh import mesh_quality, remesh

NU, YOUNG, T, R = 0.3, 1.0, 0.01, 2.0
D = YOUNG * T**3 / (12 * (1 - NU**2))


def remeshed_disc(radius: float = 0.5, edge: float = 0.02, rounds: int = 8) -> tuple[np.ndarray, np.ndarray]:
    V, F = disc(radius, edge)
    for _ in range(rounds):
        r2 = (V[:, 0] ** 2 + V[:, 1] ** 2) / radius**2
        V = V * np.c_[1 + 0.15 * r2, 1 + 0.15 * r2, np.ones(len(V))]
        topo = build_topology(F, len(V))
        res = remesh(V, F, edge_lengths(V, topo.E), np.zeros(len(V)), edge)
        V, F = res.V, res.F
        radius = float(np.hypot(V[:, 0], V[:, 1]).max())
    return V, F


def ratio(V: np.ndarray, F: np.ndarray, density: float) -> float:
    topo = build_topology(F, len(V))
    L = edge_lengths(V, topo.E)
    P = shell.prepare(topo, L, np.zeros((len(F), 3)), YOUNG, NU, T)
    q = shell.second_form(V, topo)
    e = 0.5 * np.einsum("ti,tij,tj->t", q, P.K, q)
    area = rest_triangle_areas(L, topo.FE)
    keep = ~topo.boundary_edges[topo.FE].any(axis=1)
    return float(e[keep].sum() / (density * area[keep].sum()))


def main() -> None:
    for rounds in (0, 8):
        report(*remeshed_disc(rounds=rounds), "the disc primitive" if rounds == 0 else f"remeshed {rounds} rounds")


def report(V: np.ndarray, F: np.ndarray, what: str) -> None:
    P = V[:, :2] - V[:, :2].mean(axis=0)
    q = mesh_quality(V, F)
    print(f"{what}: {len(V)} vertices, {len(F)} faces, min angle {q['min_angle_deg']:.1f} deg, "
          f"max valence {q['max_valence']}")
    r = np.hypot(P[:, 0], P[:, 1])
    s = np.where(r > 0, R * np.sin(r / R) / np.maximum(r, 1e-300), 1.0)
    sph = np.c_[P * s[:, None], R * np.cos(r / R) - R]
    print(f"  sphere: {ratio(sph, F, D * (1 + NU) / R**2):.4f}")
    for deg in (0, 15, 30, 45, 60, 90):
        a = np.radians(deg)
        d, o = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        u, v = P @ d, P @ o
        cyl = np.c_[(R * np.sin(u / R))[:, None] * d + v[:, None] * o, R * np.cos(u / R) - R]
        print(f"  cylinder {deg:2d} deg: {ratio(cyl, F, 0.5 * D / R**2):.4f}")


if __name__ == "__main__":
    main()
