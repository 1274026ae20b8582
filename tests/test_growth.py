"""growth.axis_frames: the smooth default frame of hot surfaces and global growth."""

from __future__ import annotations

import numpy as np
import pytest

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


CYLINDER = """\
name: cyl
seed: 1
mesh: {shape: cylinder, radius: 0.5, height: 1.0, edge: 0.1}
material: {thickness: 0.02, pressure: 0.0}
time: {duration: 1.0, step: 0.5}
growth: GROWTH
output: {formats: [ply], preview: false}
"""


def _grown_cylinder(tmp_path, growth_text):
    import trimesh

    from growcli.cli import main

    r = tmp_path / "cyl.yaml"
    r.write_text(CYLINDER.replace("GROWTH", growth_text))
    assert main(["run", str(r), "-o", str(tmp_path / "o"), "--quiet"]) == 0
    return trimesh.load(tmp_path / "o" / "cyl" / "cyl.ply", process=False).vertices


def test_axial_growth_of_a_cylinder_lengthens_every_meridian_and_keeps_the_section_round(tmp_path):
    V = _grown_cylinder(tmp_path, "{d1: 1.3, d2: 1.0}")
    az = np.arctan2(V[:, 1], V[:, 0])
    sector = np.floor((az + np.pi) / (2 * np.pi) * 24).astype(int) % 24
    length = np.array([np.ptp(V[sector == k, 2]) for k in range(24)])  # initial height 1
    assert np.abs(length / 1.3 - 1).max() < 0.005, length
    mid = np.abs(V[:, 2] - np.median(V[:, 2])) < 0.1
    r = np.linalg.norm(V[mid, :2], axis=1)
    assert np.ptp(r) / r.mean() < 0.005 and abs(r.mean() / 0.5 - 1) < 0.005


@pytest.mark.parametrize("frame", [None, [1, 0, 0]])
def test_a_frame_axis_turns_the_growth_direction(tmp_path, frame):
    from growcli import recipe as rc
    from growcli.scene import initial_surface
    from growcli.tools.toolset import ToolSet

    r = tmp_path / "cyl.yaml"
    r.write_text(CYLINDER.replace("GROWTH", "{d1: 1.3, d2: 1.0" + ("" if frame is None else f", frame: {frame}") + "}"))
    recipe = rc.load_recipe(r)
    tools, surf = ToolSet.from_recipe(recipe, initial_surface(recipe))
    w, Q = np.linalg.eigh(tools.log_metric(surf, 0.0, 0.5))
    lead = Q[np.arange(len(w)), :, np.argmax(w, axis=1)]  # the d1 direction at each vertex
    N = vertex_normals(surf.V, surf.F)
    if frame is None:  # the default painted frame: +z, the cylinder's axis
        assert np.abs(lead[:, 2]).min() > 0.99
    else:  # x projected into the tangent planes of a z cylinder runs around it
        around = np.cross([0.0, 0.0, 1.0], N)
        around /= np.linalg.norm(around, axis=1, keepdims=True)
        off = np.abs(N[:, 1]) > 0.2  # where the normal is near ±x, x is nearly normal: the fallback decides
        assert np.abs(np.einsum("ij,ij->i", lead[off], around[off])).min() > 0.99


@pytest.mark.parametrize("rate, ratio, dt", [(1.6, 1.6, 0.1), (3.0, 0.5, 1.0), (1e3, 1e-3, 1.0), (1.0, 1.0, 0.1)])
def test_metric_exponential_matches_the_eigendecomposition(rate, ratio, dt):
    """The compiled scaling-and-squaring exponential against ``Q exp(w) Qᵀ``, from a null tensor up
    to the recipe's extreme growth factors (1e3 one way, 1e-3 the other)."""
    V, F = icosphere(1.0, 0.2)
    N = vertex_normals(V, F)
    w = np.random.default_rng(1).random(len(V))
    logM = growth.log_tensor(rate, ratio, 0.3, growth.tangent_frames(N), N, weight=w)
    lam, Q = np.linalg.eigh(dt * logM)
    ref = np.einsum("nij,nj,nkj->nik", Q, np.exp(lam), Q)
    got = growth.metric_exp(logM, dt)
    assert np.abs(got - ref).max() <= 1e-13 * np.abs(ref).max()
    assert np.array_equal(got, np.swapaxes(got, 1, 2))


def test_an_edge_with_no_direction_grows_by_the_mean_tangential_stretch():
    """An edge whose tips are at one point (or that lies along the normal) has no direction to measure
    its growth along: it grows by the mean over tangent directions, not by 0 (a plant's blade base
    once reached two tips at one point, and a factor of 0 made its rest length 0, which no triangle
    has: the next step died on a division by zero)."""
    V = np.array([[0.0, 0, 0], [0.0, 0, 0], [1.0, 0, 0], [0.0, 0, 1.0]])
    E = np.array([[0, 1], [0, 2], [0, 3]])
    N = np.tile([0.0, 0, 1], (4, 1))
    logM = np.zeros((4, 3, 3))
    logM[:, 0, 0], logM[:, 1, 1] = np.log(4.0), np.log(2.25)  # stretch² 4 along x, 2.25 along y, per unit time
    g = growth.edge_growth(V, E, logM, 1.0, N)
    mean = np.sqrt(0.5 * (4.0 + 2.25))
    assert g[0] == pytest.approx(mean) and g[2] == pytest.approx(mean)  # coincident tips; along the normal
    assert g[1] == pytest.approx(2.0)  # a measurable direction is unchanged: along x
