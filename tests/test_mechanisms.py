"""The paper's remaining mechanisms (issue 14): hot curves with anisotropy and a time profile along
them, the small curve across an apex, painting from curves and painted time windows, and the fold
wavelength an elastic foundation selects."""

from pathlib import Path

import numpy as np
import pytest

from growcli import recipe as rc
from growcli.tools import curves
from growcli.cli import main
from growcli.primitives import rectangle
from growcli.surface import Surface
from growcli.tools.toolset import ToolSet

RECIPES = Path(__file__).resolve().parent.parent / "recipes"


def make_recipe(tools_, mesh, duration=4.0, step=0.25):
    return rc.Recipe.model_validate({"name": "t", "mesh": mesh, "time": {"duration": duration, "step": step},
                                     "tools": list(tools_)})


def rate(L, u):
    """Length factor per unit time of ``logM : (n, 3, 3)`` along unit tangents ``u : (n, 3)``."""
    return np.exp(0.5 * np.einsum("ni,nij,nj->n", u, L, u))


SHEET = {"shape": "rectangle", "width": 2.0, "edge": 0.05}


def sheet():
    return Surface.from_mesh(*rectangle(2.0, 1.0, 0.05))


# ---- hot curves: anisotropy along the curve, a profile over normalised local time -------------


def test_curve_anisotropy_varies_along_the_curve():
    """d_tangent and d_normal per control point, linear along u: at the ends the given values, in the
    middle their mean (three equal segments, u = arc-length fraction)."""
    curve = {"curve": {"name": "c", "points": [{"point": [x, 0, 0]} for x in (-0.9, -0.3, 0.3, 0.9)],
                       "radius": 0.15, "kernel": "constant", "d_tangent": [1.0, 1.2, 1.4, 1.6],
                       "d_normal": [2.0, 2.0, 1.5, 1.0]}}
    surf = sheet()
    ts, surf = ToolSet.from_recipe(make_recipe([curve], SHEET), surf)
    L = ts.log_metric(surf, 0, 0.25)
    V = surf.V
    n = len(V)
    on = (np.abs(V[:, 1]) < 0.03) & (np.abs(V[:, 0]) < 0.85)
    u = (V[on, 0] + 0.9) / 1.8
    along = rate(L, np.tile([1.0, 0, 0], (n, 1)))[on]
    across = rate(L, np.tile([0, 1.0, 0], (n, 1)))[on]
    assert on.sum() > 20
    assert np.allclose(along, np.interp(u, [0, 1 / 3, 2 / 3, 1], [1.0, 1.2, 1.4, 1.6]), atol=0.01)
    assert np.allclose(across, np.interp(u, [0, 1 / 3, 2 / 3, 1], [2.0, 2.0, 1.5, 1.0]), atol=0.02)
    assert along.max() > 1.5 and along.min() < 1.1  # it does vary


def test_profile_mean_is_the_exact_mean_of_the_piecewise_linear_profile():
    prof = [0.0, 1.0, 0.0]  # a tent over s in [0, 1]
    assert np.allclose(curves.profile_mean(prof, np.array([0.0]), np.array([1.0])), 0.5)
    assert np.allclose(curves.profile_mean(prof, np.array([0.25]), np.array([0.5])), 0.75)
    assert np.allclose(curves.profile_mean(prof, np.array([-1.0]), np.array([0.0])), 0.0)  # before s = 0
    assert np.allclose(curves.profile_mean(prof, np.array([1.0]), np.array([3.0])), 0.0)  # after s = 1
    assert np.allclose(curves.profile_mean([0.7], np.array([0.5]), np.array([1.5])), 0.35)  # half inside


