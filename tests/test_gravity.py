"""The weight load (growcli/mechanics/gravity.py) against analytic cases, and the recipe's refusal of
a body nothing holds. Its finite-difference gradient test is in tests/test_energies.py."""

from __future__ import annotations

import numpy as np
import pytest

from growcli.cli import main
from growcli.mechanics import bending
from growcli.mechanics.constraints import Attachments
from growcli.mechanics.gravity import Gravity, line_blocks, unheld_part
from growcli.mechanics.objective import Material, Objective
from growcli.mechanics.solver import SolverOptions, solve
from growcli.mesh import build_topology, edge_lengths
from growcli.primitives import rectangle

# A weight is a small force next to the membrane's Y t h̄ (the default force stop): these solves are
# asked for the equilibrium, not the first state under the default tolerance.
TIGHT = SolverOptions(max_iterations=5000, force_tol=1e-12, tol=1e-15)


def strip(length: float, width: float, edge: float):
    V, F = rectangle(length, width, edge)
    V[:, 0] += length / 2  # x in [0, length]
    topo = build_topology(F, len(V))
    return V, F, topo, edge_lengths(V, topo.E)


def test_a_hanging_strip_stretches_by_its_own_weight():
    """Pinned at its top end and hanging along the weight, a strip of self-weight ``w`` per area
    stretches by ``w L² / (2 Y t)`` (the weight below each section, over ``Y t``)."""
    L, t, w = 1.0, 0.01, 2e-5
    V, F, topo, rest = strip(L, 0.1, 0.025)
    top = np.flatnonzero(V[:, 0] > L - 1e-9)
    obj = Objective(topo, rest, np.zeros(len(V)), Material(thickness=t, blocks={"gravity": Gravity(w, (-1.0, 0.0, 0.0))}),
                    attachments=Attachments.build(len(V), [("pin", top, None)]))
    X, rep = solve(obj, V.copy(), TIGHT)
    assert rep.stop != "max_iterations"
    bottom = V[:, 0] < 1e-9
    stretch = float((V[bottom, 0] - X[bottom, 0]).mean())
    assert stretch == pytest.approx(w * L**2 / (2 * 1.0 * t), rel=0.01)
    assert np.abs(X[:, 2]).max() < 1e-12  # nothing pulls it out of its plane


def cantilever(form: str, t: float, w: float, edge: float = 0.025, poisson: float = 0.3):
    """A 1 x 0.2 strip clamped at x = 0 (two rows pinned), sagging under its weight along -z."""
    V, F, topo, rest = strip(1.0, 0.2, edge)
    clamp = np.flatnonzero(V[:, 0] < 0.6 * edge)
    mat = Material(thickness=t, poisson=poisson, bending=form, blocks={"gravity": Gravity(w)})
    obj = Objective(topo, rest, np.zeros(len(V)), mat,
                    attachments=Attachments.build(len(V), [("pin", clamp, None)]))
    X, rep = solve(obj, V.copy(), TIGHT)
    assert rep.stop != "max_iterations"
    return V, X, topo, rest


def test_a_cantilever_sags_as_a_plate_under_its_weight():
    """Small sag of a clamped strip under its weight: ``z(x) = w x² (x² − 4Lx + 6L²) / (24 D)``, tip
    ``w L⁴ / (8 D)``, linear in ``w`` and in ``1 / t³``. ``D`` is the rigidity the hinge bending has
    on this mesh in cylindrical bending (about 2.8 x the plate's ``Y t³ / 12(1 − ν²)``: its energy on
    an imposed cylinder, measured here; docs/engine.md notes the same factor on the wrinkle strip)."""
    t, w = 0.01, 1.5e-8
    V, X, topo, rest = cantilever("hinge", t, w)
    tip = V[:, 0] > 1.0 - 1e-9
    sag = -float(X[tip, 2].mean())
    # the mesh's rigidity along x, from the energy of a cylinder of curvature k: ½ D k² A
    k, C = 0.5, V.copy()
    C[:, 2] = 0.5 * k * C[:, 0] ** 2
    P = bending.prepare(topo, rest, np.zeros(len(V)), 1.0, 0.3, t, "hinge")
    D = bending.energy(C, P)[0] / (0.5 * k * k * 0.2)
    assert 2.0 < D / bending.bending_stiffness(1.0, 0.3, t) < 3.5
    assert sag == pytest.approx(w / (8 * D), rel=0.08)
    # the deflected shape is the plate's (normalised by the tip sag), along the strip's midline
    mid = np.abs(V[:, 1]) < 0.03
    x = V[mid, 0]
    shape = x**2 * (x**2 - 4 * x + 6) / 3.0
    assert np.abs(-X[mid, 2] / sag - shape).max() < 0.06
    # twice the weight, twice the sag; twice the thickness takes eight times the weight to sag as much
    sag2 = -float(cantilever("hinge", t, 2 * w)[1][tip, 2].mean())
    sag8 = -float(cantilever("hinge", 2 * t, 8 * w)[1][tip, 2].mean())
    assert sag2 / sag == pytest.approx(2.0, rel=0.01)
    assert sag8 / sag == pytest.approx(1.0, rel=0.02)


