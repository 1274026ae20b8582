"""The gallery recipes (paper fig. 2, issue 4): each one, at a reduced size, grows the shape property
that makes it what it is, measured on the output mesh.

Reduced sizes come from ``--set`` overrides (coarser ``mesh.edge``); the recipes' own values are the
gallery quality of ``make gallery``. Every run is in-process through the CLI, one per test (module
fixtures share a run between tests).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from growcli.output import meshfile
from growcli.cli import main
from growcli.mesh import build_topology, vertex_normals
from growcli.rim import boundary_loops

RECIPES = Path(__file__).resolve().parent.parent / "recipes"


def grow(tmp: Path, recipe: str, *sets: str, tag: str = "run") -> tuple[np.ndarray, np.ndarray]:
    """Run ``recipes/<recipe>.yaml`` with overrides into ``tmp/tag``; the final mesh ``(V, F)``."""
    out = tmp / tag
    # output.pivot=origin: the shapes are measured in the simulation's frame (rules recipes default to base)
    args = ["run", str(RECIPES / f"{recipe}.yaml"), "-o", str(out), "--quiet",
            "--set", "output.preview=false", "--set", "output.attributes=[]", "--set", "output.pivot=origin"]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 0
    V, F, _ = meshfile.read_mesh(out / recipe / f"{recipe}.ply")
    return V, np.asarray(F, dtype=np.int64)


# ---- measurements ----------------------------------------------------------------------------


def loop_length(V: np.ndarray, loop: np.ndarray) -> float:
    P = V[loop]
    return float(np.linalg.norm(P - np.roll(P, -1, axis=0), axis=1).sum())


def sign_changes(x: np.ndarray) -> int:
    """Sign changes of a cyclic sequence (zeros skipped)."""
    s = np.sign(x[x != 0])
    return int(np.count_nonzero(s != np.roll(s, -1)))


def cyclic_maxima(r: np.ndarray, prominence: float) -> int:
    """Local maxima of a cyclic sequence that stand ``prominence`` above the minima on both sides."""
    n = len(r)
    count = 0
    for i in range(n):
        if r[i] < r[(i - 1) % n] or r[i] < r[(i + 1) % n] or r[i] == r[(i + 1) % n]:
            continue
        # walk both ways until a higher value or a full turn; the lowest value passed on each side
        ok = True
        for step in (-1, 1):
            lo, j = r[i], i
            for _ in range(n - 1):
                j = (j + step) % n
                if r[j] > r[i]:
                    break
                lo = min(lo, r[j])
            ok &= r[i] - lo >= prominence
        count += ok
    return count


def tips(V: np.ndarray, sep: float, prominence: float) -> np.ndarray:
    """Tips: vertices whose distance to the origin is the largest within ``sep`` and exceeds the
    median of that distance over the shell ``[sep, 2 sep]`` around them by ``prominence``."""
    from scipy.spatial import cKDTree

    r = np.linalg.norm(V, axis=1)
    tree = cKDTree(V)
    out: list[int] = []
    for i in np.argsort(-r):
        if any(np.linalg.norm(V[i] - V[j]) < 2 * sep for j in out):
            continue
        near = tree.query_ball_point(V[i], sep)
        if r[i] < r[near].max():
            continue
        shell = [j for j in tree.query_ball_point(V[i], 2 * sep) if np.linalg.norm(V[j] - V[i]) >= sep]
        if shell and r[i] - np.median(r[shell]) >= prominence:
            out.append(int(i))
    return np.array(out, dtype=np.int64)


def radius_profile(V: np.ndarray, z0: float, z1: float, bins: int) -> tuple[np.ndarray, np.ndarray]:
    """Largest horizontal radius of the vertices in each of ``bins`` slices of ``z`` in [z0, z1]."""
    edges = np.linspace(z0, z1, bins + 1)
    r = np.hypot(V[:, 0], V[:, 1])
    k = np.clip(np.digitize(V[:, 2], edges) - 1, -1, bins)
    prof = np.array([r[k == b].max() if np.any(k == b) else np.nan for b in range(bins)])
    return 0.5 * (edges[1:] + edges[:-1]), prof


def equator_radius(V: np.ndarray, band: float, bins: int) -> np.ndarray:
    """Mean horizontal radius of the vertices with ``|z| < band``, per azimuth bin."""
    m = np.abs(V[:, 2]) < band
    phi = np.arctan2(V[m, 1], V[m, 0])
    r = np.hypot(V[m, 0], V[m, 1])
    k = ((phi + np.pi) / (2 * np.pi) * bins).astype(int) % bins
    out = np.array([r[k == b].mean() if np.any(k == b) else np.nan for b in range(bins)])
    assert not np.isnan(out).any(), "empty azimuth bin: sample band too thin for this mesh"
    return out


# ---- (a) sphere + hot spot -------------------------------------------------------------------

SPOT_SMALL = ("mesh.edge=0.12",)


def bulge(V: np.ndarray) -> tuple[float, float]:
    """``(rise, width)`` of a bulge grown at the top of the unit sphere: how far the apex rose above
    ``z = 1``, and the largest horizontal radius of the surface at half that rise above ``z = 1``."""
    rise = float(V[:, 2].max() - 1.0)
    z = 1.0 + 0.5 * rise
    band = np.abs(V[:, 2] - z) < 0.06
    return rise, float(np.hypot(V[band, 0], V[band, 1]).max())


def test_isotropic_spot_grows_a_round_bulb(tmp_path):
    V, F = grow(tmp_path, "sphere_spot_isotropic", *SPOT_SMALL)
    rise, width = bulge(V)
    assert rise > 0.5  # a bulb, not a dimple
    assert width > 0.4 * rise  # a round bulb (radius ~ half its rise), not a horn (< 0.3)
    # round about its axis: each horizontal slice through the bulb is a circle
    for z in np.linspace(1.0, 1.0 + 0.8 * rise, 4):
        band = np.abs(V[:, 2] - z) < 0.05
        r = np.hypot(V[band, 0], V[band, 1])
        outer = r > 0.7 * r.max()
        assert r[outer].std() < 0.08 * r[outer].mean(), z


def test_anisotropic_spot_bulge_is_longer_along_d1(tmp_path):
    V, _ = grow(tmp_path, "sphere_spot_anisotropic", *SPOT_SMALL, tag="d1_radial")
    # the same spot with d1 and d2 swapped: the large factor around the anchor instead of along
    W, _ = grow(tmp_path, "sphere_spot_anisotropic", *SPOT_SMALL,
                "tools.0.spot.growth={d1: 1.1, d2: 1.8, angle: 0}", tag="d1_around")
    rise, width = bulge(V)
    rise_s, width_s = bulge(W)
    assert rise > 0.6 and rise > 2.0 * rise_s  # much more length along the meridians (d1 radial)
    assert width < 0.3 * rise  # a horn: much longer than wide (the isotropic bulb: > 0.4)
    assert width_s > width  # the swapped spot spreads around instead


@pytest.mark.parametrize("into", [3, 2])
def test_branching_spot_has_one_tip_per_split_spot(tmp_path, into):
    V, _ = grow(tmp_path, "sphere_spot_branching", "mesh.edge=0.09", f"events.0.split.into={into}")
    T = tips(V, sep=0.15, prominence=0.1)
    assert len(T) == into, V[T]
    assert np.all(V[T, 2] > 1.0)  # all on the grown top


def handedness(V: np.ndarray, F: np.ndarray, z_min: float = 1.1) -> float:
    """``mean(n_φ n_z)`` over the vertices above ``z_min``: a pseudo-scalar (a mirror through the z
    axis flips it), 0 for any shape with a mirror plane through the axis."""
    from growcli.mesh import vertex_normals

    N = vertex_normals(V, F)
    r = np.hypot(V[:, 0], V[:, 1])
    sel = (V[:, 2] > z_min) & (r > 1e-9)
    e_phi = np.c_[-V[sel, 1], V[sel, 0], np.zeros(sel.sum())] / r[sel, None]
    return float(np.mean(np.einsum("ij,ij->i", N[sel], e_phi) * N[sel, 2]))


def test_twisted_spot_winds_one_way_or_the_other_with_its_twist(tmp_path):
    small = ("mesh.edge=0.08", "time.duration=4.0")
    h = {tw: handedness(*grow(tmp_path, "sphere_spot_twisted", *small, f"tools.0.spot.twist={tw}", tag=str(tw)))
         for tw in (25, -25, 0)}
    # measured 0.034, -0.025 and -0.0011
    assert h[25] > 0 > h[-25]
    assert min(abs(h[25]), abs(h[-25])) > 10 * abs(h[0])


# ---- (b) hot curves ----------------------------------------------------------------------------


def stem_and_cap(V: np.ndarray, F: np.ndarray, bins: int = 48) -> tuple[float, float, float]:
    """``(stem, cap, twist)`` of a mushroom grown up ``+z`` out of the flat triangle of the recipes.

    ``stem``: median distance of the stem's vertices (``0.7 < z < 1.2``, above the foot the sheet
    flares into) to their mean ``(x, y)``; ``cap``: mean over ``bins`` azimuths (about the cap's own
    centre) of the cap's (``z > 1.6``) largest distance to its axis; ``twist``: RMS of the azimuthal
    component of the cap's unit normals, 0 on a surface of revolution, large on pleats (whose sides
    face round the axis).
    """
    from growcli.mesh import vertex_normals

    z = V[:, 2]
    st = (z > 0.7) & (z < 1.2)
    stem = float(np.median(np.hypot(*(V[st, :2] - V[st, :2].mean(axis=0)).T)))
    cap = z > 1.6
    q = V[:, :2] - V[cap, :2].mean(axis=0)
    r = np.hypot(q[:, 0], q[:, 1])
    k = ((np.arctan2(q[cap, 1], q[cap, 0]) + np.pi) / (2 * np.pi) * bins).astype(int) % bins
    widest = np.array([r[cap][k == b].max() for b in range(bins)])
    m = cap & (r > 0.1)  # not on the axis, where the azimuth is undefined
    ephi = np.c_[-q[m, 1], q[m, 0]] / r[m, None]
    n_phi = np.einsum("ij,ij->i", vertex_normals(V, F)[m, :2], ephi)
    return stem, float(widest.mean()), float(np.sqrt(np.mean(n_phi**2)))


def neck_height(V: np.ndarray, stem: float, step: float = 0.05) -> float:
    """Height above the sheet (``z = 0``) where the mushroom first widens past 1.5 stem radii going
    up from its stem band (``z = 0.7``): the underside of the cap."""
    z = V[:, 2]
    axis = V[(z > 0.7) & (z < 1.2), :2].mean(axis=0)
    r = np.hypot(*(V[:, :2] - axis).T)
    for h in np.arange(0.7, z.max(), step):
        band = (z >= h) & (z < h + step)
        if band.any() and np.median(r[band]) > 1.5 * stem:
            return float(h)
    return float(z.max())


def corners(V: np.ndarray, loop: np.ndarray, turn: float = 90.0) -> np.ndarray:
    """Vertices of a boundary loop where it turns by more than ``turn`` degrees."""
    P = V[loop]
    a, b = P - np.roll(P, 1, axis=0), np.roll(P, -1, axis=0) - P
    cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return P[np.degrees(np.arccos(np.clip(cos, -1, 1))) > turn]


@pytest.fixture(scope="module")
def mushrooms(tmp_path_factory):
    """Final mesh and per-frame intersection counts of both mushrooms at the test size."""
    import json

    tmp = tmp_path_factory.mktemp("mushroom")
    out = {}
    for name in ("mushroom", "mushroom_normalized"):
        V, F = grow(tmp, name, "mesh.edge=0.08", tag=name)
        frames = json.loads((tmp / name / name / "manifest.json").read_text())["frames"]
        out[name] = (V, F, [f["intersections"] for f in frames])
    return out


def test_mushroom_caps_are_wider_than_the_stem(mushrooms):
    for name, (V, F, _) in mushrooms.items():
        stem, cap, _ = stem_and_cap(V, F)
        assert stem == pytest.approx(0.3, abs=0.05), name  # the raised tube: about half the spot's radius
        assert cap > 1.8 * stem, (name, stem, cap)  # the ring folded out into a cap (a collar: < 1.3)


def test_mushrooms_rise_on_a_stem_out_of_the_triangle(mushrooms):
    """Grown from the flat triangle (paper fig. 2b), not from a closed sphere: the output keeps the
    sheet's open boundary, one loop in z = 0 with the triangle's three pinned corners, and the stem
    stands well clear of it before the cap widens."""
    size = 2.0
    h = size * np.sqrt(3) / 6
    expected = np.array([[-size / 2, -h, 0], [size / 2, -h, 0], [0, 2 * h, 0]])
    for name, (V, F, _) in mushrooms.items():
        (loop,) = boundary_loops(V, F)
        assert np.abs(V[loop, 2]).max() < 1e-6, name  # pinned where it was (a float32 PLY)
        c = corners(V, loop)
        assert len(c) == 3, (name, c)
        assert np.linalg.norm(c[:, None] - expected[None], axis=2).min(axis=0).max() < 1e-6, (name, c)
        stem = stem_and_cap(V, F)[0]
        neck = neck_height(V, stem)
        assert neck > 3.0 * stem, (name, neck, stem)
        top = V[np.argmax(V[:, 2])]
        assert np.hypot(*top[:2]) < stem, (name, top)  # upright: the cap above the stem's foot


def test_normalised_mushroom_cap_is_smooth_and_the_constant_rate_one_pleated(mushrooms):
    smooth = stem_and_cap(*mushrooms["mushroom_normalized"][:2])[2]
    pleated = stem_and_cap(*mushrooms["mushroom"][:2])[2]
    assert smooth < 0.15  # close to a surface of revolution
    assert pleated > 0.25 and pleated > 2.5 * smooth, (smooth, pleated)


def test_mushrooms_do_not_self_intersect(mushrooms):
    from growcli.mechanics.contact import count_intersections

    for name, (V, F, per_frame) in mushrooms.items():
        assert per_frame and max(per_frame) == 0, (name, per_frame)
        assert count_intersections(V, F) == 0, name


# ---- (c) painted surfaces ------------------------------------------------------------------------


@pytest.mark.parametrize("lines", [8, 5])
def test_pumpkin_has_as_many_lobes_as_rigid_lines(tmp_path, lines):
    V, _ = grow(tmp_path, "pumpkin", "mesh.edge=0.1", "time.duration=1.5", f"tools.0.surface.region.sector.repeat={lines}")
    r = equator_radius(V, band=0.15, bins=72)
    # lobes: maxima of the equatorial radius standing clear of the ribs between them
    assert cyclic_maxima(r, prominence=0.01 * r.mean()) == lines, np.round(r, 3)
    # the ribs are the minima, on the painted lines (sector centres at 360 k / lines degrees)
    phi = np.degrees(-np.pi + (np.arange(72) + 0.5) * 2 * np.pi / 72)
    for k in range(lines):
        near = np.abs((phi - 360.0 * k / lines + 180.0) % 360.0 - 180.0) <= 360.0 / lines / 4
        assert r[near].min() < r.mean(), k


def rim_waves(V: np.ndarray, F: np.ndarray) -> int:
    """Waves along a disc's rim: half the sign changes of ``z − mean z`` around the boundary."""
    (loop,) = boundary_loops(V, F)
    z = V[loop, 2]
    return sign_changes(z - z.mean()) // 2


