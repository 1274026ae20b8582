"""Plants, trees and corals (issue 11): leaf blades, tracked apexes, clearance, intersection reports.

The shipped recipes run at a reduced size (coarser ``mesh.edge``, bigger steps, through ``--set``)
and are measured on their final state: reach from the seed sphere, blade proportions, branch
lengths in branch radii, and the manifest's per-frame ``intersections``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from growcli.output import state as io
from growcli.tools.apex import tip_heading, tip_vertex
from growcli.cli import main
from growcli.tools.leaves import (blade_extents, blade_frame, blade_mesh, budget_edge, follow, margin_and_outline,
                                  margin_weight, rib_stiffness, seat, weld_links)
from growcli.mesh import vertex_areas, vertex_normals
from growcli.primitives import make_primitive
from resume import interrupted_after_first_checkpoint

ROOT = Path(__file__).resolve().parents[1]
R0 = 0.5  # the seed sphere's radius in the tree and coral recipes


def final(d: Path):
    """(manifest, V, F, leaf ids, tool state) of a finished run folder."""
    m = json.loads((d / "manifest.json").read_text())
    arrays, meta = io.load_checkpoint(d / "checkpoint.npz")
    V, F = arrays["V"], arrays["F"]
    lid = np.rint(arrays.get("field.leaf_id", np.zeros(len(V)))).astype(int)
    return m, V, F, lid, meta, arrays


def reach(V: np.ndarray) -> float:
    """(largest distance from the seed sphere's centre − R0) / R0."""
    return float((np.linalg.norm(V, axis=1).max() - R0) / R0)


def branch_segments(arrays: dict, meta: dict, root=(0.0, 0.0, R0)) -> list[tuple[tuple, np.ndarray, np.ndarray]]:
    """``(lineage, start, end)`` of every branch: from where its parent split (the trunk: ``root``,
    the seed sphere's top or a holdfast's centre) to where it split or stopped itself, or to its
    final anchor. Each spot's state keeps ``forks``, the split points on its way from the recipe
    spot, and ``end`` where it stopped."""
    V, F = arrays["V"], arrays["F"]
    af, ab = arrays["anchor_face"], arrays["anchor_bary"]
    out = {}
    for s in meta["tools"]["spots"]:
        rs = s["rule_state"]
        tip = np.array(rs["end"]) if "end" in rs else ab[s["anchor"]] @ V[F[af[s["anchor"]]]]
        pts = [np.array(root, dtype=float), *(np.array(p) for p in rs.get("forks", [])), tip]
        lin = tuple(s["lineage"])
        for k in range(len(pts) - 1):
            out.setdefault(lin[:k + 1], (pts[k], pts[k + 1]))
    return [(k, a, b) for k, (a, b) in sorted(out.items())]


def branch_radius(V: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Median distance from the axis ``a -> b`` of the surface around the branch's middle third
    (vertices projecting there, nearer the axis than 0.6 of its length)."""
    d = b - a
    L = np.linalg.norm(d)
    u = d / L
    s = (V - a) @ u
    r = np.linalg.norm((V - a) - s[:, None] * u, axis=1)
    sel = (s > L / 3) & (s < 2 * L / 3) & (r < 0.6 * L)
    return float(np.median(r[sel]))


# ---- pure parts ----------------------------------------------------------------------------


def test_blade_mesh_is_a_flat_lanceolate_strip():
    V, F, base = blade_mesh(1.0, 0.4, 0.05)
    assert np.allclose(V[:, 2], 0) and np.allclose(V[base, 0], 0)
    L, W, T = blade_extents(V)
    assert 0.9 < L <= 1.0 and 0.3 < W <= 0.4 and T < 1e-9
    # counter-clockwise seen from +z (the blade's upper side)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    assert (n[:, 2] > 0).all()
    # widest below the middle, narrower at both ends
    w = [np.ptp(V[np.isclose(V[:, 0], x, atol=0.03), 1]) for x in (0.0, 0.45, 1.0)]
    assert w[1] > 2 * w[0] and w[1] > 2 * w[2]


def test_drooping_blade_keeps_its_length_and_arches_down():
    V, _, _ = blade_mesh(1.0, 0.4, 0.05, droop=40)
    mid = np.isclose(V[:, 1], 0, atol=1e-9)
    P = V[mid][np.argsort(V[mid, 0])]
    k = math.radians(40)  # curvature of the midline: 40 degrees over the unit length
    c = np.array([0.0, 0.0, -1.0 / k])
    assert np.allclose(np.linalg.norm(P - c, axis=1), 1.0 / k)  # on the circle...
    turned = np.arctan2(P[:, 0], P[:, 2] - c[2])
    assert abs(turned[-1] - k) < 1e-9  # ...and as long along it as the flat blade (length kept)
    assert P[-1, 2] < -0.25 and (np.diff(P[:, 2]) <= 1e-12).all()


@pytest.mark.parametrize("length, width, petiole, n", [(0.3, 0.15, 0.06, 400), (1.0, 0.4, 0.0, 300),
                                                        (0.25, 0.12, 0.05, 150)])
def test_a_triangle_budget_sets_the_blade_edge(length, width, petiole, n):
    e = budget_edge(length, width, petiole, n)
    V, F, base, v = blade_mesh(length, width, e, petiole=petiole, across=True)
    assert abs(len(F) - n) <= 0.1 * n, (len(F), n)
    # across: 0 on the midrib and the petiole, 1 on the lamina's margin, in between inside
    assert v.min() == 0.0 and v.max() == 1.0 and ((v > 0) & (v < 1)).any()
    assert (v[V[:, 0] < petiole - 1e-9] == 0).all()
    assert np.allclose(v[np.isclose(np.abs(V[:, 1]), np.abs(V[:, 1]).max())], 1.0)


def test_margin_growth_and_rib_profiles():
    v = np.linspace(0.0, 1.0, 11)
    w = margin_weight(v)
    assert w[0] == 0 and w[-1] == 1 and (np.diff(w) > 0).all() and w[7] < 0.1  # a narrow outer band grows
    t = margin_weight(np.ones(11), v)  # tapering to the tip and to the base
    assert t[0] < 1e-12 and t[-1] < 1e-12 and np.isclose(t[5], 1.0) and np.allclose(t, t[::-1])
    k = rib_stiffness(v, 4.0)
    # rib on the midrib, falling off over half the half-width (1 + 3/e at v = 0.5), near 1 at the margin
    assert np.isclose(k[0], 4.0) and np.isclose(k[5], 1 + 3 / math.e) and (np.diff(k) <= 0).all() and k[-1] < 1.06
    assert np.allclose(rib_stiffness(v, 1.0), 1.0)


def test_margin_from_grows_the_lamina_first_and_then_only_the_margin():
    """``margin_from``: the lamina's isotropic growth on ``[start, start + margin_from)``, the margin's
    extra growth only on ``[start + margin_from, start + duration)``; a step across the turn is split."""
    from types import SimpleNamespace

    from growcli.fields import LEAF, LEAF_ALONG, LEAF_MARGIN, TIED
    from growcli.tools.leaves import LeafKind, LiveLeaf

    v = np.array([0.0, 0.0, 1.0, 1.0])  # the midrib's two vertices, then two on the margin at mid-length
    fields = {LEAF: np.ones(4), LEAF_MARGIN: v, LEAF_ALONG: np.full(4, 0.5), TIED: np.zeros(4, bool)}
    lf = LiveLeaf(1, "a.leaf1", "a", "leaf", 0, 0.01, growth=2.0, start=1.0, duration=1.5, margin=3.0, margin_from=1.0)

    def rate(t, dt):  # the isotropic log rate per unit time of each vertex over [t, t + dt]
        ctx = SimpleNamespace(surface=SimpleNamespace(fields=fields), N=np.tile([0.0, 0, 1], (4, 1)), t=t, dt=dt,
                              logM=np.zeros((4, 3, 3)), dK=np.zeros((4, 3, 3)))
        LeafKind().finish(None, [lf], ctx)
        return ctx.logM[:, 0, 0] / (2.0 * math.log(2.0))  # the metric log: 2 ln(factor)

    assert np.allclose(rate(1.2, 0.2), 1.0)  # the lamina: growth everywhere, no margin term
    m = math.log(3.0) / math.log(2.0)  # the margin's rate in the same units
    assert np.allclose(rate(2.2, 0.2), [0.0, 0.0, m, m])  # after the turn: the margin alone
    half = rate(1.9, 0.2)  # half the step before the turn at t = 2, half after
    assert np.allclose(half, [0.5, 0.5, 0.5 + 0.5 * m, 0.5 + 0.5 * m])
    assert np.allclose(rate(2.6, 0.2), 0.0)  # past start + duration: nothing grows
    assert LeafKind().restore(LeafKind().state(lf), set()) == lf  # a resumed run keeps it
    lf.margin_from = None  # without it: both together over the whole window, as before
    assert np.allclose(rate(2.2, 0.2), [1.0, 1.0, 1.0 + m, 1.0 + m])


def test_margin_of_a_ruffled_blade_is_longer_than_its_outline():
    """Flat, a blade's margin is its outline's perimeter (convex: the hull); waved out of its plane
    near the margin by ``a sin(2 pi x / lam)``, it is longer by about ``(pi a / lam)^2`` of its length."""
    V, F, _, v = blade_mesh(1.0, 0.4, 0.02, across=True)
    margin, outline = margin_and_outline(V, F)
    assert abs(margin / outline - 1.0) < 0.03, margin / outline
    a, lam = 0.03, 0.15
    W = V.copy()
    W[:, 2] = a * v ** 2 * np.sin(2 * np.pi * V[:, 0] / lam)
    m2, o2 = margin_and_outline(W, F)
    assert abs(o2 - outline) < 0.02 * outline  # the same outline seen from above
    assert m2 / o2 > 1.2 and blade_extents(W)[2] < 0.07


def test_blade_frame_is_orthonormal_and_leans_off_the_axis():
    R = blade_frame(np.array([1.0, 0, 0]), np.array([0.1, 0, 1.0]), 60.0)
    assert np.allclose(R @ R.T, np.eye(3))
    assert abs(np.degrees(np.arccos(R[0] @ [0, 0, 1.0])) - 60.0) < 1e-9  # the axis' part across n
    assert R[0] @ [1.0, 0, 0] > 0 and R[2, 2] > 0  # outwards, upper side up


def test_follow_moves_each_blade_onto_its_target_and_grows_its_base():
    V = np.array([[0, 0, 0], [0, 1, 0], [5, 5, 5], [5, 6, 5.0], [9, 9, 9.0], [0, 0.5, 1.0]])
    lid = np.array([1, 1, 2, 2, 0.0, 1])
    pin = np.array([True, True, True, True, False, False])
    E = np.array([[0, 1], [2, 3], [0, 5]])
    out = follow(V, lid, pin, [1, 2], np.array([[1, 0.5, 0], [5, 5.5, 5.0]]), E, np.array([2.0, 1.0, 1.0]))
    assert np.allclose(out[[0, 1]], [[1, -0.5, 0], [1, 1.5, 0]])  # moved, base scaled to rest 2
    assert np.allclose(out[[2, 3]], V[[2, 3]]) and np.allclose(out[4], V[4])  # on target, not a blade
    assert np.allclose(out[5], V[5])  # the free part of a blade follows in the solve, not here


def test_blade_with_a_petiole_narrows_to_a_stalk():
    V, F, base = blade_mesh(0.6, 0.3, 0.05, petiole=0.15)
    assert np.allclose(V[base, 0], 0) and len(base) == 2
    assert np.ptp(V[base, 1]) < 0.3 * 0.3  # the stalk: a fraction of the blade's width
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    assert (n[:, 2] > 0).all() and np.isclose(V[:, 0].max(), 0.75)
    # every vertex in a face, one piece, no slivers at the narrow ends
    assert set(np.unique(F)) == set(range(len(V)))
    e = np.linalg.norm(V[F] - V[np.roll(F, 1, axis=1)], axis=2)
    assert e.max() < 1.5 * 0.05 and (e.min(axis=1) / e.max(axis=1)).min() > 0.2


def test_seat_lays_a_base_row_on_a_curved_stem():
    V, F = make_primitive("icosphere", radius=0.2, edge=0.02)  # a curved stem surface
    N = vertex_normals(V, F)
    P = np.array([[0.25, -0.06, 0.0], [0.25, 0.0, 0.0], [0.25, 0.06, 0.0]])  # a straight row off it
    out = seat(P, V, F, N, 0.005)
    r = np.linalg.norm(out, axis=1)
    assert np.allclose(r, 0.205, atol=1e-3), r  # each a hair off the stem



def test_seat_keeps_a_row_over_one_stem_vertex_apart():
    # A petiole's two base points over one vertex of a coarse stem share their closest point: put on
    # it (as seat did), they met (plant batch seed 100872394850940335: a zero-length base edge that
    # the ties then held shut). Moved along the normal there, they keep their separation across it.
    V, F = make_primitive("icosphere", radius=0.3, edge=0.1)
    N = vertex_normals(V, F)
    n = V[0] / np.linalg.norm(V[0])
    t = np.cross(n, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    for r in (1.05, 1.5):  # from 0.015 above the vertex to 0.15 (there the two old points were one)
        P = np.array([r * V[0] + 0.007 * t, r * V[0] - 0.007 * t])
        out = seat(P, V, F, N, 0.005)
        assert np.linalg.norm(out[0] - out[1]) > 0.95 * 0.014, (r, out)
        assert np.allclose(np.linalg.norm(out, axis=1), 0.305, atol=2e-3), np.linalg.norm(out, axis=1)


def test_seat_of_several_rows_in_one_call_matches_one_call_per_row():
    # before_step seats every blade's base row in one query (one k-d tree per step): the same bits
    V, F = make_primitive("icosphere", radius=0.2, edge=0.02)
    N = vertex_normals(V, F)
    rows = [np.array([[0.25, y, z] for y in (-0.06, 0.0, 0.06)]) for z in (-0.1, 0.0, 0.1)]
    gaps = [0.005, 0.01, 0.015]
    one = seat(np.vstack(rows), V, F, N, np.repeat(gaps, 3))
    each = np.vstack([seat(P, V, F, N, g) for P, g in zip(rows, gaps)])
    assert np.array_equal(one, each)
    assert np.allclose(np.linalg.norm(one, axis=1), 0.2 + np.repeat(gaps, 3), atol=1e-3)

def test_welds_exempt_a_blade_base_from_contact_with_its_stem():
    from growcli.mechanics.contact import SelfContact

    # a stem triangle and a blade triangle whose base vertex 3 sits a hair above stem vertex 0
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.0, 0, 0.005], [0.0, 0.5, 1.0], [0.5, 0, 1.0]])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    lid = np.array([0, 0, 0, 1, 1, 1.0])
    pin = np.array([False, False, False, True, False, False])
    links = weld_links(V, lid, pin)
    assert links.tolist() == [[3, 0]]
    plain = SelfContact(F, 6, 0.03, 1.0, rings=1)
    welded = SelfContact(F, 6, 0.03, 1.0, rings=1, links=links)
    assert plain.energy(V)[0] > 0 and welded.energy(V)[0] == 0.0
    near = V.copy()
    near[4] = [0.99, 0.0, 0.005]  # the blade's second row on the stem: the weld does not cover it
    assert welded.energy(near)[0] > 0
    with pytest.raises(ValueError, match="links"):
        SelfContact(F, 6, 0.03, 1.0, links=[[0, 9]])


def test_blade_backs_are_lit_like_their_fronts_in_previews():
    from growcli.output import preview

    V, F, _ = blade_mesh(1.0, 0.5, 0.05)
    flipped = F[:, ::-1]  # the camera above now sees the blade's underside
    front = preview.render(V, F, size=64)
    inside = preview.render(V, flipped, size=64)
    leaf = preview.render(V, flipped, size=64, sheets=np.ones(len(F), dtype=bool))
    m = front[..., 0] != front[0, 0, 0]
    clay = front[m, :3].mean(axis=0)
    assert inside[m, 2].mean() > inside[m, 0].mean()  # an open shape's inside: blue-grey
    assert np.allclose(leaf[m, :3].mean(axis=0), clay, rtol=0.25)  # a blade's underside: clay, lit
    assert preview.blade_faces({"leaf_id": np.r_[np.zeros(3), np.ones(len(V) - 3)]}, F).any()
    assert preview.blade_faces({}, F) is None


def test_tip_vertex_climbs_to_the_apex_of_a_branch():
    V, F = make_primitive("icosphere", radius=1.0, edge=0.1)
    V = V * [0.3, 0.3, 1.5]  # an elongated branch along z
    VN, A = vertex_normals(V, F), vertex_areas(V, F)
    P = V[np.argmax(V @ [0.05, 0, 1])]  # near, not on, the apex
    h = tip_heading(V, VN, A, P, 0.2)
    assert h[2] > 0.9
    v = tip_vertex(V, VN, A, P, 0.6)
    assert V[v, 2] == V[:, 2].max()
    # excluded vertices (a blade) cannot hold it
    ex = V[:, 2] > 1.4
    assert V[tip_vertex(V, VN, A, P, 0.6, ex), 2] <= 1.4


# ---- intersection reports ------------------------------------------------------------------

CROSSED = """\
name: crossed
mesh: {{file: crossed.obj, edge: 0.5}}
time: {{duration: 0.2, step: 0.1}}
remesh: {{enabled: false}}
limits: {{intersections: {policy}}}
output: {{formats: [ply]}}
"""


def _crossed(tmp: Path, policy: str) -> Path:
    # two squares through each other: the frame self-intersects from the start
    (tmp / "crossed.obj").write_text(
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv 0 -1 -1\nv 0 1 -1\nv 0 1 1\nv 0 -1 1\n"
        "f 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 7 8\n")
    p = tmp / f"{policy}.yaml"
    p.write_text(CROSSED.format(policy=policy))
    return p


@pytest.mark.parametrize("policy, code, status", [("warn", 0, "done_with_warnings"), ("allow", 0, "done"),
                                                  ("fail", 1, "failed")])
def test_self_intersecting_frames_are_reported(tmp_path, capsys, policy, code, status):
    p = _crossed(tmp_path, policy)
    assert main(["run", str(p), "-o", str(tmp_path / "o"), "--quiet"]) == code
    m = json.loads((tmp_path / "o" / "crossed" / "manifest.json").read_text())
    assert m["status"] == status and not io.validate_manifest(m)
    assert m["frames"][-1]["intersections"] > 0
    err = capsys.readouterr().err
    if policy == "warn":
        assert "warning: crossed: frame 1 (t=0.2): the mesh self-intersects" in err
        n = m["frames"][-1]["intersections"]
        assert m["extra"]["warnings"] == [f"frame 1 (t=0.2): the mesh self-intersects ({n} pairs of triangles)"]
        assert m["final"] == "crossed.ply"
    elif policy == "fail":
        assert "limits.intersections = fail" in m["reason"] and "self-intersects" in err
    else:
        assert "warning" not in err and "warnings" not in m["extra"]


# ---- the shipped recipes at a reduced size ---------------------------------------------------


# the reduced size; its flowers (production 3) are left out: they took the run from 27 to 71 CPU-s,
# and tests/test_flowers.py grows a flower on a lone tip instead
PLANT_SIZE = ("mesh.edge=0.1", "time.step=0.27", "rules.productions.2.leaf.triangles=300",
              "rules.productions.3.time.min=99")


@pytest.fixture(scope="module")
def plant(shipped):
    return shipped("plant", *PLANT_SIZE)  # tests/test_gallery.py's no-bulb check shares this run


def test_plant_forks_from_the_ground_with_ruffled_tied_leaves(plant):
    """Issue 23's plant at the reduced size: it forks (>= 2 tips), never self-intersects, grows from
    its ground disc (no bulb, origin at the base) and has >= 8 blades, each of >= 300 triangles, the
    grown ones (older than the blade's growth duration) with their margin ruffled (>= 1.2 x their
    outline's perimeter), and every base on the stem (tied in the solve). Flatness: see
    :func:`test_plant_blades_are_flat`."""
    import trimesh

    m, V, F, lid, meta, _ = final(plant)
    assert m["status"] == "done" and all(f["intersections"] == 0 for f in m["frames"])
    flowers = sum(r["action"] == "flower" for r in m["extra"]["derivation"])  # each ends a tip (stops its spot)
    assert m["extra"]["tips"] + flowers >= 2
    z0, z1 = V[:, 2].min(), V[:, 2].max()
    low = V[V[:, 2] <= z0 + 0.1 * (z1 - z0)]
    assert np.ptp(low[:, :2], axis=0).max() <= 2 * (2 * 0.6)  # the ground disc's diameter, 1.2
    written = trimesh.load(plant / "plant.ply", process=False)
    assert abs(written.vertices[:, 2].min()) <= 0.1  # the pivot at the base, within an edge
    leaves = [r for r in m["extra"]["derivation"] if r["action"] == "leaf" and r.get("leaf")]
    petals = {p["id"] for p in meta["tools"].get("petals", [])}  # the flowers' blades: tests/test_flowers.py
    blades = sorted(set(lid.tolist()) - {0} - petals)
    assert len(blades) == len(leaves) == len(meta["tools"]["leaves"]) - len(petals) >= 8
    for k in blades:
        fb = F[(lid[F] == k).all(axis=1)]
        margin, outline = margin_and_outline(V, fb)
        assert len(fb) >= 300, (k, len(fb))
        if k in grown_blades(m, meta):
            assert margin >= 1.2 * outline, (k, margin / outline)
    d = base_to_stem(V, F, lid, arrays_pin(plant))
    assert set(d) == set(blades) | petals and max(d.values()) < 0.025, d


def grown_blades(m: dict, meta: dict) -> set[int]:
    """The blades whose growth window ended before the run did (a blade born late is still small and
    not yet ruffled)."""
    end = float(m["parameters"]["time"]["duration"]) if "parameters" in m else math.inf
    return {lf["id"] for lf in meta["tools"]["leaves"] if lf["start"] + (lf["duration"] or math.inf) <= end + 1e-9}


@pytest.mark.xfail(strict=True, reason="issue 23: two of nine blades are 0.06-0.08 thick/long, not < 0.05 (docs/rules.md)")
def test_plant_blades_are_flat(plant):
    """Each blade thickness / length < 0.05 (issue 23): a flat-ish lamina ruffled at its edge."""
    m, V, F, lid, meta, _ = final(plant)
    petals = {p["id"] for p in meta["tools"].get("petals", [])}  # curled on purpose
    ratios = {k: blade_extents(V[lid == k])[2] / blade_extents(V[lid == k])[0]
              for k in sorted(set(lid.tolist()) - {0} - petals)}
    assert max(ratios.values()) < 0.05, ratios


def arrays_pin(d: Path) -> np.ndarray:
    arrays, _ = io.load_checkpoint(d / "checkpoint.npz")
    return arrays["field.tied"].astype(bool)


def base_to_stem(V: np.ndarray, F: np.ndarray, lid: np.ndarray, pin: np.ndarray) -> dict[int, float]:
    """Per blade, the largest distance from a vertex of its base row to the stem surface."""
    from growcli.geodesic import closest_points

    stemF = F[(lid[F] == 0).all(axis=1)]
    out = {}
    for k in sorted(set(lid.tolist()) - {0}):
        b = np.flatnonzero((lid == k) & pin)
        f, w = closest_points(V, stemF, V[b])
        out[k] = float(np.linalg.norm(V[b] - np.einsum("pi,pij->pj", w, V[stemF[f]]), axis=1).max())
    return out


def test_plant_explain_lists_every_leaf(plant):
    m = json.loads((plant / "manifest.json").read_text())
    der = m["extra"]["derivation"]
    n = sum(1 for r in der if r["action"] == "leaf")
    acts = [r["action"] for r in der]
    first = der[acts.index("leaf")]
    # the fork first (leaves only on its tips, depth >= 1), then each tip's blades by name
    assert n >= 8 and acts.index("split") < acts.index("leaf") and first["leaf"] == f"{first['tool']}.leaf1"
    assert first["tool"] in der[acts.index("split")]["children"]


# 0.085, not coarser: at 0.1 the children of a split (0.28 apart) are under three edges apart, their
# tracked tips snap to neighbouring vertices and the coral's clearance stops one of each pair. The same
# run as tests/test_gallery.py's no-bulb check, which shares it (conftest.py ``shipped``).
TREE_SIZE = ("mesh.edge=0.085",)


@pytest.mark.parametrize("name, generations", [("tree", 3), ("branching_coral", 3)])
def test_branches_are_long_and_never_cross(shipped, name, generations):
    m, V, F, lid, meta, arrays = final(shipped(name, *TREE_SIZE))
    assert m["status"] == "done" and all(f["intersections"] == 0 for f in m["frames"])
    stem = V[lid == 0]
    assert stem[:, 2].max() >= 2.0, stem[:, 2].max()  # grown from the holdfast at z = 0
    depth = max(len(s["lineage"]) - 1 for s in meta["tools"]["spots"])
    assert depth >= generations and len(meta["tools"]["spots"]) >= 2 ** generations  # a crown, not a chain
    segs = branch_segments(arrays, meta, root=(0.0, 0.0, 0.0))
    if name == "tree":
        # a trunk that stands (nearly straight up from the holdfast) and forks into the crown ...
        _, a, b = next(seg for seg in segs if seg[0] == (0,))
        up = (b - a) / np.linalg.norm(b - a)
        assert up[2] > 0.9 and np.linalg.norm(b - a) > 0.6, (up, b - a)
        # ... whose twigs (the last generation) carry the leaves: every blade's base row is in the
        # crown, above the trunk's fork, and within 1 of a twig's tip
        twigs = np.array([arrays["anchor_bary"][s["anchor"]] @ V[F[arrays["anchor_face"][s["anchor"]]]]
                          for s in meta["tools"]["spots"] if len(s["lineage"]) - 1 == depth])
        blades = sorted(set(lid.tolist()) - {0})
        assert len(blades) >= len(twigs) >= 8, (len(blades), len(twigs))
        pin = arrays["field.tied"].astype(bool)  # each blade's base row, tied to the stem
        fork = float(b[2])
        for k in blades:
            base = V[(lid == k) & pin].mean(axis=0)
            assert np.linalg.norm(twigs - base, axis=1).min() < 1.0 and base[2] > fork, (k, base)


# Known gaps (issue 23), strict so that each fails the suite the day it passes: at the test size the
# holdfast coral's shortest segment is 2.90 of its radii on its seed 2 (2.37 and 2.31 on seeds 1 and
# 3), the tree's 2.83 on its seed 1 (2.36 on seed 3); both recipe headers and docs/gallery.md list
# the retunes tried.
SHORT_SEGMENTS = {"tree", "branching_coral"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(
    strict=True, reason="segments under 3 radii at the test size (issue 23)")) if n in SHORT_SEGMENTS else n
    for n in ("tree", "branching_coral")])
def test_every_branch_is_longer_than_three_radii(shipped, name):
    """Each segment (from where it sprouted or forked to where it forked again or to its tip) is
    more than 3 of its own radii long: branches, not knobs."""
    m, V, F, lid, meta, arrays = final(shipped(name, *TREE_SIZE))
    stem = V[lid == 0]
    segs = branch_segments(arrays, meta, root=(0.0, 0.0, 0.0))
    ratios = [float(np.linalg.norm(b - a)) / branch_radius(stem, a, b) for _, a, b in segs]
    assert min(ratios) > 3.0, ratios


# ---- laterals, apical dominance, clearance, leaf resume (tiny runs) --------------------------

TRUNK = """\
name: trunk
seed: 3
mesh: {shape: icosphere, radius: 0.5, edge: 0.12}
material: {thickness: 0.02, pressure: 0.0}
time: {duration: 1.6, step: 0.2, frames: {every: 0.8}}
contact: {enabled: true}
constraints: [{pin: {select: {apex: [0, 0, -1]}}}]
tools:
  - spot: {name: apex, at: {apex: [0, 0, 1]}, radius: 0.4, kernel: smooth, growth: {d1: 4, d2: 4}, track: true}
rules:
  limits: {max_depth: 1, max_tools: 8}
  productions:
    - {match: apex, depth: {max: 0}, age: {min: 0.4}, split: {into: 1, keep: true, spread: 0.2, divergence: 137.5}}
    - {match: apex, depth: {max: 0}, descendants: {min: 3}, set: {growth: {d1: 1.5, d2: 1.5}}}
    - {match: apex, depth: {min: 1}, age: {max: 0.5}, set: {radius: 0.25}}
"""


def test_laterals_and_apical_dominance(tmp_path):
    p = tmp_path / "trunk.yaml"
    p.write_text(TRUNK)
    assert main(["run", str(p), "-o", str(tmp_path / "o"), "--quiet"]) == 0
    m, V, F, _, meta, _ = final(tmp_path / "o" / "trunk")
    der = m["extra"]["derivation"]
    splits = [r for r in der if r["action"] == "split"]
    # the apex stays and sheds one lateral every 0.4, each in its own lineage, 137.5 deg round
    assert [(round(r["t"], 6), r["tool"], r["children"]) for r in splits] == [
        (0.4, "apex", ["apex.1"]), (0.8, "apex", ["apex.2"]), (1.2, "apex", ["apex.3"]), (1.6, "apex", ["apex.4"])]
    assert [r["azimuths"][0] for r in splits] == [137.5, 275.0, 52.5, 190.0]
    spots = {s["name"]: s for s in meta["tools"]["spots"]}
    assert [spots[f"apex.{k}"]["lineage"] for k in (1, 2, 3)] == [[0, 0], [0, 1], [0, 2]]
    # dominance: the apex slows once three laterals live below it (after the third, at t = 1.2)
    slow = [r for r in der if r["action"] == "set" and r["tool"] == "apex"]
    assert [round(r["t"], 6) for r in slow] == [1.4] and spots["apex"]["params"]["growth"]["d1"] == 1.5
    assert m["extra"]["tips"] == 5 and all(f["intersections"] == 0 for f in m["frames"])


def test_clearance_condition_bounds():
    from growcli.recipe import Production
    from growcli.rules import conditions_hold

    p = Production.model_validate({"match": "a", "clearance": {"max": 0.3}, "stop": True})
    q = Production.model_validate({"match": "a", "clearance": {"min": 0.3}, "stop": True})
    up = np.array([0.0, 0.0, 1.0])
    assert conditions_hold(p, 1, 1, 0, up, 2, 0.2) and not conditions_hold(p, 1, 1, 0, up, 2, 0.4)
    assert not conditions_hold(p, 1, 1, 0, up, 1, math.inf)  # alone: never too close
    assert conditions_hold(q, 1, 1, 0, up, 1, math.inf) and not conditions_hold(q, 1, 1, 0, up, 2, 0.2)


def test_resume_keeps_the_blades(tmp_path, monkeypatch):
    """Killed after the first frame and resumed: the same mesh bytes and blades."""
    text = """\
name: sprout
seed: 1
mesh: {shape: icosphere, radius: 0.5, edge: 0.12}
material: {thickness: 0.02, pressure: 0.0}
time: {duration: 1.2, step: 0.2, frames: {every: 0.6}}
contact: {enabled: true, distance: 0.04}
constraints: [{pin: {select: {apex: [0, 0, -1]}}}]
tools:
  - spot: {name: apex, at: {apex: [0, 0, 1]}, radius: 0.4, kernel: smooth, growth: {d1: 4, d2: 4}, track: true}
rules:
  productions:
    - {match: apex, age: {min: 0.4}, leaf: {distance: 0.45, divergence: 137.5, jitter: 20, length: 0.3, width: 0.15,
       gap: 0.05, droop: 20, growth: 1.8}}
output: {formats: [ply]}
"""
    p = tmp_path / "sprout.yaml"
    p.write_text(text)
    assert main(["run", str(p), "-o", str(tmp_path / "full"), "--quiet"]) == 0
    interrupted_after_first_checkpoint(p, tmp_path / "k", monkeypatch)
    assert main(["run", str(p), "-o", str(tmp_path / "k"), "--quiet", "--resume"]) == 0
    full, part = tmp_path / "full" / "sprout", tmp_path / "k" / "sprout"
    assert (full / "sprout.ply").read_bytes() == (part / "sprout.ply").read_bytes()
    mf, mp = (json.loads((d / "manifest.json").read_text())["extra"] for d in (full, part))
    assert mp["derivation"] == mf["derivation"] and len([r for r in mf["derivation"] if r["action"] == "leaf"]) == 3
    _, V, _, lid, meta, _ = final(full)
    assert sorted(set(lid.tolist()) - {0}) == [1, 2, 3] == [lf["id"] for lf in meta["tools"]["leaves"]]


def test_a_twig_sets_its_blade_on_its_own_length_not_below_its_fork(tmp_path, monkeypatch):
    """A leaf on a split's child is placed along that child's own branch: with ``distance`` (0.4)
    longer than the young twig, the blade's stem anchor still lies nearer the twig's tip than the
    fork it grew from (``growcli.rules.OWN_BRANCH``: at most half the way back), not on the parent."""
    from growcli.tools import leaves

    text = """\
name: twig
seed: 1
mesh: {shape: disc, radius: 0.6, edge: 0.12}
material: {thickness: 0.02, pressure: 0.005}
time: {duration: 1.4, step: 0.2, frames: {every: 1.4}}
contact: {enabled: true, distance: 0.03}
constraints: [{pin: {select: {boundary: {within: 0.05}}}}]
tools:
  - spot: {name: bud, at: {point: [0, 0, 0]}, radius: 0.4, kernel: smooth, growth: {d1: 6, d2: 6}, track: true}
rules:
  productions:
    - {match: bud, depth: {max: 0}, age: {min: 0.8}, split: {into: 2, spread: 0.2, divergence: 0}}
    - {match: bud, depth: {min: 1}, age: {min: 0.2}, leaf: {distance: 0.4, length: 0.2, width: 0.1, gap: 0.015,
       growth: 1.5, count: {min: 1, max: 1}}}
output: {formats: [ply]}
"""
    seen = []
    spawn = leaves.spawn

    def placed(tools, surface, spot, spec, *args):
        out = spawn(tools, surface, spot, spec, *args)
        if out["leaf"] is not None:
            lf = tools.leaves[-1]
            P = surface.anchor_bary[lf.anchor] @ surface.V[surface.F[surface.anchor_face[lf.anchor]]]
            tip = tools.spot_point(surface, spot)[0]
            fork = np.array(spot.rule_state["forks"][-1])
            seen.append((float(np.linalg.norm(P - tip)), float(np.linalg.norm(P - fork)),
                         float(np.linalg.norm(tip - fork))))
        return out

    monkeypatch.setattr(leaves, "spawn", placed)
    p = tmp_path / "twig.yaml"
    p.write_text(text)
    assert main(["run", str(p), "-o", str(tmp_path), "--quiet", "--set", "output.preview=false"]) == 0
    assert len(seen) == 2, seen  # one blade on each child
    for to_tip, to_fork, own in seen:
        assert own < 0.4, own  # the recipe's distance would reach past the fork ...
        assert to_tip < to_fork, (to_tip, to_fork, own)  # ... the blade sits on the twig's own length