def test_a_cantilever_sags_as_the_plate_with_the_shell_form():
    """The default ``shell`` bending, ν = 0: the tip sags ``w L⁴ / (8 D)`` with the plate's own
    ``D = Y t³ / 12`` and ``L`` the free length beyond the pinned rows (measured 1.000 of it; 0.951 of
    the whole strip's, ``(1 − 0.0125)⁴``), along the plate's deflected shape, and the strip does not
    curl across its width (a plate with ν = 0 has no anticlastic or synclastic curvature: measured
    under 0.1 % of the curvature along it)."""
    t, w = 0.01, 1.5e-8
    V, X, topo, rest = cantilever("shell", t, w, poisson=0.0)
    D = bending.bending_stiffness(1.0, 0.0, t)
    tip = V[:, 0] > 1.0 - 1e-9
    sag = -float(X[tip, 2].mean())
    free = 1.0 - V[V[:, 0] < 0.6 * 0.025, 0].max()
    assert sag == pytest.approx(w * free**4 / (8 * D), rel=0.05)
    mid = np.abs(V[:, 1]) < 0.03
    x = V[mid, 0]
    assert np.abs(-X[mid, 2] / sag - x**2 * (x**2 - 4 * x + 6) / 3.0).max() < 0.06
    # curvature across the width (a parabola in y fitted at each section) against the curvature along
    # it there, w (L − x)² / (2D), over the middle of the strip
    ratios = []
    for x0 in (0.3, 0.5, 0.7):
        sec = np.abs(V[:, 0] - x0) < 0.02
        c = np.polyfit(V[sec, 1], X[sec, 2], 2)[0]
        ratios.append(2 * c / (w * (1 - x0) ** 2 / (2 * D)))
    assert np.abs(ratios).max() < 0.01, ratios


def test_the_weight_grows_with_the_matter_growth_adds():
    V, F, topo, rest = strip(1.0, 0.5, 0.1)
    w = 1e-3
    for s in (1.0, 1.3):
        obj = Objective(topo, rest * s, np.zeros(len(V)), Material(blocks={"gravity": Gravity(w, (0, 0, -2))}),
                        attachments=Attachments.build(len(V), [("pin", [0], None)]))
        G = np.zeros_like(V)
        obj.linearise(V)
        for term in obj.energy_terms:
            if term.name == "gravity":
                term.energy(V, G)
        # total force: w times the rest area (scaled by s² when growth scaled every rest length by s)
        assert G.sum(axis=0) == pytest.approx([0.0, 0.0, w * 0.5 * s * s], rel=1e-9, abs=1e-15)
        assert "gravity" in obj.terms(V)


def test_the_potential_is_measured_from_the_start_of_the_sub_step():
    V, F, topo, rest = strip(1.0, 0.5, 0.1)
    obj = Objective(topo, rest, np.zeros(len(V)), Material(blocks={"gravity": Gravity(1e-3)}),
                    attachments=Attachments.build(len(V), [("pin", [0], None)]))
    far = V + np.array([0.0, 0.0, 100.0])
    obj.linearise(far)
    assert obj.terms(far)["gravity"] == 0.0
    assert obj.terms(far - [0, 0, 1.0])["gravity"] == pytest.approx(-1e-3 * 0.5, rel=1e-9)  # w A Δz


def test_what_holds_a_body_against_its_weight():
    g = (0.0, 0.0, -1.0)
    assert np.allclose(unheld_part(g, []), g)
    assert np.allclose(unheld_part(g, [(0, 0, 5.0)]), 0)  # a plane across the weight
    assert np.allclose(unheld_part(g, [(1.0, 0, 0)]), g)  # a plane along it: it slides down
    assert np.allclose(unheld_part(g, line_blocks((1.0, 0, 0))), 0)  # a horizontal line
    assert np.allclose(unheld_part(g, line_blocks((0, 0, 1.0))), g)  # a vertical line
    # a tilted plane leaves the weight's part along its slope
    n = np.array([1.0, 0.0, 1.0]) / np.sqrt(2)
    assert np.allclose(unheld_part(g, [n]), np.array(g) - (np.array(g) @ n) * n)
    # two tilted planes together hold it
    assert np.allclose(unheld_part(g, [n, (-1.0, 0.0, 1.0)]), 0)


