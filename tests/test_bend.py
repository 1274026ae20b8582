"""Growth of the rest curvature: the tools' ``bend`` rate (docs/engine.md, "Bend").

A tool's ``bend`` changes ``H̄`` by ``bend · w · dt`` per step, ``w`` the per-vertex weight of its
growth (kernel, mask, intensity, activation); ``H̄`` has the bending energy's sign (``> 0`` convex on
the normal side, ``H = (κ1 + κ2) / 2``: ``1/R`` on a sphere with outward normals).

The behaviour. A free flat plate (flat rest metric) given ``H̄`` cannot take that curvature in both
directions (its Gauss curvature is held at 0 by the membrane, which is far stiffer than the bending
at thickness ``t``), so it curls into a cylinder of curvature ``κ`` about some axis, the ``κ`` that
minimises its bending energy over cylinders. For a plate whose energy density is ``(D'/2)(κ1² + κ2²
+ 2ν' κ1 κ2)`` against an isotropic rest curvature ``H̄ I`` (a bimetal strip), that is
``κ = (1 + ν') H̄``:

- the paper's ``mean_curvature`` form, ``2D Σ Ā_v (H_v − H̄_v)²``, is ``ν' = 1``: ``κ = 2H̄``, the
  cylinder's mean curvature ``κ / 2`` is ``H̄`` and the energy vanishes;
- the ``hinge`` form (discrete shells) has an exact linear term (Steiner's formula,
  ``Σ θ_e |ē| / 2 = ∫ H``) but on a mesh of near-equilateral rows it is about 2.8 times stiffer
  against cylindrical bending than against the spherical bending it is calibrated on (the factor
  docs/engine.md's wrinkle wavelength shows): ``ν' ≈ −1/3``, ``κ ≈ 2H̄/2.8 ≈ 0.7 H̄``. The test
  predicts ``κ`` from the hinge energy itself, as the minimiser over isometric cylinders of the plate
  mesh about the axis the solve chose, and checks the solved shape against it;
- the default ``shell`` form is the plate itself, ``ν' = ν``: tests/test_plate.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from growcli import growth, primitives
from growcli.output import meshfile
from growcli import recipe as rc
from growcli.cli import main
from growcli.mechanics import bending
from growcli.mesh import build_topology, edge_lengths, vertex_normals
from growcli.surface import Surface
from growcli.tools.toolset import ToolSet
from resume import interrupted_after_first_checkpoint

PLATE = """\
name: plate
seed: 1
mesh: {{shape: rectangle, width: 2.0, height: 1.0, edge: 0.08}}
material: {{young: 1.0, poisson: 0.3, thickness: {thickness}, bending: {form}}}
time: {{duration: 1.0, step: 0.1}}
solver: {{max_iterations: 3000}}
tools:
  - surface: {{name: all, region: {{all: true}}, bend: {bend}}}
