"""The ``shell`` bending form against plate theory (docs/model.md, "Bending").

A free plate given a uniform isotropic rest curvature ``b̄ = H̄ ā`` cannot take it in both directions
(the membrane holds its Gauss curvature at 0): it rolls into a cylinder whose curvature minimises the
bending density ``D/2 ((κ1 − H̄)² + (κ2 − H̄)² + 2ν (κ1 − H̄)(κ2 − H̄))`` at ``κ2 = 0``:
``κ1 = (1 + ν) H̄``. With ``bend`` only along one direction (``b̄ = κ̄ e eᵀ``) the cylinder is the
rest shape itself: ``κ = κ̄``. Curvatures are measured by fitting a circle to the solved vertices of the
plate's middle half (away from the free edges along the roll, which curl in a boundary layer of width
``√(R t)``), never by the discrete form's own quantities.
"""

from __future__ import annotations

import numpy as np
import pytest

from growcli import primitives
from growcli.mechanics.objective import Material, Objective
from growcli.mechanics.solver import SolverOptions, solve
from growcli.mesh import build_topology, edge_lengths
from test_bend import cylinder

THICKNESS = 0.003  # H̄ W² / t ≈ 300: deep in the cylinder regime
OPTIONS = SolverOptions(max_iterations=20000, escapes=0, force_tol=1e-9, tol=1e-15)


def plate(degrees: float, edge: float) -> tuple[np.ndarray, np.ndarray]:
    """A 2 x 1 plate, long side along x, its mesh rows at ``degrees`` to it (the rectangle primitive,
    turned; at 30° cut out of a larger one, faces whose centroid is inside)."""
    if degrees == 0:
        return primitives.rectangle(2.0, 1.0, edge)
    if degrees == 90:
        V, F = primitives.rectangle(1.0, 2.0, edge)
        return V[:, [1, 0, 2]], F[:, [0, 2, 1]]  # mirrored: keep the normals +z
    V, F = primitives.rectangle(3.0, 3.0, edge)
    a = np.radians(degrees)
    P = V[:, :2] @ np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    c = P[F].mean(axis=1)
    F = F[(np.abs(c[:, 0]) < 1.0) & (np.abs(c[:, 1]) < 0.5)]
    used = np.unique(F)
    new = np.full(len(V), -1)
    new[used] = np.arange(len(used))
    return np.c_[P[used], np.zeros(len(used))], new[F]


def bulk_curvature(V0: np.ndarray, X: np.ndarray, F: np.ndarray) -> tuple[float, np.ndarray]:
    """Curvature of the circle fitted to the solved vertices ``X`` in the middle half of the plate
    along the cylinder's axis (rest positions ``V0``), and the axis."""
    axis, _, spread, _ = cylinder(X, F)
    assert spread < 0.03  # a cylinder: its normals do not turn along the axis
    u = V0[:, :2] @ axis[:2]
    mid = np.abs(u) < 0.25 * (u.max() - u.min())
    e1 = np.cross(axis, np.eye(3)[np.argmin(np.abs(axis))])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    x, y = X[mid] @ e1, X[mid] @ e2
    c = np.linalg.lstsq(np.c_[2 * x, 2 * y, np.ones_like(x)], x * x + y * y, rcond=None)[0]
    return 1.0 / np.sqrt(c[2] + c[0] ** 2 + c[1] ** 2), axis


def rolled(V: np.ndarray, F: np.ndarray, poisson: float, rest_b: np.ndarray | None, H: float = 0.0):
    """The free plate's equilibrium from a shallow roll along x (curling away from its +z normals)."""
    topo = build_topology(F, len(V))
    mat = Material(young=1.0, poisson=poisson, thickness=THICKNESS, bending="shell")
    obj = Objective(topo, edge_lengths(V, topo.E), np.full(len(V), H), mat, rest_b=rest_b)
    k0, s = 0.3, V[:, 0]
    X0 = V.copy()
    X0[:, 0], X0[:, 2] = np.sin(k0 * s) / k0, -(1 - np.cos(k0 * s)) / k0
    X, rep = solve(obj, X0, OPTIONS)
    assert rep.stop != "max_iterations"
    return X


# the fast loop checks the theory at 0.12; the finer meshes (1.4 and ~4 CPU-s a case) with make test
SIZES = [0.12, pytest.param(0.08, marks=pytest.mark.slow), pytest.param(0.05, marks=pytest.mark.slow)]


@pytest.mark.parametrize("edge", SIZES)
@pytest.mark.parametrize("degrees", [0, 30, 90])
@pytest.mark.parametrize("poisson", [0.0, 0.3])
def test_free_plate_with_isotropic_bend_rolls_to_one_plus_nu_times_it(poisson, degrees, edge):
    H = 1.0
    V, F = plate(degrees, edge)
    X = rolled(V, F, poisson, None, H)  # rest_b None: b̄ = H̄ ā
    k, axis = bulk_curvature(V, X, F)
    assert abs(axis[1]) > 0.99  # rolled along the long side
    assert k == pytest.approx((1 + poisson) * H, rel=0.05)
    assert np.all(cylinder(X, F)[3] < 0)  # bend > 0 is convex on the normal side: the centre is behind it


@pytest.mark.parametrize("degrees", [0, 30])
def test_free_plate_bent_along_one_direction_rolls_about_the_other(degrees):
    """``b̄ = κ̄ e_y e_yᵀ`` (a bend along the short side): a cylinder about x of curvature κ̄,
    whatever ν, where the isotropic bend rolls the plate the other way."""
    kappa = 1.5
    V, F = plate(degrees, 0.08)
    topo = build_topology(F, len(V))
    e = (V[F[:, [2, 0, 1]]] - V[F[:, [1, 2, 0]]])[..., 1]
    X0 = V.copy()
    X0[:, 1], X0[:, 2] = np.sin(0.3 * V[:, 1]) / 0.3, -(1 - np.cos(0.3 * V[:, 1])) / 0.3
    mat = Material(young=1.0, poisson=0.3, thickness=THICKNESS, bending="shell")
    obj = Objective(topo, edge_lengths(V, topo.E), np.zeros(len(V)), mat, rest_b=kappa * e**2)
    X, rep = solve(obj, X0, OPTIONS)
    k, axis = bulk_curvature(V, X, F)
    assert abs(axis[0]) > 0.99
    assert k == pytest.approx(kappa, rel=0.05)
