"""growth.axis_frames: the smooth default frame of hot surfaces and global growth."""

from __future__ import annotations

import numpy as np

from growcli import growth
from growcli.mesh import build_topology, vertex_normals
from growcli.primitives import cylinder, disc, icosphere


def _line_angles(U: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Angle between the frame lines (u and -u are the same line) at the two ends of each edge."""
    return np.degrees(np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", U[E[:, 0]], U[E[:, 1]])), 0, 1)))


def test_frames_are_tangent_unit_and_follow_the_meridians_of_a_cylinder():
    V, F = cylinder(0.5, 2.0, 0.1)
    N = vertex_normals(V, F)
    U = growth.axis_frames(N)
    assert np.allclose(np.linalg.norm(U, axis=1), 1) and np.abs(np.einsum("ij,ij->i", U, N)).max() < 1e-12
    tilt = np.degrees(np.arccos(np.abs(U[:, 2])))
    rim = (V[:, 2] < 1e-9) | (V[:, 2] > 2.0 - 1e-9)  # open ends: their vertex normals lean out
    assert tilt[~rim].max() < 0.1 and tilt.max() < 1.0  # every meridian, azimuths 0 and 180 included


def test_a_flat_sheet_facing_the_axis_takes_the_second_axis():
    V, F = disc(1.0, 0.1)
    assert np.allclose(growth.axis_frames(vertex_normals(V, F)), [1.0, 0.0, 0.0])


def test_frames_on_a_sphere_are_continuous_away_from_the_two_poles():
    V, F = icosphere(1.0, edge=0.05)
    U = growth.axis_frames(vertex_normals(V, F))
    E = build_topology(F, len(V)).E
    # Meridians turn by about h / rho radians across an edge of length h at distance rho from the
    # axis: a continuous field stays within that everywhere but at its two singular points.
    h = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    rho = np.linalg.norm(V[E].mean(axis=1)[:, :2], axis=1)
    away = rho > 0.1
    bound = 1.5 * np.degrees(h[away] / rho[away])
    assert (_line_angles(U, E)[away] < bound).all()
    # The world-axis choice this replaces jumps by ~90 degrees between neighbours.
    assert (_line_angles(growth.tangent_frames(vertex_normals(V, F)), E)[away] > 60.0).any()
