"""Tropism (issue 23): a tracked tip's anchor biased towards a direction, decaying with branch order,
plus a seeded per-tip wander (growcli/tools/apex.py)."""

from __future__ import annotations

import numpy as np
import pytest

from growcli.mesh import vertex_areas, vertex_normals
from growcli.primitives import make_primitive
from growcli.rules import tool_rng
from growcli.tools.apex import tip_vertex, tropism_bias, wander_direction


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