# a factor 2 apart down to the recipe's 0.01: the test mesh resolves their waves (at 0.005 it misses
# the thin sheet's 12 waves for a saddle, recipes/rim_leaf.yaml)
THICKNESSES = (0.04, 0.02, 0.01)


@pytest.fixture(scope="module")
def rim_leaves(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rim")
    return {th: grow(tmp, "rim_leaf", "mesh.edge=0.075", f"material.thickness={th}", tag=f"t{th}")
            for th in THICKNESSES}


def test_rim_leaf_ruffles_with_several_waves(rim_leaves):
    V, F = rim_leaves[0.01]  # the recipe's thickness
    (loop,) = boundary_loops(V, F)
    assert rim_waves(V, F) >= 3
    # the rim grew (1.25**2 in the band) but the interior did not: the edge is out of plane
    assert loop_length(V, loop) > 1.3 * 2 * np.pi
    assert np.ptp(V[loop, 2]) > 0.2


def test_rim_leaf_has_more_waves_when_thinner(rim_leaves):
    from growcli.mechanics.contact import count_intersections

    waves = [rim_waves(*rim_leaves[th]) for th in THICKNESSES]
    assert waves[0] < waves[1] < waves[2], waves  # measured 3, 4, 6
    # a count is only a shape's when the sheet does not pass through itself (without contact the
    # 0.02 sheet's waves crossed: 63 pairs)
    assert [count_intersections(*rim_leaves[th]) for th in THICKNESSES] == [0, 0, 0]


def test_tablecloth_top_keeps_its_length_while_the_bottom_grows(tmp_path):
    V, F = grow(tmp_path, "tablecloth", "mesh.edge=0.08")
    loops = sorted(boundary_loops(V, F), key=lambda l: V[l, 2].mean())
    assert len(loops) == 2
    bottom, top = loops
    circle = 2 * np.pi * 1.0
    # the top circle (zero growth, free to slide and shrink in its plane) keeps its length ...
    assert loop_length(V, top) == pytest.approx(circle, rel=0.03)
    # ... the hem grew around by the painted 1.3 per unit time over 2 units (1.69)
    assert loop_length(V, bottom) > 1.5 * circle
    # and, having nowhere to go, it falls into folds (waves of the hem's distance to the axis)
    r = np.hypot(V[bottom, 0], V[bottom, 1])
    assert sign_changes(r - r.mean()) // 2 >= 3


# ---- (d) collider ----------------------------------------------------------------------------------


def test_unmade_bed_drapes_over_the_mattress_and_its_folds_rise(tmp_path):
    V, F = grow(tmp_path, "unmade_bed", "mesh.edge=0.1")
    centre, half = np.array([0.0, 0.0, -0.31]), np.array([0.6, 0.9, 0.3])  # the recipe's box collider
    top = centre[2] + half[2]
    depth = np.min(half - np.abs(V - centre), axis=1)  # > 0: inside the box, by this much
    assert depth.max() <= 1e-6  # (PLY stores float32)
    # the painted bands buckle up (the mattress blocks them going down) ...
    for cy in (-0.45, 0.15, 0.6):
        band = (np.abs(V[:, 1] - cy) < 0.15) & (np.abs(V[:, 0]) < 0.3)
        assert V[band, 2].max() > 0.05, cy  # 5x the gap to the mattress
    # ... and the sheet beyond the mattress hangs down over all four sides (a flat sheet lying on
    # the mattress, as before the weight, has its overhang level with the top): everything more
    # than 0.1 out from the mattress's footprint is at least 0.1 below its top, and on each side
    # the sheet reaches down at least 0.3 (of its 0.4 overhang)
    out = np.hypot(np.maximum(np.abs(V[:, 0]) - half[0], 0), np.maximum(np.abs(V[:, 1]) - half[1], 0))
    assert V[out > 0.1, 2].max() < top - 0.1
    sides = {"+x": V[:, 0] > half[0], "-x": V[:, 0] < -half[0], "+y": V[:, 1] > half[1], "-y": V[:, 1] < -half[1]}
    for side, sel in sides.items():
        assert V[sel, 2].min() < top - 0.3, side
    # and the drape folds without passing through itself
    from growcli.mechanics.contact import count_intersections

    assert count_intersections(V, F) == 0


@pytest.fixture(scope="module")
def flower(tmp_path_factory):
    """Final mesh and manifest of the flower at the test size."""
    tmp = tmp_path_factory.mktemp("flower")
    V, F = grow(tmp, "flower", "mesh.edge=0.08")
    return V, F, json.loads((tmp / "run" / "flower" / "manifest.json").read_text())


def test_flower_grows_one_petal_per_rim_spot(flower):
    V, F, _ = flower
    (loop,) = boundary_loops(V, F)
    phi = np.arctan2(V[loop, 1], V[loop, 0])
    r = np.hypot(V[loop, 0], V[loop, 1])
    bins = ((phi + np.pi) / (2 * np.pi) * 60).astype(int) % 60
    rb = np.array([r[bins == k].max() for k in range(60)])
    assert cyclic_maxima(rb, prominence=0.05) == 5, np.round(rb, 2)
    # the petals are at the spots (azimuths 90 + 72 k), grown out of the disc: the rim there is
    # more than 1.1 from the centre along the surface (a rolled petal curls back over itself, so
    # its projected radius no longer shows how far it grew)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    E = build_topology(F, len(V)).E
    graph = coo_matrix((np.linalg.norm(V[E[:, 1]] - V[E[:, 0]], axis=1), (E[:, 0], E[:, 1])), (len(V),) * 2)
    centre = int(np.argmin(np.hypot(V[:, 0], V[:, 1])))  # the disc centre stays on the axis
    dist = dijkstra(graph, directed=False, indices=centre)
    for k in range(5):
        near = np.abs((np.degrees(phi) - (90 + 72 * k) + 180) % 360 - 180) < 20
        assert dist[loop[near]].max() > 1.1, k
    # between two petals the rim stays near the disc's radius (it did not grow there)
    assert rb.min() < 1.02
    # the petals' extra length bends the rim out of the plane
    assert np.ptp(V[loop, 2]) > 0.2


def test_flower_petals_all_curl_to_the_same_side(flower):
    """Per petal, the vertices beyond r = 0.8 within 20° of its spot: their mean height above the
    centre (r < 0.3) is above it for all five, and at least 90 % of each petal's are on that side.
    The solves end at equilibria, and no frame self-intersects."""
    V, F, m = flower
    assert m["status"] == "done" and all(f["capped_steps"] == 0 and f["intersections"] == 0 for f in m["frames"])
    r = np.hypot(V[:, 0], V[:, 1])
    phi = np.degrees(np.arctan2(V[:, 1], V[:, 0]))
    z0 = V[r < 0.3, 2].mean()
    means, shares = [], []
    for k in range(5):
        near = (r > 0.8) & (np.abs((phi - (90 + 72 * k) + 180) % 360 - 180) < 20)
        h = V[near, 2] - z0
        means.append(h.mean())
        shares.append(np.mean(np.sign(h) == np.sign(h.mean())))
    # every one up, the side the petals' bend (< 0: towards the disc's +z normal) asks for
    assert min(means) > 0.05, np.round(means, 3)
    assert min(shares) >= 0.9, np.round(shares, 2)


def test_flower_petals_roll_over_past_vertical(flower):
    """The petals' bend is along their axes only (``bend: {along: -6}``), so each rolls along its
    length instead of lifting into a cup: near every petal's tip the side that faced up (+z, the
    disc's normal, which the centre keeps) has turned past vertical, up in the air (> 0.2 above the
    centre, not a fold at the root): its outer normal points down (n_z < −0.3) and back towards the
    centre (along the petal's axis ``u``, n·u < −0.3) at once, which a petal rolled less than ~110°
    has nowhere and a cup (normals up and out) never has. With the recipe's earlier isotropic
    ``bend: -10`` under the hinge form the lowest normals were +0.11 to +0.43: cups, not rolls."""
    V, F, _ = flower
    N = vertex_normals(V, F)
    r = np.hypot(V[:, 0], V[:, 1])
    phi = np.degrees(np.arctan2(V[:, 1], V[:, 0]))
    z0 = V[r < 0.3, 2].mean()
    assert N[r < 0.3, 2].mean() > 0.9  # the normals measured are the disc's +z side's
    back = []
    for k in range(5):
        a = np.radians(90 + 72 * k)
        u = np.array([np.cos(a), np.sin(a), 0.0])  # the petal's axis, out from the centre
        petal = (r > 0.5) & (np.abs((phi - (90 + 72 * k) + 180) % 360 - 180) < 15) & (V[:, 2] - z0 > 0.2)
        assert petal.any(), k  # the petal stands up in the air
        # how far each raised vertex is past vertical: both components at once
        both = np.minimum(-N[petal, 2], -(N[petal] @ u))
        back.append(both.max())
    assert min(back) > 0.3, np.round(back, 2)


# ---- (f) expansion texture ---------------------------------------------------------------------


def rim_waves_above_quadric(V: np.ndarray, F: np.ndarray) -> int:
    """Waves along a disc's rim after removing its overall cup or saddle: half the sign changes,
    around the boundary, of the height above the least-squares quadric ``z(x, y)`` of all vertices."""
    (loop,) = boundary_loops(V, F)
    x, y = V[:, 0], V[:, 1]
    A = np.c_[np.ones_like(x), x, y, x * x, x * y, y * y]
    coef = np.linalg.lstsq(A, V[:, 2], rcond=None)[0]
    return sign_changes((V[:, 2] - A @ coef)[loop]) // 2


@pytest.fixture(scope="module")
def cabbage_leaves(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cabbage")
    return {th: grow(tmp, "cabbage_leaf", "mesh.edge=0.08", f"material.thickness={th}", tag=f"t{th}")
            for th in (0.002, 0.02)}


def test_cabbage_leaf_rim_grows_and_crinkles_into_many_waves(cabbage_leaves):
    V, F = cabbage_leaves[0.002]  # the recipe's thickness
    (loop,) = boundary_loops(V, F)
    # the texture paints up to 1.6x per unit time at the rim (2.56x over the run), less on the veins
    assert 2.0 < loop_length(V, loop) / (2 * np.pi) < 2.56  # measured 2.29
    assert rim_waves_above_quadric(V, F) >= 9  # measured 10; the old smooth r^2 texture: 4
    assert np.ptp(V[:, 2]) > 0.3  # measured 0.88


def test_cabbage_leaf_has_more_waves_than_a_thick_one(cabbage_leaves):
    thin, thick = (rim_waves_above_quadric(*cabbage_leaves[th]) for th in (0.002, 0.02))
    assert thin > thick, (thin, thick)  # measured 10 > 7


# ---- (b) leaf from a stem ----------------------------------------------------------------------


def blade(V: np.ndarray) -> dict:
    """The blade a hot curve grew at the tip of the 0.3 stem the recipe extrudes from its sphere.

    ``stem``: median distance of the stem's vertices (``-0.5 < z < 0``) to their mean ``(x, y)``
    (the axis). The blade is what lies above the stem's tip when it started (``z > 0.7``) or further
    than 1.2 stem radii from the axis; ``extents``: its 5-95 % ranges along its principal axes,
    smallest first (robust to a stray spike), ``axes`` those axes (columns); ``side``: the fraction
    of its vertices on the ``+x`` side of the axis.
    """
    z = V[:, 2]
    st = (z > -0.5) & (z < 0.0)
    axis = V[st, :2].mean(axis=0)
    stem = float(np.median(np.hypot(*(V[st, :2] - axis).T)))
    b = (z > 0.7) | (np.hypot(*(V[:, :2] - axis).T) > 1.2 * stem)
    X = V[b] - V[b].mean(axis=0)
    axes = np.linalg.eigh(np.cov(X.T))[1]
    Q = X @ axes
    extents = np.percentile(Q, 95, axis=0) - np.percentile(Q, 5, axis=0)
    return {"stem": stem, "extents": extents, "axes": axes, "side": float(np.mean(V[b, 0] > axis[0]))}


def test_leaf_blade_is_thin_long_and_on_one_side_of_the_stem(tmp_path):
    V, _ = grow(tmp_path, "leaf_from_stem", "mesh.edge=0.06")
    m = blade(V)
    stem, (thin, _, long) = m["stem"], m["extents"]
    assert stem == pytest.approx(0.3, abs=0.05)  # the extruded stem keeps the sphere's radius
    assert abs(m["axes"][1, 0]) > 0.9  # thinnest across the hot curve's x-z plane (measured 1.00)
    assert long > 2.5 * stem, (long, stem)  # measured 3.5x
    assert thin < 0.35 * long and thin < 1.25 * stem, (thin, long, stem)  # measured 0.29x and 1.03x
    assert m["side"] > 0.85  # out to +x only, where the curve runs (measured 0.94)


# ---- shelf fungus (issue 23) ---------------------------------------------------------------------


def brackets(V: np.ndarray, radius: float, heights: list[float], half: float) -> list[dict]:
    """The brackets grown out of a trunk of ``radius`` around ``z``, one per window height.

    A bracket is what stands more than 0.02 off the trunk within ``half`` of its window's height.
    ``jut``: how far it reaches out of the trunk; ``attach``: the height its base spans (its vertices
    within a quarter of the jut of the trunk); ``tilt``: the angle between the vertical and the
    thinnest principal axis of its outer half (0 for a level shelf); ``z``: its mean height.
    """
    r = np.hypot(V[:, 0], V[:, 1])
    out = []
    for zc in heights:
        b = (np.abs(V[:, 2] - zc) < half) & (r > radius + 0.02)
        jut = float(r[b].max() - radius)
        base = b & (r < radius + 0.25 * jut)
        outer = b & (r > radius + 0.5 * jut)
        axes = np.linalg.eigh(np.cov((V[outer] - V[outer].mean(axis=0)).T))[1]
        out.append({"z": float(V[b, 2].mean()), "jut": jut, "attach": float(np.ptp(V[base, 2])),
                    "tilt": float(np.degrees(np.arccos(abs(axes[2, 0]))))})
    return out


def test_shelf_fungus_grows_level_brackets_stacked_up_the_trunk(tmp_path):
    import json

    from growcli.mechanics.contact import count_intersections

    V, F = grow(tmp_path, "shelf_fungus", "mesh.edge=0.08", "time.step=0.25", "time.frames={every: 1.5}")
    manifest = json.loads((tmp_path / "run" / "shelf_fungus" / "manifest.json").read_text())
    assert manifest["status"] == "done"
    assert [f["intersections"] for f in manifest["frames"]] == [0] * len(manifest["frames"])
    assert count_intersections(V, F) == 0
    found = brackets(V, 0.4, [0.6, 1.2, 1.8], half=0.3)
    for b in found:
        assert b["jut"] >= b["attach"], b  # a shelf jutting out, not a bump on the bark
        assert b["tilt"] < 25.0, b  # near-horizontal
    z = [b["z"] for b in found]
    assert z[0] + 0.4 < z[1] and z[1] + 0.4 < z[2], z  # stacked: each above the one below
    r = np.hypot(V[:, 0], V[:, 1])
    assert np.all(V[r > 0.42, 0] > 0), "brackets only on the +x side"  # the back is bare bark


# ---- (g) grown from the ground: every rules recipe (issue 23) -------------------------------------

def rules_recipes() -> list[str]:
    """Every shipped recipe with a ``rules:`` block (a new one is checked without being listed)."""
    import yaml

    return sorted(p.stem for p in RECIPES.glob("*.yaml") if "rules" in (yaml.safe_load(p.read_text()) or {}))


# The reduced size of each, as its own test grows it, so that the run is shared with that test's
# (conftest.py ``shipped``; tests/test_plants.py and tests/test_tropism.py); any other: a coarser edge only.
REDUCED = {"plant": ("mesh.edge=0.1", "time.step=0.27", "rules.productions.2.leaf.triangles=300",
                     "rules.productions.3.time.min=99"),  # no flowers (tests/test_plants.py PLANT_SIZE)
           "staghorn_coral": ("mesh.edge=0.085", "time.step=0.25", "output.attributes=[branch]"),
           "mushroom": ("mesh.edge=0.08",), "mushroom_normalized": ("mesh.edge=0.08",)}


# Known gaps (issue 23), strict so that each fails the suite the day it passes: these still grow from
# a seed sphere whose bulb shows. Every rules recipe now grows from its ground (the plant, the tree
# and both corals from a pinned disc), so the set is empty.
STILL_ON_A_SPHERE: set[str] = set()


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(
    strict=True, reason="still grows from a seed sphere (issue 23)")) if n in STILL_ON_A_SPHERE else n
    for n in rules_recipes()])
