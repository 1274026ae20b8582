"""Tropism (issue 23): a tracked tip's anchor biased towards a direction, decaying with branch order,
plus a seeded per-tip wander (growcli/tools/apex.py)."""

from __future__ import annotations

import numpy as np
import pytest

from growcli.mesh import vertex_areas, vertex_normals
from growcli.primitives import make_primitive
from growcli.rules import tool_rng
from growcli.tools.apex import RAMP, tip_vertex, tropism_bias, tropism_ramp, wander_direction


def _branch_along_x():
    """A horizontal branch: an ellipsoid elongated along +x, its tip at x = 1.5."""
    V, F = make_primitive("icosphere", radius=1.0, edge=0.1)
    V = V * [1.5, 0.3, 0.3]
    return V, vertex_normals(V, F), vertex_areas(V, F)


def test_an_upward_bias_moves_a_horizontal_tips_anchor_up_its_dome():
    V, VN, A = _branch_along_x()
    P = V[np.argmax(V[:, 0])]
    plain = tip_vertex(V, VN, A, P, 0.6)
    up = tip_vertex(V, VN, A, P, 0.6, bias=np.array([0.0, 0.0, 1.0]))
    down = tip_vertex(V, VN, A, P, 0.6, bias=np.array([0.0, 0.0, -1.0]))
    assert abs(V[plain, 2]) < 0.02  # on the axis without a bias
    assert V[up, 2] > 0.05 and V[down, 2] < -0.05  # on the flank facing the bias (measured ±0.061)
    assert VN[up] @ [1.0, 0.0, 0.0] > 0  # still a vertex facing the tip's heading
    # a bias along the heading changes nothing
    assert tip_vertex(V, VN, A, P, 0.6, bias=np.array([2.0, 0.0, 0.0])) == plain


def test_tropism_bias_decays_with_order_and_wanders_per_tip():
    b0 = tropism_bias([0, 0, 2], 1.0, 0.5, 0.0, 0, 7, (0,))
    b2 = tropism_bias([0, 0, 2], 1.0, 0.5, 0.0, 2, 7, (0, 1, 0))
    np.testing.assert_allclose(b0, [0, 0, 1]) and np.testing.assert_allclose(b2, [0, 0, 0.25])
    w = wander_direction(7, (0, 1))
    assert np.isclose(np.linalg.norm(w), 1.0)
    np.testing.assert_array_equal(w, wander_direction(7, (0, 1)))  # deterministic for a seed
    assert not np.allclose(w, wander_direction(7, (0, 2))) and not np.allclose(w, wander_direction(8, (0, 1)))
    np.testing.assert_allclose(tropism_bias([0, 0, 1], 0.0, 1.0, 0.3, 1, 7, (0, 1)), 0.3 * w)


def test_a_tip_near_another_feels_less_of_its_tropism():
    P, others = np.zeros(3), np.array([[0.2, 0, 0], [0, 3.0, 0]])
    assert tropism_ramp(P, others, 0.3) == 0.0  # within a radius of a sibling: none
    mid = 0.5 * (RAMP[0] + RAMP[1]) * 0.3
    assert tropism_ramp(P, np.array([[0, mid, 0], [0, 3.0, 0]]), 0.3) == pytest.approx(0.5)
    assert tropism_ramp(P, others[1:], 0.3) == 1.0 and tropism_ramp(P, np.empty((0, 3)), 0.3) == 1.0


def test_the_wander_stream_is_not_the_rules_stream():
    """The rules draw from ``SeedSequence(seed, spawn_key=lineage)``; the wander from its own, so
    adding a wander changes no rule draw (docs/rules.md, "Randomness")."""
    rng = tool_rng(7, (0, 1))
    x = rng.normal(size=3)
    assert not np.allclose(x / np.linalg.norm(x), wander_direction(7, (0, 1)))