output: {{formats: [ply]}}
"""


def _toolset(text: str, tmp_path: Path, shape: str = "rectangle, width: 2.0, height: 1.0, edge: 0.1"):
    p = tmp_path / "r.yaml"
    p.write_text(f"name: r\nmesh: {{shape: {shape}}}\ntime: {{duration: 1.0, step: 0.25}}\ntools:\n{text}")
    recipe = rc.load_recipe(p)
    V, F = primitives.rectangle(2.0, 1.0, 0.1)
    return ToolSet.from_recipe(recipe, Surface.from_mesh(V, F))


def test_a_surface_bend_rate_is_weighted_like_its_growth(tmp_path):
    ts, surf = _toolset("  - surface: {name: s, region: {box: {center: [0.5, 0, 0], size: [1.2, 2, 1]}}, bend: 0.8,\n"
                        "      intensity: 0.5, activation: {keys: [[0, 0], [1, 1]]}}\n", tmp_path)
    logM, dK = ts.growth_field(surf, 0.0, 0.5)
    dH = growth.mean_bend_rate(dK, vertex_normals(surf.V, surf.F))
    inside = surf.V[:, 0] >= -0.1
    # mean intensity over [0, 0.5] of the ramp is 0.25; times intensity 0.5 and the rate
    assert dH[inside] == pytest.approx(0.8 * 0.5 * 0.25)
    assert not dH[~inside].any() and not logM.any()  # a bend-only tool grows no lengths


def test_spot_and_curve_bends_take_the_weight_of_their_growth(tmp_path):
    ts, surf = _toolset("  - spot: {name: a, at: {point: [-0.5, 0, 0]}, radius: 0.3, kernel: linear, bend: -2.0,\n"
                        "      growth: {d1: 2.0, d2: 2.0}}\n"
                        "  - curve: {name: c, points: [{point: [0.4, -0.3, 0]}, {point: [0.4, 0.3, 0]}], radius: 0.2,\n"
                        "      kernel: smooth, bend: 1.0, d_tangent: 2.0, d_normal: 2.0}\n", tmp_path)
    logM, dK = ts.growth_field(surf, 0.0, 0.25)
    dH = growth.mean_bend_rate(dK, vertex_normals(surf.V, surf.F))
    w = np.trace(logM, axis1=1, axis2=2) / (4 * np.log(2.0))  # isotropic doubling at weight w
    spot = surf.V[:, 0] < 0
    assert w[spot].max() == pytest.approx(1.0, abs=0.15) and (w[~spot] > 0.9).any()
    assert dH[spot] == pytest.approx(-2.0 * w[spot], abs=1e-12)
    assert dH[~spot] == pytest.approx(1.0 * w[~spot], abs=1e-12)
    assert (dH == 0).sum() > len(dH) / 2  # outside both kernels


def test_a_rigid_region_does_not_bend_and_a_rigid_bend_is_refused(tmp_path):
    ts, surf = _toolset("  - surface: {name: s, region: {all: true}, bend: 1.0}\n"
                        "  - surface: {name: r, region: {box: {center: [0.5, 0, 0], size: [1.2, 2, 1]}}, rigid: true}\n",
                        tmp_path)
    _, dK = ts.growth_field(surf, 0.0, 0.25)
    dH = growth.mean_bend_rate(dK, vertex_normals(surf.V, surf.F))
    assert not dH[surf.V[:, 0] >= -0.1].any() and dH[surf.V[:, 0] < -0.1] == pytest.approx(1.0)
    with pytest.raises(rc.RecipeError, match="rigid surface does not grow"):
        _toolset("  - surface: {name: r, region: {all: true}, rigid: true, bend: 1.0}\n", tmp_path)
    with pytest.raises(rc.RecipeError, match="a spot needs growth, bend or both"):
        _toolset("  - spot: {name: a, at: {point: [0, 0, 0]}, radius: 0.3}\n", tmp_path)


def plate(tmp_path: Path, form: str, bend: float, thickness: float) -> tuple[np.ndarray, np.ndarray, dict, Path]:
    p = tmp_path / f"plate_{form}.yaml"
    p.write_text(PLATE.format(form=form, bend=bend, thickness=thickness))
    out = tmp_path / form
    assert main(["run", str(p), "-o", str(out), "--quiet"]) == 0
    d = out / "plate"
    V, F, _ = meshfile.read_mesh(d / "plate.ply")
    return V, np.asarray(F, dtype=np.int64), json.loads((d / "manifest.json").read_text()), d


def cylinder(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, float, float, np.ndarray]:
    """``(axis, curvature, normals' spread along the axis, centre side)`` of a mesh that is a
    cylinder: the axis is the direction the unit normals do not vary along (smallest singular vector),
    the curvature that of the least-squares circle through the vertices projected along it; the side
    is, per vertex, the sign of ``(centre − x) · n`` (−1: the centre is behind the normal)."""
    N = vertex_normals(V, F)
    _, s, vt = np.linalg.svd(N, full_matrices=False)
    a = vt[-1]
    e1 = np.cross(a, np.eye(3)[np.argmin(np.abs(a))])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    x, y = V @ e1, V @ e2
    c = np.linalg.lstsq(np.c_[2 * x, 2 * y, np.ones_like(x)], x * x + y * y, rcond=None)[0]
    R = np.sqrt(c[2] + c[0] ** 2 + c[1] ** 2)
    C = c[0] * e1 + c[1] * e2
    Np = N - (N @ a)[:, None] * a
    Vp = V - (V @ a)[:, None] * a
    return a, 1.0 / R, s[-1] / np.sqrt(len(N)), np.sign(np.einsum("ij,ij->i", C - Vp, Np))


def _checks(man: dict, d: Path, H_bar: float) -> None:
    (frame,) = man["frames"]
    assert man["status"] == "done" and frame["capped_steps"] == 0 and frame["intersections"] == 0
    ck = np.load(d / "checkpoint.npz")
    assert ck["rest_H"] == pytest.approx(H_bar, rel=1e-12)  # bend · T, exactly


@pytest.mark.slow  # the non-default mean_curvature form, 3.9 CPU-seconds (the default shell form rolls in test_plate)
def test_free_plate_curls_to_the_rest_mean_curvature_under_the_mean_curvature_energy(tmp_path):
    H_bar = 0.5
    V, F, man, d = plate(tmp_path, "mean_curvature", H_bar, 0.004)
    _checks(man, d, H_bar)
    axis, k, spread, side = cylinder(V, F)
    assert spread < 0.01  # a cylinder: the normals do not turn along its axis
    assert k / 2 == pytest.approx(H_bar, rel=0.04)  # its mean curvature is H̄ (measured 0.976 H̄)
    assert np.all(side < 0)  # bend > 0: convex on the normal side, the centre behind the normal


def test_free_plate_curls_as_the_hinge_energy_predicts(tmp_path):
    H_bar = -1.0
    V, F, man, d = plate(tmp_path, "hinge", H_bar, 0.002)
    _checks(man, d, H_bar)
    axis, k, spread, side = cylinder(V, F)
    assert spread < 0.03
    assert np.all(side > 0)  # bend < 0: concave on the normal side, curled towards the normal
    # the prediction: the hinge energy's minimiser over isometric cylinders of the flat plate about
    # the coordinate axis the solve chose (its curvature along the other one)
    j = int(np.argmax(np.abs(axis)))
    assert abs(axis[j]) > 0.999 and j in (0, 1)
    V0, F0 = primitives.rectangle(2.0, 1.0, 0.08)
    topo = build_topology(F0, len(V0))
    params = bending.prepare(topo, edge_lengths(V0, topo.E), np.full(len(V0), H_bar), 1.0, 0.3, 0.002, "hinge")
    s = V0[:, 1 - j]

    def energy(kk: float) -> float:
        W = V0.copy()
        W[:, 1 - j], W[:, 2] = np.sin(kk * s) / kk, (1 - np.cos(kk * s)) / kk  # towards +z, the normal
        return bending.energy(W, params)[0]

    best = minimize_scalar(energy, bounds=(0.05, 3.0), method="bounded", options={"xatol": 1e-6}).x
    assert 0.6 < best / abs(H_bar) < 0.8  # the hinge form's ν' ≈ −1/3 (module notes)
    assert k == pytest.approx(best, rel=0.03)  # measured 0.663 against 0.667


@pytest.mark.parametrize("form", ["hinge", "shell"])
def test_a_bending_run_resumes_byte_identical(tmp_path, monkeypatch, form):
    text = PLATE.format(form=form, bend=-1.0, thickness=0.01).replace(
        "step: 0.1}", "step: 0.25, frames: {every: 0.5}}").replace("edge: 0.08", "edge: 0.2")
    p = tmp_path / "b.yaml"
    p.write_text(text)
    assert main(["run", str(p), "-o", str(tmp_path / "full"), "--quiet"]) == 0
    interrupted_after_first_checkpoint(p, tmp_path / "k", monkeypatch)
    assert main(["run", str(p), "-o", str(tmp_path / "k"), "--quiet", "--resume"]) == 0
    for name in ("plate.ply", "frames/plate.0001.ply", "frames/plate.0002.ply"):
        assert (tmp_path / "k" / "plate" / name).read_bytes() == (tmp_path / "full" / "plate" / name).read_bytes()
    a, b = (np.load(tmp_path / x / "plate" / "checkpoint.npz") for x in ("k", "full"))
    assert a["rest_H"].tobytes() == b["rest_H"].tobytes() and a["rest_H"].min() == pytest.approx(-1.0)
    assert a["rest_b"].tobytes() == b["rest_b"].tobytes() and a["rest_b"].min() < 0


def test_a_bend_tensor_is_in_the_tools_growth_frame(tmp_path):
    """``bend: {along, across}`` on a surface (its painted frame: +x on a flat sheet) and on a curve
    (its tangent, +y here): rate tensors ``w (along a aᵀ + across b bᵀ)``; the rest mean curvature
    takes half their trace."""
    ts, surf = _toolset("  - surface: {name: s, region: {all: true}, bend: {along: 0.8, across: 0.2}}\n", tmp_path)
    _, dK = ts.growth_field(surf, 0.0, 0.25)
    np.testing.assert_allclose(dK[:, 0, 0], 0.8, atol=1e-12)
    np.testing.assert_allclose(dK[:, 1, 1], 0.2, atol=1e-12)
    assert np.abs(dK[:, 0, 1]).max() < 1e-12 and np.abs(dK[:, 2]).max() < 1e-12
    assert growth.mean_bend_rate(dK, vertex_normals(surf.V, surf.F)) == pytest.approx(0.5)
    ts, surf = _toolset("  - curve: {name: c, points: [{point: [0, -0.4, 0]}, {point: [0, 0.4, 0]}], radius: 0.2,\n"
                        "      kernel: smooth, bend: {along: -3.0}, d_tangent: 1.0, d_normal: 1.0}\n", tmp_path)
    _, dK = ts.growth_field(surf, 0.0, 0.25)
    on = np.abs(dK).max(axis=(1, 2)) > 0
    assert on.any() and np.all(dK[on, 1, 1] < 0) and np.abs(dK[on, 0, 0]).max() < 1e-9 * np.abs(dK).max()


def test_rest_form_growth_keeps_the_shape_under_uniform_growth_and_adds_the_bend():
    """Uniform growth by ``s`` scales ``q̄`` by ``s`` (the rest curvature by ``1/s``, as ``H̄``); a bend
    tensor ``K`` adds ``Δt l̄² êᵀ K ê`` on every edge of a flat sheet."""
    from growcli.mechanics import shell

    V, F = primitives.rectangle(1.0, 1.0, 0.2)
    surf = Surface.from_mesh(V, F)
    topo = surf.topo
    N = vertex_normals(V, F)
    q0 = shell.isotropic_rest_b(topo, surf.rest_len, np.full(len(V), 0.7))
    logM = growth.uniform_log_tensor(N, 1.5)
    rest, _ = growth.grow(V, F, topo.E, surf.rest_len, surf.rest_H, logM, 0.5)
    q = growth.grow_rest_form(V, topo, q0, surf.rest_len, rest, logM, 0.5)
    s = 1.5**0.5
    np.testing.assert_allclose(rest, s * surf.rest_len, rtol=1e-12)
    np.testing.assert_allclose(q, s * q0, rtol=1e-12)
    K = np.zeros((len(V), 3, 3))
    K[:, 0, 0], K[:, 0, 1], K[:, 1, 0] = 2.0, 0.5, 0.5
    q = growth.grow_rest_form(V, topo, np.zeros((len(F), 3)), surf.rest_len, surf.rest_len, np.zeros_like(K), 0.25, K)
    e = (V[F[:, [2, 0, 1]]] - V[F[:, [1, 2, 0]]])
    np.testing.assert_allclose(q, 0.25 * np.einsum("tia,ab,tib->ti", e, K[0], e), atol=1e-14)