def test_curve_profile_over_normalised_local_time():
    """Each point grows with the intensity I(s), s = (t − t0(u))·pace(u): with t0 from 0 to 2 along
    the curve and pace 0.5 (two time units), a tent profile peaks at t = t0 + 1 there."""
    curve = {"curve": {"name": "c", "points": [{"point": [-0.8, 0, 0]}, {"point": [0.8, 0, 0]}], "radius": 0.15,
                       "kernel": "constant", "d_normal": 2.0, "time_offset": [0.0, 2.0], "pace": [0.5],
                       "profile": [0.0, 1.0, 0.0]}}
    ts, surf = ToolSet.from_recipe(make_recipe([curve], SHEET), sheet())
    V = surf.V
    on = (np.abs(V[:, 1]) < 0.03) & (np.abs(V[:, 0]) < 0.75)
    t0 = 2.0 * (V[on, 0] + 0.8) / 1.6
    across = np.tile([0, 1.0, 0], (len(V), 1))
    dt = 0.01
    for t in (0.5, 1.0, 2.0, 2.5):
        frac = np.log(rate(ts.log_metric(surf, t, dt), across))[on] / np.log(2.0)
        s = (t + 0.5 * dt - t0) * 0.5
        expect = np.clip(1.0 - np.abs(2.0 * s - 1.0), 0.0, None) * ((s >= 0) & (s <= 1))
        assert np.allclose(frac, expect, atol=0.03), t
    assert frac.max() > 0.5  # at t = 2.5 the middle of the curve is at its peak


@pytest.mark.parametrize("body, where", [
    ({"profile": [0.0, 1.0]}, "profile: a profile is a function of s"),
    ({"d_tangent": [1.0, 0.0]}, "d_tangent.1"),
    ({"d_normal": 1001.0}, "d_normal"),  # growth factors are in [1e-3, 1e3]
    ({"profile": [0.0, 1.5], "pace": [1.0]}, "profile.1"),
    ({"d_tangent": [1.0, 1.2], "normalize": {"factor": 1.0}}, "d_tangent: normalize computes d_tangent"),
])
def test_bad_curve_values_are_refused_with_their_path(tmp_path, capsys, body, where):
    import yaml

    c = {"name": "c", "points": [{"point": [-0.5, 0, 0]}, {"point": [0.5, 0, 0]}], "radius": 0.2, **body}
    p = tmp_path / "r.yaml"
    p.write_text(yaml.safe_dump({"name": "t", "mesh": {"shape": "rectangle", "edge": 0.25},
                                 "time": {"duration": 0.5, "step": 0.25}, "tools": [{"curve": c}]}))
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"{p}:" in err and f"tools.0.curve.{where}" in err, err
    assert "Traceback" not in err


# ---- painting from curves, painted time windows ------------------------------------------------


def surface_tool(**body):
    return {"surface": {"name": "p", "region": {"all": True}, **body}}


def test_curves_paint_their_vertices_and_laplace_spreads_between_them():
    """Two painted curves, the sheet's left and right sides (x = ∓1), paint intensity 0 and 1: the
    harmonic field between them is the linear ramp, and a curve with one value per point paints the
    arc-length interpolation of them along itself."""
    side = lambda x: [{"point": [x, -0.5, 0]}, {"point": [x, 0.5, 0]}]  # noqa: E731
    interp = {"curves": [{"points": side(-1.0), "intensity": 0.0}, {"points": side(1.0), "intensity": 1.0}]}
    recipe = make_recipe([surface_tool(growth={"d1": 1.5, "d2": 1.5}, interpolate=interp)], SHEET)
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    x = surf.V[:, 0]
    assert np.allclose(surf.fields["tex:p:intensity"], (x + 1) / 2, atol=1e-6)
    # values per point along one curve (the bottom side), spread: 0 at its left end, 1 at its right
    interp = {"curves": [{"points": [{"point": [-1, -0.5, 0]}, {"point": [0, -0.5, 0]}, {"point": [1, -0.5, 0]}],
                          "intensity": [0.0, 0.25, 1.0]}]}
    ts, surf = ToolSet.from_recipe(make_recipe([surface_tool(growth={"d1": 1.5, "d2": 1.5}, interpolate=interp)],
                                               SHEET), sheet())
    w = surf.fields["tex:p:intensity"]
    bottom = np.isclose(surf.V[:, 1], -0.5)
    assert np.allclose(w[bottom], np.interp(x[bottom], [-1, 0, 1], [0.0, 0.25, 1.0]), atol=1e-9)
    assert 0.1 < w[np.argmin(np.linalg.norm(surf.V - [0, 0.5, 0], axis=1))] < 0.9  # spread up the sheet
    assert w.min() >= 0.0 and w.max() <= 1.0