@pytest.mark.parametrize("bad", [{"decay": 1.5}, {"strength": -1}, {"direction": [0, 0, 0]}])
def test_bad_tropism_fields_are_refused(bad):
    from growcli.recipe import Recipe

    spot = {"name": "s", "at": {"point": [0, 0, 0]}, "radius": 0.3, "growth": {"d1": 2, "d2": 2},
            "track": True, "tropism": bad}
    with pytest.raises(Exception, match="tropism"):
        Recipe.model_validate({"name": "t", "mesh": {"shape": "disc", "radius": 1.0, "edge": 0.2},
                               "time": {"duration": 1.0, "step": 0.1}, "tools": [{"spot": spot}]})


# ---- staghorn_coral at a reduced size ---------------------------------------------------------

# The tropism run is the one tests/test_gallery.py's no-bulb check asks for (conftest.py ``shipped``).
STAGHORN_SIZE = ("mesh.edge=0.085", "time.step=0.25", "output.attributes=[branch]")


def _grow_staghorn(shipped, *sets: str):
    """``(manifest, final PLY vertices, checkpoint arrays, tool state)`` of the coral at edge 0.085."""
    import json

    from growcli.output import meshfile
    from growcli.output import state as io

    d = shipped("staghorn_coral", *STAGHORN_SIZE, *sets)
    arrays, meta = io.load_checkpoint(d / "checkpoint.npz")
    V_out, _, attrs = meshfile.read_mesh(d / "staghorn_coral.ply")
    np.testing.assert_array_equal(attrs["branch"], arrays["field.branch"])  # the branch order, written
    return json.loads((d / "manifest.json").read_text()), V_out, arrays, meta


def tip_angles(arrays, meta) -> np.ndarray:
    """Degrees from up of every live tip's direction: from the centroid of the surface 0.3–0.5 from
    its anchor (the branch behind it) to the anchor."""
    V, F = arrays["V"], arrays["F"]
    out = []
    for s in meta["tools"]["spots"]:
        if not s["enabled"]:
            continue
        P = arrays["anchor_bary"][s["anchor"]] @ V[F[arrays["anchor_face"][s["anchor"]]]]
        d = np.linalg.norm(V - P, axis=1)
        h = P - V[(d > 0.3) & (d < 0.5)].mean(axis=0)
        out.append(np.degrees(np.arccos(h[2] / np.linalg.norm(h))))
    return np.array(out)


@pytest.mark.e2e
def test_staghorn_branches_turn_up_and_splay_without_their_tropism(shipped):
    m, V_out, arrays, meta = _grow_staghorn(shipped)
    assert m["status"] == "done" and all(f["intersections"] == 0 for f in m["frames"])
    on = tip_angles(arrays, meta)
    m0, _, arrays0, meta0 = _grow_staghorn(shipped, "tools.0.spot.tropism.strength=0",
                                           "tools.0.spot.tropism.wander=0")
    off = tip_angles(arrays0, meta0)
    assert len(on) >= 3 and len(off) >= 3, (on, off)
    assert on.mean() < 30.0 and off.mean() > 60.0, (on, off)
    # grown from the ground: the holdfast is the base, no bulb under the coral, origin at the base
    V = arrays["V"]
    z0, z1 = V[:, 2].min(), V[:, 2].max()
    low = V[V[:, 2] <= z0 + 0.1 * (z1 - z0)]
    base = 2 * 0.6  # the holdfast's diameter
    assert np.ptp(low[:, :2], axis=0).max() <= 2 * base
    assert abs(V_out[:, 2].min()) <= 0.085
    # branch order per vertex: the holdfast and stalk 0, each live tip's apex its own depth
    order = arrays["field.branch"]
    assert set(np.unique(order).tolist()) == {0, 1, 2}
    assert (order[V[:, 2] < 0.1] == 0).all()
    for s in meta["tools"]["spots"]:
        if s["enabled"]:
            P = arrays["anchor_bary"][s["anchor"]] @ V[arrays["F"][arrays["anchor_face"][s["anchor"]]]]
            assert order[np.argmin(np.linalg.norm(V - P, axis=1))] == len(s["lineage"]) - 1