RECIPE = """\
name: hang
mesh: {shape: rectangle, width: 1.0, height: 0.2, edge: 0.1}
time: {duration: 0.2, step: 0.1}
material: {thickness: 0.01, gravity: {weight: 1.0e-5}}
"""


@pytest.mark.parametrize("holder, held", [
    ("", False),
    ("constraints: [{pin: {select: {vertex: 0}}}]", True),
    ("colliders: [{plane: {point: [0, 0, -1], normal: [0, 0, 1]}}]", True),
    ("colliders: [{plane: {point: [0, 0, 1], normal: [0, 0, -1]}}]", False),  # a ceiling: the weight pulls off it
    ("material: {thickness: 0.01, gravity: {weight: 1.0e-5, direction: [1, 0, 0]}}\n"
     "colliders: [{plane: {point: [0, 0, -1], normal: [0, 0, 1]}}]", False),  # it slides along the floor
    ("material: {thickness: 0.01, gravity: {weight: 1.0e-5, direction: [1, 0, -1]}}\n"
     "colliders: [{plane: {point: [0, 0, -1], normal: [0, 0, 1]}}]", False),  # a frictionless floor: it slides
    ("colliders: [{box: {center: [0, 0, -1], size: [2, 2, 1]}}]", True),
    ("constraints: [{plane: {select: {all: true}, normal: [0, 0, 1]}}]", True),
    ("constraints: [{plane: {select: {all: true}, normal: [0, 1, 0]}}]", False),
    ("constraints: [{line: {select: {vertex: 0}, direction: [1, 0, 0]}}]", True),
    ("material: {thickness: 0.01, gravity: {weight: 1.0e-5, direction: [1, 0, 0]}}\n"
     "constraints: [{line: {select: {vertex: 0}, direction: [1, 0, 0]}}]", False),
    ("material: {thickness: 0.01, gravity: {weight: 1.0e-5}, foundation: {wavelength: 0.5}}", True),
])
def test_a_body_nothing_holds_against_its_weight_is_refused(tmp_path, capsys, holder, held):
    text = RECIPE
    if holder.startswith("material:"):
        text = text.replace("material: {thickness: 0.01, gravity: {weight: 1.0e-5}}\n", "")
    path = tmp_path / "hang.yaml"
    path.write_text(text + holder + "\n")
    code = main(["validate", str(path)])
    err = capsys.readouterr().err
    if held:
        assert code == 0, err
    else:
        assert code == 2 and "Traceback" not in err
        assert f"{path}:" in err and "material.gravity: nothing holds the body against its weight" in err


@pytest.mark.slow  # a whole run through the CLI, ~5500 iterations on ~330 vertices: 20 CPU-seconds
def test_an_unpinned_sheet_falls_onto_a_box_and_drapes(tmp_path):
    """Nothing pins the sheet: the box alone holds it. The weight is a net force, which the
    preconditioner's translation mode (held by a 1e-9 diagonal) amplified into a first trial step
    that carried the sheet through the box and below it, where the weight lowered the energy without
    bound (the run failed as an energy blow-up).

    Edge 0.1: at 0.15 (two edges over the 0.3 overhang, the bending length ``(D / w)^⅓`` 0.08 half
    an edge) the solve under the shell's ``tan(θ/2)`` mid-edge normal ended on its 15000-iteration
    cap (under the normalised-mean normal it took ~2000); at 0.1 it ends on the energy stop in 5477."""
    import trimesh

    path = tmp_path / "drape.yaml"
    path.write_text("""\
name: drape
mesh: {shape: rectangle, width: 1.6, height: 1.6, edge: 0.1}
material: {thickness: 0.01, gravity: {weight: 2.0e-4}}
time: {duration: 0.4, step: 0.4}
solver: {perturbation: 1.0e-3, max_iterations: 15000}  # the fall and the drape over the box's edges take more than 6000
colliders: [{box: {center: [0, 0, -0.31], size: [1.0, 1.0, 0.6]}}]
""")
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "--quiet", "--strict"]) == 0
    V = np.asarray(trimesh.load(tmp_path / "out" / "drape" / "drape.ply", process=False).vertices)
    top = -0.01
    over = (np.abs(V[:, 0]) < 0.5) & (np.abs(V[:, 1]) < 0.5)
    assert V[over, 2].min() >= top - 1e-6  # none inside the box
    centre = (np.abs(V[:, 0]) < 0.3) & (np.abs(V[:, 1]) < 0.3)
    assert V[centre, 2].max() < top + 0.02  # it rests on the top
    corners = (np.abs(V[:, 0]) > 0.7) & (np.abs(V[:, 1]) > 0.7)
    assert corners.any() and V[corners, 2].max() < top - 0.1  # and hangs over its edges
    assert np.abs(V[:, :2].mean(axis=0)).max() < 0.05  # centred: it did not slide off