def test_interpolated_time_window_makes_growth_sweep_across_the_sheet():
    """t0 painted 0 at the left side and 2 at the right (pace 1 everywhere): a vertex grows during
    [t0(x), t0(x) + 1), t0 = x + 1 by Laplace interpolation."""
    side = lambda x: [{"point": [x, -0.5, 0]}, {"point": [x, 0.5, 0]}]  # noqa: E731
    interp = {"curves": [{"points": side(-1.0), "time_offset": 0.0, "pace": 1.0},
                         {"points": side(1.0), "time_offset": 2.0, "pace": 1.0}]}
    recipe = make_recipe([surface_tool(growth={"d1": 1.5, "d2": 1.5}, interpolate=interp)], SHEET)
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    x = surf.V[:, 0]
    t0 = surf.fields["tex:p:time_offset"]
    assert np.allclose(t0, x + 1, atol=1e-6)
    across = np.tile([0, 1.0, 0], (len(x), 1))
    for t in (0.5, 1.5, 2.5):
        frac = np.log(rate(ts.log_metric(surf, t, 0.01), across)) / np.log(1.5)
        expect = ((t0 <= t) & (t < t0 + 1)).astype(float)
        clear = (np.abs(t - t0) > 0.05) & (np.abs(t - t0 - 1) > 0.05)
        assert np.allclose(frac[clear], expect[clear]), t
        assert 0.2 < expect.mean() < 0.8  # part of the sheet grows, part waits or is done


def test_points_paint_a_time_window_too():
    pts = [{"at": {"point": [-1, 0, 0]}, "time_offset": 1.0}, {"at": {"point": [1, 0, 0]}, "time_offset": 3.0}]
    recipe = make_recipe([surface_tool(growth={"d1": 1.5, "d2": 1.5}, pace=1.0, interpolate={"points": pts})], SHEET)
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    t0 = surf.fields["tex:p:time_offset"]
    assert t0.min() == pytest.approx(1.0) and t0.max() == pytest.approx(3.0)
    L = ts.log_metric(surf, 0.5, 0.1)  # before every vertex's window
    assert np.all(L == 0)


def test_texture_paints_time_offset_and_pace(tmp_path):
    from test_textures import left_half_image

    left_half_image(tmp_path / "left.png")  # white on the left half (x < 0), black on the right
    tex = {"file": "left.png", "projection": "planar", "size": [2.0, 1.0], "offset": [-1.0, -0.5], "wrap": "clamp",
           "channels": {"time_offset": {"channel": "r", "range": [2.0, 0.0]}, "pace": {"channel": "r",
                                                                                      "range": [1.0, 2.0]}}}
    data = {"name": "t", "mesh": SHEET, "time": {"duration": 4.0, "step": 0.25},
            "tools": [surface_tool(growth={"d1": 1.5, "d2": 1.5}, texture=tex)]}
    recipe = rc.Recipe.model_validate(data, context={"base_dir": str(tmp_path)})
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    x = surf.V[:, 0]
    left, right = x < -0.2, x > 0.2
    t0, pace = surf.fields["tex:p:time_offset"], surf.fields["tex:p:pace"]
    assert np.allclose(t0[left], 0.0) and np.allclose(t0[right], 2.0)
    assert np.allclose(pace[left], 2.0) and np.allclose(pace[right], 1.0)
    grows = lambda t: np.abs(ts.log_metric(surf, t, 0.05)).max(axis=(1, 2)) > 0  # noqa: E731
    assert grows(0.1)[left].all() and not grows(0.1)[right].any()  # left: [0, 0.5); right: [2, 3)
    assert not grows(1.0)[left].any() and not grows(1.0)[right].any()
    assert grows(2.5)[right].all() and not grows(2.5)[left].any()