def test_rules_recipes_grow_from_the_ground_with_no_bulb(shipped, name):
    """No seed sphere showing as a bulb under the asset: the lowest 10 % of the final mesh by height
    spans at most twice what its base spans, the base being what it stands on, the vertices the
    recipe pins (a disc's or a sheet's rim; a seed sphere's pinned apex spans nothing, so its bulb
    fails); and the written mesh, on its default pivot, has its origin at the base: its lowest point
    at ``z = 0`` and its base centred on the axis, to within an edge."""
    from growcli.output import state as io

    sets = REDUCED.get(name, ("mesh.edge=0.085",))
    run = shipped(name, *sets)
    arrays, _ = io.load_checkpoint(run / "checkpoint.npz")
    V = arrays["V"]  # the simulation's frame
    stem = np.rint(arrays.get("field.leaf_id", np.zeros(len(V)))) == 0  # blade base rows are pinned too
    ground = arrays["field.attach_pin"].astype(bool) & stem
    assert ground.any(), f"{name} pins nothing to stand on"
    z0, z1 = V[:, 2].min(), V[:, 2].max()
    low = V[V[:, 2] <= z0 + 0.1 * (z1 - z0), :2]
    span_low, span_base = float(np.ptp(low, axis=0).max()), float(np.ptp(V[ground, :2], axis=0).max())
    assert span_low <= 2.0 * span_base, (name, span_low, span_base)
    W, _, _ = meshfile.read_mesh(run / f"{name}.ply")  # as written, on the recipe's default pivot
    edge = float(next(s for s in sets if s.startswith("mesh.edge=")).split("=")[1])
    assert abs(float(W[:, 2].min())) <= edge, (name, W[:, 2].min())
    foot = W[W[:, 2] <= W[:, 2].min() + 0.02 * np.ptp(W[:, 2]), :2]
    assert np.abs(0.5 * (foot.min(axis=0) + foot.max(axis=0))).max() <= edge, (name, foot.mean(axis=0))


def test_coral_seeds_give_several_tip_counts(tmp_path):
    """Variation that is structural (issue 23): eight seeds of ``branching_coral`` (``growcli batch
    --variants 8``, the coral_batch picture's command at the test size) end with at least three
    different numbers of tips (random 2- or 3-way splits, clearance stops, pruning)."""
    args = ["batch", str(RECIPES / "branching_coral.yaml"), "--variants", "8", "-o", str(tmp_path), "--quiet",
            "--no-contact-sheet"]
    for s in ("mesh.edge=0.085", "time.step=0.26", "output.preview=false", "output.formats=[ply]",
              "output.attributes=[]"):
        args += ["--set", s]
    assert main(args) == 0
    runs = [json.loads(p.read_text()) for p in sorted((tmp_path / "branching_coral").glob("v*/manifest.json"))]
    tips = [m["extra"]["tips"] for m in runs]
    assert len(runs) == 8 and all(m["status"] == "done" for m in runs), [m["status"] for m in runs]
    assert len(set(tips)) >= 3, tips