@pytest.mark.parametrize("interp, where", [
    ({"curves": [{"points": [{"point": [0, 0, 0]}, {"point": [1, 0, 0]}], "intensity": [0.0, 0.5, 1.0]}]},
     "interpolate.curves.0.intensity: 3 values for 2 points"),
    ({"curves": [{"points": [{"point": [0, 0, 0]}, {"point": [1, 0, 0]}], "pace": 0.0}]},
     "interpolate.curves.0.pace"),
    ({"curves": [{"points": [{"point": [0, 0, 0]}, {"point": [1, 0, 0]}], "time_offset": 2e6}]},
     "interpolate.curves.0.time_offset"),
    ({"points": [{"at": {"vertex": 0}, "intensity": 1.0}],
      "curves": [{"points": [{"point": [0, 0, 0]}, {"point": [1, 0, 0]}], "pace": 1.0}]},
     "interpolate.curves.0: paints pace but points.0 paints intensity"),
    ({}, "interpolate: interpolate needs painted points, curves, or both"),
])
def test_bad_painted_curves_are_refused_with_their_path(tmp_path, capsys, interp, where):
    import yaml

    p = tmp_path / "r.yaml"
    p.write_text(yaml.safe_dump({"name": "t", "mesh": {"shape": "rectangle", "edge": 0.25},
                                 "time": {"duration": 0.5, "step": 0.25},
                                 "tools": [surface_tool(growth={"d1": 1.2, "d2": 1.2}, interpolate=interp)]}))
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"{p}:" in err and f"tools.0.surface.{where}" in err, err
    assert "Traceback" not in err


# ---- the small curve across an apex -------------------------------------------------------------


def test_curve_across_an_apex_is_the_half_circle_over_it():
    """``around: {across: true}`` on a unit sphere: the points lie in the plane of the apex normal and
    the heading (x-z for heading 0, y-z for 90), one on the apex, the ends at geodesic distance
    ``distance`` on either side; its band grows the apex itself (an arc around it would not)."""
    from growcli.primitives import icosphere

    V, F = icosphere(1.0, 0.1)
    dist = 0.5 * np.pi * 0.8
    for heading, side in ((0.0, 0), (90.0, 1)):
        face, bary = curves.across_vertex_points(int(np.argmax(V[:, 2])), dist, heading, "normal", V, F)
        P = np.einsum("pi,pij->pj", bary, V[F[face]])
        P /= np.linalg.norm(P, axis=1, keepdims=True)
        assert len(P) >= 9 and len(P) % 2 == 1
        assert np.abs(P[:, 1 - side]).max() < 0.03  # in the section's plane (the mesh is a polyhedron)
        geo = np.arccos(np.clip(P[:, 2], -1, 1)) * np.sign(P[:, side])
        assert np.allclose(geo, np.linspace(-dist, dist, len(P)), atol=0.03)
        assert P[len(P) // 2, 2] > 0.999  # the middle point is on the apex
    curve = {"curve": {"name": "blade", "around": {"apex": [0, 0, 1], "distance": 0.6, "across": True},
                       "radius": 0.15, "kernel": "constant", "d_normal": 2.0}}
    recipe = make_recipe([curve], {"shape": "icosphere", "edge": 0.1})
    ts, surf = ToolSet.from_recipe(recipe, Surface.from_mesh(V, F))
    assert recipe.tools[0].curve.closed is False
    L = ts.log_metric(surf, 0, 0.25)
    top = int(np.argmax(V[:, 2]))
    across_dir = np.tile([0.0, 1.0, 0.0], (len(V), 1))  # across the x-z section at the apex
    assert rate(L[[top]], across_dir[[top]])[0] == pytest.approx(2.0, rel=1e-6)
    grows = np.abs(L).max(axis=(1, 2)) > 0
    assert np.abs(V[grows, 1]).max() < 0.2 and V[grows, 0].min() < -0.5 and V[grows, 0].max() > 0.5


def test_across_refuses_an_arc_and_closed(tmp_path, capsys):
    import yaml

    # any given arc, 360 too: the rule a rule's `spawn` follows (schema/tool_parts.ArcOrAcross)
    for extra, where in (({"arc": 180}, "around.arc: an arc is a part"), ({"arc": 360}, "around.arc: an arc is a part"),
                         ({"closed": True}, "closed: a curve across")):
        c = {"name": "c", "around": {"apex": [0, 0, 1], "distance": 0.5, "across": True, **({} if "closed" in extra
                                                                                              else extra)},
             "radius": 0.2, **({"closed": True} if "closed" in extra else {})}
        p = tmp_path / "r.yaml"
        p.write_text(yaml.safe_dump({"name": "t", "time": {"duration": 0.5, "step": 0.25}, "tools": [{"curve": c}]}))
        assert main(["validate", str(p)]) == 2
        err = capsys.readouterr().err
        assert f"tools.0.curve.{where}" in err, err


def _stretch(V0, V, E, where, direction):
    """Mean length ratio of the edges with both ends in ``where`` and within 31° of ``direction`` (the
    mesh's rows run along x; its other edges are at ±60°)."""
    d = V0[E[:, 1]] - V0[E[:, 0]]
    L0 = np.linalg.norm(d, axis=1)
    aligned = np.abs(d @ direction) / L0 > np.cos(np.radians(31))
    sel = where[E[:, 0]] & where[E[:, 1]] & aligned
    assert sel.sum() >= 3
    return float(np.mean(np.linalg.norm(V[E[sel, 1]] - V[E[sel, 0]], axis=1) / L0[sel]))


@pytest.mark.slow  # a shipped recipe grown whole through the CLI, 2.3 CPU-seconds
def test_curve_wave_recipe_grows_across_at_its_start_along_at_its_end_and_later(tmp_path):
    """recipes/curve_wave.yaml at a reduced size (no remeshing: vertices keep their identity)."""
    import trimesh

    from growcli.mesh import build_topology

    out = tmp_path / "out"
    assert main(["run", str(RECIPES / "curve_wave.yaml"), "-o", str(out), "--quiet", "--set", "mesh.edge=0.1"]) == 0
    V0, F = rectangle(2.0, 1.0, 0.1)
    E = build_topology(F, len(V0)).E
    run = out / "curve_wave"
    V = np.asarray(trimesh.load(run / "curve_wave.ply", process=False).vertices)
    early = np.asarray(trimesh.load(run / "frames" / "curve_wave.0001.ply", process=False).vertices)  # t = 0.75
    assert V.shape == V0.shape
    band = np.abs(V0[:, 1]) < 0.12
    start, end = band & (V0[:, 0] < -0.5), band & (V0[:, 0] > 0.5)
    x, y = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    # the wave grows across at the start (1.8 at u = 0 over the tent's mean 1/2: about 1.34 at the
    # curve), along at the end (1.5 at u = 1: about 1.22)
    assert _stretch(V0, V, E, start, y) > 1.15 and _stretch(V0, V, E, start, x) < 1.08
    assert _stretch(V0, V, E, end, x) > 1.1 and _stretch(V0, V, E, end, y) < 1.08
    # at t = 0.75 the wave has passed over the start (t0 = 0) but not reached the end (t0 >= 1.1)
    assert _stretch(V0, early, E, start, y) > 1.03  # the tent has risen to 0.375 at u = 0
    assert abs(_stretch(V0, early, E, end, x) - 1.0) < 0.02


@pytest.mark.slow  # a shipped recipe grown whole through the CLI, 2.0 CPU-seconds
def test_painted_front_recipe_grows_each_side_in_its_painted_window(tmp_path):
    """recipes/painted_front.yaml at a reduced size: the left side grows during [0, 1), the right
    during [1, 3) (t0 and pace painted along the two sides, interpolated between)."""
    import trimesh

    out = tmp_path / "out"
    assert main(["run", str(RECIPES / "painted_front.yaml"), "-o", str(out), "--quiet", "--set", "mesh.edge=0.1"]) == 0
    V0, _ = rectangle(2.0, 1.0, 0.1)
    run = out / "painted_front"
    left, right = np.flatnonzero(np.isclose(V0[:, 0], -1.0)), np.flatnonzero(np.isclose(V0[:, 0], 1.0))
    left, right = left[np.argsort(V0[left, 1])], right[np.argsort(V0[right, 1])]

    def length(V, side):
        return float(np.linalg.norm(np.diff(V[side], axis=0), axis=1).sum())

    at1 = np.asarray(trimesh.load(run / "frames" / "painted_front.0002.ply", process=False).vertices)  # t = 1
    end = np.asarray(trimesh.load(run / "painted_front.ply", process=False).vertices)
    assert length(at1, left) == pytest.approx(1.3, rel=0.05)
    assert length(at1, right) == pytest.approx(1.0, rel=0.05)
    assert length(end, left) == pytest.approx(1.3, rel=0.05)
    assert length(end, right) == pytest.approx(1.69, rel=0.05)


def _head_widths(tmp_path, tag, *sets):
    import trimesh

    out = tmp_path / tag
    args = ["run", str(RECIPES / "apex_crest.yaml"), "-o", str(out), "--quiet", "--set", "mesh.edge=0.075"]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 0
    V = np.asarray(trimesh.load(out / "apex_crest" / "apex_crest.ply", process=False).vertices)
    head = V[V[:, 2] > V[:, 2].max() - 0.45]
    return float(np.ptp(head[:, 0])), float(np.ptp(head[:, 1]))


@pytest.mark.slow  # two runs of a shipped recipe through the CLI, 8 CPU-seconds
def test_apex_crest_recipe_grows_a_crest_in_the_plane_of_its_heading(tmp_path):
    """recipes/apex_crest.yaml at a reduced size: the curve across the apex flattens the head in its
    own plane, which its heading turns (0: x-z, 90: y-z)."""
    wx, wy = _head_widths(tmp_path, "h0")
    assert wx > 1.12 * wy, (wx, wy)
    wx, wy = _head_widths(tmp_path, "h90", "tools.1.curve.around.heading=90")
    assert wy > 1.12 * wx, (wx, wy)


# ---- the elastic foundation ----------------------------------------------------------------------


def test_foundation_energy_matches_its_finite_difference_gradient():
    from fd import fd_gradient

    from growcli.mechanics.foundation import foundation_energy, stiffness_for_wavelength

    rng = np.random.default_rng(3)
    V = rng.normal(size=(7, 3))
    area = rng.uniform(0.1, 1.0, 7)
    n = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
    p = np.array([0.1, 0.2, -0.3])
    k = stiffness_for_wavelength(2e-3, 0.4)
    assert k == pytest.approx(2e-3 * (2 * np.pi / 0.4) ** 4)
    E, G = foundation_energy(V, p, n, area, k, np.zeros_like(V))
    assert E == pytest.approx(0.5 * k * np.sum(area * ((V - p) @ n) ** 2))
    assert np.allclose(G, fd_gradient(lambda X: foundation_energy(X, p, n, area, k)[0], V, 1e-6), rtol=1e-6, atol=1e-9)


def measured_wavelength(V, length=4.0, bins=80):
    """Wavelength of the wrinkles of a strip along x: the height profile (mean z per x bin), its
    Fourier peak (Hann window, zero-padded) and, independently, twice the mean distance between the
    zero crossings of its clear part (|z| above a fifth of the largest)."""
    x, z = V[:, 0], V[:, 2]
    edges = np.linspace(-length / 2, length / 2, bins + 1)
    k = np.clip(np.digitize(x, edges) - 1, 0, bins - 1)
    cnt = np.bincount(k, minlength=bins)
    zc = np.bincount(k, z, bins)[cnt > 0] / cnt[cnt > 0]
    xc = (0.5 * (edges[1:] + edges[:-1]))[cnt > 0]
    zc = zc - zc.mean()
    xs = np.linspace(xc[0], xc[-1], 256)
    spectrum = np.abs(np.fft.rfft(np.interp(xs, xc, zc) * np.hanning(256), 1 << 14))
    freq = np.fft.rfftfreq(1 << 14, xs[1] - xs[0])
    by_fft = 1.0 / freq[np.argmax(spectrum[1:]) + 1]
    clear = np.abs(zc) > 0.2 * np.abs(zc).max()
    s, xk = np.sign(zc[clear]), xc[clear]
    cr = np.flatnonzero(s[1:] * s[:-1] < 0)
    by_crossings = 2.0 * (xk[cr[-1]] - xk[cr[0]]) / (len(cr) - 1)
    return by_fft, by_crossings


@pytest.mark.slow  # recipes/wrinkles.yaml twice at full size through the CLI, 7 CPU-seconds
def test_wrinkle_wavelength_follows_the_foundation_wavelength(tmp_path):
    """recipes/wrinkles.yaml (the default solver and bending) with material.foundation.wavelength 0.5
    and 1.0: the measured wavelengths (both measures) are the set ones, 2π (D/k)^¼ with the plate's
    D, within 8 %, and each solve ends on a tolerance, not the cap."""
    import json

    import trimesh

    got = {}
    for lam in (0.5, 1.0):
        out = tmp_path / f"w{lam}"
        assert main(["run", str(RECIPES / "wrinkles.yaml"), "-o", str(out), "--quiet",
                     "--set", f"material.foundation.wavelength={lam}"]) == 0
        run = out / "wrinkles"
        frames = json.loads((run / "manifest.json").read_text())["frames"]
        assert all(f["capped_steps"] == 0 for f in frames)
        V = np.asarray(trimesh.load(run / "wrinkles.ply", process=False).vertices)
        assert np.abs(V[:, 2]).max() > 0.01  # it wrinkled
        got[lam] = measured_wavelength(V)
        assert got[lam] == pytest.approx((lam, lam), rel=0.08), got


@pytest.mark.parametrize("value, where", [(0, "material.foundation.wavelength"),
                                          (5e3, "material.foundation.wavelength"),
                                          ("[0, 0, 0]", "material.foundation.normal")])
def test_bad_foundation_is_refused(tmp_path, capsys, value, where):
    key = "normal" if "normal" in where else "wavelength"
    p = tmp_path / "r.yaml"
    p.write_text("name: t\nmesh: {shape: rectangle, edge: 0.1}\ntime: {duration: 0.5, step: 0.25}\n"
                 f"material:\n  foundation: {{wavelength: 0.5, {key}: {value}}}\n")
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"{p}:5:" in err and where in err, err


def test_a_wavelength_the_mesh_cannot_resolve_is_refused(tmp_path, capsys):
    """Under 4 edges a wave aliases onto the lattice: refused at the wavelength's line."""
    p = tmp_path / "r.yaml"
    p.write_text("name: t\nmesh: {shape: rectangle, edge: 0.25}\ntime: {duration: 0.5, step: 0.25}\n"
                 "material:\n  foundation: {wavelength: 0.5}\n")
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"{p}:5:" in err and "material.foundation.wavelength: got 0.5, under 4 edges of 0.25" in err, err
    p.write_text(p.read_text().replace("edge: 0.25", "edge: 0.125"))
    assert main(["validate", str(p)]) == 0
