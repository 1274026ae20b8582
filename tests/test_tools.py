"""Growth tools: kernels, activation, spots, surfaces, curves, events and state (growcli.tools)."""

import json

import numpy as np
import pytest

from growcli.streams import Streams
from growcli import recipe as rc
from growcli import selectors
from growcli.tools import curves, kernels
from growcli.mechanics.objective import Material
from growcli.mesh import vertex_normals
from growcli.primitives import disc, icosphere, rectangle
from growcli.simulate import EngineConfig, step
from growcli.surface import Surface
from growcli.tools.toolset import ToolSet


def make_recipe(tools_=(), events=(), mesh=None, growth=None, duration=4.0, step_=0.25):
    data = {"name": "t", "mesh": mesh or {"shape": "icosphere", "edge": 0.2},
            "time": {"duration": duration, "step": step_}, "tools": list(tools_), "events": list(events)}
    if growth is not None:
        data["growth"] = growth
    return rc.Recipe.model_validate(data)


def spot(**kw):
    body = {"name": "tip", "at": {"apex": [0, 0, 1]}, "radius": 0.8, "kernel": "smooth",
            "growth": {"d1": 1.5, "d2": 1.5, "angle": 0}}
    body.update(kw)
    return {"spot": body}


def sphere(edge=0.2):
    return Surface.from_mesh(*icosphere(1.0, edge))


def rate(L, u):
    """Length factor per unit time of ``logM : (n, 3, 3)`` along unit tangents ``u : (n, 3)``."""
    return np.exp(0.5 * np.einsum("ni,nij,nj->n", u, L, u))


def meridian(V):
    """Unit tangent pointing away from the +z pole (the radial direction of a spot there)."""
    T = np.c_[V[:, 0] * V[:, 2], V[:, 1] * V[:, 2], -(V[:, 0] ** 2 + V[:, 1] ** 2)]
    return T / np.maximum(np.linalg.norm(T, axis=1, keepdims=True), 1e-12)


# ---- kernels and activation ------------------------------------------------------------------


def test_kernel_profiles():
    x = np.array([0.0, 0.25, 0.5, 1.0, 1.5, np.inf])
    assert np.allclose(kernels.kernel_weight("constant", x), [1, 1, 1, 1, 0, 0])
    assert np.allclose(kernels.kernel_weight("linear", x), [1, 0.75, 0.5, 0, 0, 0])
    assert np.allclose(kernels.kernel_weight("smooth", x), [1, 1 - 3 / 16 + 2 / 64, 0.5, 0, 0, 0])
    g1 = np.exp(-4.5)
    sigma = np.array([1 / 3])  # radius = 3 sigma
    assert np.allclose(kernels.kernel_weight("gaussian", sigma), (np.exp(-0.5) - g1) / (1 - g1))
    assert np.allclose(kernels.kernel_weight("gaussian", x[[0, 3, 4]]), [1, 0, 0])
    fine = np.linspace(0, 1.2, 1201)
    for k in kernels.KERNELS:
        w = kernels.kernel_weight(k, fine)
        assert np.all(np.diff(w) <= 1e-15), k
        # the effective radius is the kernel's integral over its value at the centre
        tol = 2e-3 if k == "constant" else 1e-4  # the trapezoid rule and the step at x = 1
        assert kernels.effective_radius(k, 2.0) == pytest.approx(2.0 * np.trapezoid(w, fine), rel=tol)
    assert kernels.effective_radius("gaussian", 1.0) == pytest.approx(0.410, abs=1e-3)


def test_window_activation_is_averaged_over_the_interval():
    w = rc.Window(start=1.0, duration=2.0)
    mean = lambda a, b: float(kernels.mean_intensity(w, a, b - a))  # noqa: E731
    assert mean(0.0, 0.5) == 0.0
    assert mean(0.75, 1.25) == pytest.approx(0.5)
    assert mean(1.5, 2.0) == pytest.approx(1.0)
    assert mean(2.75, 3.25) == pytest.approx(0.5)
    assert mean(3.0, 4.0) == 0.0
    forever = rc.Window(start=1.0)
    assert float(kernels.mean_intensity(forever, 100.0, 1.0)) == 1.0


def _pointwise(keys, mode, t):
    """An independent evaluation of a key curve at one time."""
    ts = [k[0] for k in keys]
    if t <= ts[0]:
        return keys[0][1]
    if t >= ts[-1]:
        return keys[-1][1]
    i = max(j for j in range(len(ts)) if ts[j] <= t)
    s = (t - ts[i]) / (ts[i + 1] - ts[i])
    g = {"linear": s, "smooth": s * s * (3 - 2 * s), "step": 0.0}[mode]
    return keys[i][1] + (keys[i + 1][1] - keys[i][1]) * g


@pytest.mark.parametrize("mode", ["linear", "smooth", "step"])
def test_key_activation_integrals_are_exact(mode):
    keys = [[0.5, 0.2], [1.0, 1.0], [2.5, 0.6], [3.0, 0.0]]
    act = rc.Keys(keys=keys, interpolation=mode)
    for a, b in [(0.0, 0.4), (0.3, 0.9), (0.9, 2.7), (2.6, 3.5), (3.2, 4.0), (0.0, 4.0)]:
        tt = np.linspace(a, b, 40001)
        ref = np.trapezoid([_pointwise(keys, mode, x) for x in tt], tt) / (b - a)
        assert float(kernels.mean_intensity(act, a, b - a)) == pytest.approx(ref, abs=2e-5), (a, b)
    # constant before the first and after the last key
    assert float(kernels.mean_intensity(act, 0.0, 0.25)) == pytest.approx(0.2)
    assert float(kernels.mean_intensity(act, 5.0, 0.25)) == pytest.approx(0.0)


def test_per_vertex_time_windows():
    act = rc.Window()
    start = np.array([0.0, 1.0, 1.0, 5.0])
    end = np.array([np.inf, 1.1, 3.0, 6.0])
    m = kernels.mean_intensity(act, 1.0, 0.5, start, end)
    assert np.allclose(m, [1.0, 0.2, 1.0, 0.0])


# ---- spots -----------------------------------------------------------------------------------


def test_isotropic_spot_grows_a_bulge():
    recipe = make_recipe([spot(radius=0.7, growth={"d1": 1.6, "d2": 1.6, "angle": 0})])
    surf = sphere()
    ts, surf = ToolSet.from_recipe(recipe, surf)
    assert len(surf.anchor_face) == 1 and surf.anchor_points()[0] == pytest.approx([0, 0, 1], abs=1e-12)
    first = ts.log_metric(surf, 0.0, 0.25)
    # no growth beyond the radius (geodesic distance > 0.7 + an edge of slack) nor at the far side
    far = np.arccos(np.clip(surf.V[:, 2], -1, 1)) > 0.7 + 0.2
    assert np.all(first[far] == 0) and far.sum() > len(surf.V) // 2
    apex = int(np.argmax(surf.V[:, 2]))
    assert rate(first[apex:apex + 1], np.array([[1.0, 0, 0]]))[0] == pytest.approx(1.6, abs=0.005)  # ~full weight there
    cfg = EngineConfig(material=Material(thickness=0.02))
    rng = Streams(0)
    top, bottom = surf.V[:, 2].max(), surf.V[:, 2].min()
    for i in range(4):
        surf, rep = step(surf, ts.log_metric(surf, i * 0.25, 0.25), 0.25, cfg, rng, i)
    assert rep.solve.stop in ("force", "energy")
    assert surf.V[:, 2].max() - top > 0.2  # measured 0.30
    assert abs(surf.V[:, 2].min() - bottom) < 0.02  # measured 0.009
    assert ts.fields(surf)["growth"].max() == pytest.approx(0.6, abs=0.01)  # sqrt(d1 d2) - 1 at the centre


def test_anisotropic_spot_frame_is_radial_then_circumferential():
    surf = sphere(0.15)
    V = surf.V
    N = vertex_normals(V, surf.F)
    radial = meridian(V)
    circ = np.cross(N, radial)
    ring = (V[:, 2] < 0.97) & (V[:, 2] > 0.75)
    out = {}
    for angle in (0, 90):
        recipe = make_recipe([spot(growth={"d1": 1.6, "d2": 1.1, "angle": angle})])
        ts, s = ToolSet.from_recipe(recipe, surf)
        L = ts.log_metric(s, 0.0, 0.25)
        out[angle] = np.log(rate(L, radial))[ring], np.log(rate(L, circ))[ring]
    r0, c0 = out[0]
    # d1 radial at angle 0: log rates in the ratio log 1.6 / log 1.1, within the frame's accuracy
    assert np.median(r0 / c0) == pytest.approx(np.log(1.6) / np.log(1.1), rel=0.03)
    r90, c90 = out[90]
    assert np.median(c90 / r90) == pytest.approx(np.log(1.6) / np.log(1.1), rel=0.03)


def test_spot_with_a_fixed_frame_grows_along_that_direction_and_twists_it():
    surf = sphere(0.15)
    V = surf.V
    N = vertex_normals(V, surf.F)

    def along(a):  # unit tangent: world direction a projected into each tangent plane (0 where normal)
        T = a - (N @ a)[:, None] * N
        return T / np.maximum(np.linalg.norm(T, axis=1, keepdims=True), 1e-12)

    u = along(np.array([1.0, 0, 0]))
    w = np.cross(N, u)  # a quarter turn about the normal
    cap = V[:, 2] > 0.85
    for twist, t, angle in ((0, 0.0, 0.0), (30, 2.875, 90.0)):  # angle + twist * (t + dt/2)
        recipe = make_recipe([spot(growth={"d1": 1.6, "d2": 1.1, "angle": 0}, frame=[1, 0, 0], twist=twist)])
        ts, s = ToolSet.from_recipe(recipe, surf)
        L = ts.log_metric(s, t, 0.25)
        first, second = (u, w) if angle == 0 else (w, u)
        ratio = np.log(rate(L, first))[cap] / np.log(rate(L, second))[cap]
        # d1 along the frame direction everywhere on the cap (not radially, which would mix x and y)
        assert np.allclose(ratio, np.log(1.6) / np.log(1.1), rtol=0.02), (twist, ratio.min(), ratio.max())


def test_anisotropic_bulge_is_longer_along_d1():
    """d1 radial (angle 0) stretches the bulge out along its meridians: it rises higher than the same
    growth laid around it (angle 90), and its radial rest lengths grow more than the circumferential."""
    heights, grown = {}, {}
    for angle in (0, 90):
        recipe = make_recipe([spot(growth={"d1": 1.8, "d2": 1.0, "angle": angle})])
        ts, surf = ToolSet.from_recipe(recipe, sphere())
        V0, E, L0 = surf.V.copy(), surf.topo.E, surf.rest_len.copy()
        cfg = EngineConfig(material=Material(thickness=0.02))
        rng = Streams(0)
        for i in range(4):
            surf, _ = step(surf, ts.log_metric(surf, i * 0.25, 0.25), 0.25, cfg, rng, i)
        heights[angle] = surf.V[:, 2].max()
        mid = 0.5 * (V0[E[:, 0]] + V0[E[:, 1]])
        e = V0[E[:, 1]] - V0[E[:, 0]]
        c = np.abs(np.einsum("ij,ij->i", e / np.linalg.norm(e, axis=1)[:, None], meridian(mid)))
        near = (mid[:, 2] > 0.6) & (mid[:, 2] < 0.95)
        g = surf.rest_len / L0
        grown[angle] = g[near & (c > 0.9)].mean(), g[near & (c < 0.3)].mean()
    assert heights[0] - heights[90] > 0.2  # measured 1.375 vs 1.060
    assert grown[0][0] > grown[0][1] + 0.05  # radial 1.098, circumferential 1.005
    assert grown[90][1] > grown[90][0] + 0.05  # the other way round


def test_twist_rotates_the_frame():
    surf = sphere(0.15)
    recipe = make_recipe([spot(twist=30.0, growth={"d1": 1.5, "d2": 1.0, "angle": 10.0})])
    ts, s = ToolSet.from_recipe(recipe, surf)
    V, N = s.V, vertex_normals(s.V, s.F)
    ring = np.flatnonzero((V[:, 2] < 0.95) & (V[:, 2] > 0.8))
    radial = meridian(V[ring])
    circ = np.cross(N[ring], radial)
    for t0 in (0.0, 1.0, 2.5):
        L = ts.log_metric(s, t0, 0.5)[ring]
        w, Q = np.linalg.eigh(L)
        a = Q[:, :, -1]  # the most expanded direction
        ang = np.degrees(np.arctan2(np.einsum("ij,ij->i", a, circ), np.einsum("ij,ij->i", a, radial)))
        ang = (ang + 90) % 180 - 90  # a direction, not a vector
        expect = 10.0 + 30.0 * (t0 + 0.25)  # sampled at the interval's midpoint
        expect = (expect + 90) % 180 - 90
        assert np.median(ang) == pytest.approx(expect, abs=1.5)


def test_split_places_children_within_the_spread_deterministically():
    recipe = make_recipe([spot(radius=0.6)], events=[{"at": 1.0, "split": {"tool": "tip", "into": 3, "spread": 0.3}}])
    results = []
    for seed in (5, 5, 6):
        ts, surf = ToolSet.from_recipe(recipe, sphere(0.1))
        rng = np.random.default_rng(seed)
        assert ts.apply_events(surf, 0.5, 0.75, rng) == []  # not due yet
        recs = ts.apply_events(surf, 0.75, 1.0, rng)
        assert ts.apply_events(surf, 1.0, 1.25, rng) == []  # fires once
        assert len(recs) == 1 and recs[0]["event"] == "split"
        assert recs[0]["children"] == ["tip.1", "tip.2", "tip.3"]
        assert [s.name for s in ts.spots] == ["tip.1", "tip.2", "tip.3"]
        assert len(surf.anchor_face) == 4 and recs[0]["anchors"] == [1, 2, 3]
        P = surf.anchor_points()
        d = np.linalg.norm(P[1:] - P[0], axis=1)
        # in the tangent plane at `spread`, then onto the sphere: chord a little shorter
        assert np.all(d <= 0.3 + 1e-9) and np.all(d > 0.27)
        gaps = np.linalg.norm(P[1:, None] - P[None, 1:], axis=2)[np.triu_indices(3, 1)]
        assert gaps.min() > 0.3  # spread out around the parent (evenly, jittered by < 30°)
        results.append(P[1:])
        L = ts.log_metric(surf, 1.0, 0.25)
        assert np.abs(L).max() > 0
        json.dumps(recs)
    assert np.array_equal(results[0], results[1])
    assert not np.allclose(results[0], results[2])


def test_stop_and_start_events():
    recipe = make_recipe([spot()], events=[{"at": 1.0, "stop": {"tool": "tip"}}, {"at": 2.0, "start": {"tool": "tip"}}])
    ts, surf = ToolSet.from_recipe(recipe, sphere())
    rng = np.random.default_rng(0)
    assert np.abs(ts.log_metric(surf, 0.0, 0.25)).max() > 0
    assert [r["event"] for r in ts.apply_events(surf, 0.75, 1.0, rng)] == ["stop"]
    assert np.abs(ts.log_metric(surf, 1.0, 0.25)).max() == 0
    assert [r["event"] for r in ts.apply_events(surf, 1.0, 2.0, rng)] == ["start"]
    assert np.abs(ts.log_metric(surf, 2.0, 0.25)).max() > 0


def test_disabled_tool_waits_for_start_and_event_at_zero_fires_on_first_call():
    recipe = make_recipe([spot(enabled=False)], events=[{"at": 0.0, "start": {"tool": "tip"}}])
    ts, surf = ToolSet.from_recipe(recipe, sphere())
    assert np.abs(ts.log_metric(surf, 0.0, 0.25)).max() == 0
    assert len(ts.apply_events(surf, 0.0, 0.25, np.random.default_rng(0))) == 1
    assert np.abs(ts.log_metric(surf, 0.25, 0.25)).max() > 0


# ---- surfaces and regions --------------------------------------------------------------------


def test_region_selectors():
    V, F = disc(1.0, 0.05)
    r = np.linalg.norm(V[:, :2], axis=1)
    phi = np.degrees(np.arctan2(V[:, 1], V[:, 0]))
    def mask(region):
        tool = {"surface": {"name": "s", "region": region, "growth": {"d1": 1, "d2": 1}}}
        recipe = make_recipe([tool], mesh={"shape": "disc", "edge": 0.05})
        return selectors.region_mask(recipe.tools[0].surface.region, V, F)

    assert mask({"all": True}).all()
    b = mask({"boundary": {"within": 0.1}})
    assert b[r > 0.91].all() and not b[r < 0.89].any()  # geodesic = radial distance to the rim here
    h = mask({"height": {"axis": [1, 0, 0], "min": 0.2, "max": 0.5}})
    assert np.array_equal(h, (V[:, 0] >= 0.2) & (V[:, 0] <= 0.5))
    h = mask({"height": {"axis": [0, 1, 0], "max": -0.3}})
    assert np.array_equal(h, V[:, 1] <= -0.3)
    sec = mask({"sector": {"center": 45, "width": 20, "repeat": 4}})
    off = np.min([np.abs((phi - c + 180) % 360 - 180) for c in (45, 135, 225, 315)], axis=0)
    assert np.array_equal(sec, off <= 10) and 0.15 < sec[r > 0.5].mean() < 0.08 * 4
    s = mask({"sphere": {"center": [0.3, 0.1, 0], "radius": 0.25}})
    assert np.array_equal(s, np.linalg.norm(V - [0.3, 0.1, 0], axis=1) <= 0.25)
    bx = mask({"box": {"center": [0, 0.5, 0], "size": [0.4, 0.2, 1]}})
    assert np.array_equal(bx, (np.abs(V[:, 0]) <= 0.2) & (np.abs(V[:, 1] - 0.5) <= 0.1))
    assert np.flatnonzero(mask({"vertices": [3, 7, 7, 0]})).tolist() == [0, 3, 7]
    near = mask({"near": {"at": {"point": [0.3, 0.0, 0.2]}, "radius": 0.2}})
    dd = np.linalg.norm(V - [0.3, 0, 0], axis=1)
    assert near[dd < 0.19].all() and not near[dd > 0.21].any()
    with pytest.raises(ValueError, match="vertices: vertex 99999"):
        mask({"vertices": [99999]})


def test_boundary_region_on_a_closed_mesh_and_bad_vertex_selector_are_errors():
    band = {"surface": {"name": "s", "region": {"boundary": {"within": 0.1}}, "growth": {"d1": 1, "d2": 1}}}
    recipe = make_recipe([band])
    with pytest.raises(ValueError, match=r"tools\.0\.surface\.region\.boundary: the mesh is closed"):
        ToolSet.from_recipe(recipe, sphere())
    with pytest.raises(ValueError, match=r"tools\.0\.spot\.at\.vertex: vertex 5000 does not exist"):
        ToolSet.from_recipe(make_recipe([spot(at={"vertex": 5000})]), sphere())


def test_surface_tool_mask_survives_as_a_field_and_grows_its_region():
    recipe = make_recipe([{"surface": {"name": "cap", "region": {"height": {"min": 0.5}}, "intensity": 0.5,
                                       "growth": {"d1": 1.44, "d2": 1.44}}}])
    ts, surf = ToolSet.from_recipe(recipe, sphere())
    m = surf.fields["mask:cap"]
    assert m.dtype == np.float64 and np.array_equal(m > 0, surf.V[:, 2] >= 0.5)
    g = ts.fields(surf)["growth"]
    assert np.all(g == 0)  # nothing applied yet
    ts.log_metric(surf, 0.0, 0.25)
    g = ts.fields(surf)["growth"]
    assert np.allclose(g[m > 0], 1.2 - 1.0) and np.all(g[m == 0] == 0)  # 1.44 ** 0.5 in log space


def test_time_offset_and_pace_window():
    recipe = make_recipe([{"surface": {"name": "s", "region": {"all": True}, "time_offset": 1.0, "pace": 0.5,
                                       "growth": {"d1": 1.5, "d2": 1.5}}}])
    ts, surf = ToolSet.from_recipe(recipe, sphere(0.4))
    full = np.abs(ts.log_metric(surf, 1.5, 0.5)).max()
    assert full == pytest.approx(2 * np.log(1.5), rel=1e-9)  # the trace direction: 2 log d
    for t, frac in [(0.0, 0.0), (0.75, 0.5), (2.0, 1.0), (2.75, 0.5), (3.0, 0.0), (3.5, 0.0)]:
        assert np.abs(ts.log_metric(surf, t, 0.5)).max() == pytest.approx(frac * full, abs=1e-12), t


def test_rigid_region_blocks_all_growth_and_stiffens():
    ribs = {"surface": {"name": "ribs", "region": {"sector": {"width": 10, "repeat": 6}}, "rigid": True,
                        "stiffness": 10}}
    recipe = make_recipe([ribs, spot(radius=3.0, kernel="constant")], growth={"uniform": 1.2})
    ts, surf = ToolSet.from_recipe(recipe, sphere())
    on = surf.fields["mask:ribs"] > 0
    assert 0 < on.mean() < 0.3
    L = ts.log_metric(surf, 0.0, 0.25)
    assert np.all(L[on] == 0)
    g = ts.fields(surf)["growth"]
    assert np.allclose(g[~on], np.sqrt(1.2 * 1.2 * 1.5 * 1.5) - 1)  # global growth and the spot add in log space
    k = ts.stiffness(surf)
    assert np.array_equal(k, np.where(on, 10.0, 1.0))
    ts2, s2 = ToolSet.from_recipe(make_recipe([spot()], growth={"uniform": 1.2}), sphere())
    assert ts2.stiffness(s2) is None


def test_rigid_surface_with_an_activation_is_refused():
    ribs = {"surface": {"name": "ribs", "region": {"all": True}, "rigid": True, "activation": {"start": 1.0}}}
    with pytest.raises(NotImplementedError, match=r"tools\.0\.surface\.activation: .* not supported yet"):
        ToolSet.from_recipe(make_recipe([ribs]), sphere())


def test_painted_frame_is_carried_as_the_surface_turns():
    V, F = disc(1.0, 0.1)
    paint = {"surface": {"name": "s", "region": {"all": True}, "growth": {"d1": 1.5, "d2": 1.0, "angle": 30}}}
    recipe = make_recipe([paint], mesh={"shape": "disc", "edge": 0.1})
    ts, surf = ToolSet.from_recipe(recipe, Surface.from_mesh(V, F))
    assert np.allclose(surf.fields["frame_dir"], [1, 0, 0])
    L = ts.log_metric(surf, 0, 0.25)
    a = np.radians(30)
    assert np.allclose(rate(L, np.tile([np.cos(a), np.sin(a), 0], (len(V), 1))), 1.5)
    # tilt the sheet about y by 90° in steps: +x turns into -z, which the frame follows
    for deg in np.linspace(0, 90, 7)[1:]:
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        surf.V = V @ np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
        L = ts.log_metric(surf, 0, 0.25)
    assert np.allclose(surf.fields["frame_dir"], [0, 0, -1], atol=1e-9)
    d1 = np.tile([0, np.sin(a), -np.cos(a)], (len(V), 1))
    assert np.allclose(rate(L, d1), 1.5)


def test_global_tensor_growth_uses_the_painted_frame():
    recipe = make_recipe(growth={"d1": 1.3, "d2": 1.1, "angle": 90}, mesh={"shape": "rectangle", "edge": 0.1})
    ts, surf = ToolSet.from_recipe(recipe, Surface.from_mesh(*rectangle(1.0, 1.0, 0.1)))
    L = ts.log_metric(surf, 0, 0.1)
    n = len(surf.V)
    assert np.allclose(rate(L, np.tile([0, 1, 0], (n, 1))), 1.3)
    assert np.allclose(rate(L, np.tile([1, 0, 0], (n, 1))), 1.1)


# ---- curves ----------------------------------------------------------------------------------


def test_straight_curve_distance_and_frame():
    V, F = rectangle(2.0, 1.0, 0.05)
    curve = {"curve": {"name": "c", "points": [{"point": [-0.6, 0, 0]}, {"point": [0.6, 0, 0]}], "radius": 0.2,
                       "kernel": "constant", "d_tangent": 1.2, "d_normal": 1.5}}
    ts, surf = ToolSet.from_recipe(make_recipe([curve], mesh={"shape": "rectangle", "width": 2.0, "edge": 0.05}),
                                   Surface.from_mesh(V, F))
    L = ts.log_metric(surf, 0, 0.25)
    n = len(V)
    x, y = V[:, 0], np.abs(V[:, 1])
    inside = (np.abs(x) < 0.55) & (y < 0.18)
    assert np.allclose(rate(L, np.tile([1, 0, 0], (n, 1)))[inside], 1.2)
    assert np.allclose(rate(L, np.tile([0, 1, 0], (n, 1)))[inside], 1.5)
    # beyond the band (distance to the segment > radius): nothing
    dseg = np.hypot(np.maximum(np.abs(x) - 0.6, 0), y)
    assert np.all(L[dseg > 0.22] == 0)
    assert np.all(np.abs(L[dseg < 0.18]).max(axis=(1, 2)) > 0)  # also around the ends


def test_curve_intensity_texture_along_u():
    V, F = rectangle(2.0, 1.0, 0.05)
    curve = {"curve": {"name": "c", "points": [{"point": [-0.8, 0, 0]}, {"point": [0.0, 0, 0]}, {"point": [0.8, 0, 0]}],
                       "radius": 0.15, "kernel": "constant", "d_normal": 2.0, "intensity": [0.0, 1.0]}}
    ts, surf = ToolSet.from_recipe(make_recipe([curve], mesh={"shape": "rectangle", "width": 2.0, "edge": 0.05}),
                                   Surface.from_mesh(V, F))
    L = ts.log_metric(surf, 0, 0.25)
    on = (np.abs(V[:, 1]) < 0.03) & (np.abs(V[:, 0]) < 0.75)  # the rows nearest the curve (|y| = 0.0217)
    assert on.sum() >= 20
    lr = np.log(rate(L, np.tile([0, 1, 0], (len(V), 1))))[on] / np.log(2.0)
    u = (V[on, 0] + 0.8) / 1.6  # two equal segments: u is the arc length fraction
    assert np.allclose(lr, u, atol=0.04)  # the nearest sample is within half an edge


def test_curve_time_offset_and_pace_along_u():
    V, F = rectangle(2.0, 1.0, 0.05)
    curve = {"curve": {"name": "c", "points": [{"point": [-0.8, 0, 0]}, {"point": [0.8, 0, 0]}], "radius": 0.15,
                       "kernel": "constant", "d_normal": 2.0, "time_offset": [0.0, 2.0], "pace": [1.0]}}
    ts, surf = ToolSet.from_recipe(make_recipe([curve], mesh={"shape": "rectangle", "width": 2.0, "edge": 0.05}),
                                   Surface.from_mesh(V, F))
    on = (np.abs(V[:, 1]) < 0.03) & (np.abs(V[:, 0]) < 0.75)  # the rows nearest the curve (|y| = 0.0217)
    assert on.sum() >= 20
    t0 = 2.0 * (V[on, 0] + 0.8) / 1.6  # each point grows during [t0(u), t0(u) + 1)
    across = np.tile([0, 1, 0], (len(V), 1))
    for t in (0.5, 1.5, 2.5):
        frac = np.log(rate(ts.log_metric(surf, t, 0.1), across))[on] / np.log(2.0)
        expect = ((t0 <= t) & (t < t0 + 1)).astype(float)
        clear = (np.abs(t - t0) > 0.15) & (np.abs(t - t0 - 1) > 0.15)  # away from the window's edges
        assert clear.sum() >= 10 and np.allclose(frac[clear], expect[clear]), t


def test_sample_texture_rules():
    u = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    assert np.allclose(curves.sample_texture([0.3], u, 4, False), 0.3)
    # one value per control point, open: at u = k / 3
    assert np.allclose(curves.sample_texture([0, 3, 6, 9], np.array([0, 1 / 3, 0.5, 1]), 4, False), [0, 3, 4.5, 9])
    # closed: at u = k / 4 and back to the first at u = 1
    assert np.allclose(curves.sample_texture([0, 4, 8, 4], u, 4, True), [0, 4, 8, 4, 0])
    # any other length: resampled over [0, 1]
    assert np.allclose(curves.sample_texture([0, 1, 0], u, 4, True), [0, 0.5, 1, 0.5, 0])


def test_normalisation_formula():
    assert np.allclose(curves.normalized_tangent_rate(1.5, [0.0, 2.0], 0.05, 1.0), [1.0, 1.05])
    assert np.allclose(curves.normalized_tangent_rate(1.5, 2.0, 0.05, 0.0), 1.0)
    assert curves.normalized_tangent_rate(0.5, 100.0, 0.1, 1.0) == curves.MIN_NORMALIZED_RATE


def test_polyline_curvature_of_a_circle_on_a_sphere():
    s = 0.6  # geodesic radius around the pole
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    P = np.c_[np.sin(s) * np.cos(a), np.sin(s) * np.sin(a), np.full_like(a, np.cos(s))]
    k = curves.polyline_curvature(P, P, closed=True)
    assert np.allclose(k, np.cos(s) / np.sin(s), rtol=1e-9)  # geodesic curvature cot(s) / R
    assert np.allclose(curves.polyline_curvature(P, P, closed=False)[[0, -1]], 0)


def test_around_curve_is_normalised_to_keep_a_circle_flat():
    V, F = disc(1.0, 0.05)
    curve = {"curve": {"name": "rim", "around": {"apex": [0, 0, 1], "distance": 0.5}, "radius": 0.1, "kernel": "smooth",
                       "d_normal": 1.5, "normalize": {"factor": 1}}}
    ts, surf = ToolSet.from_recipe(make_recipe([curve], mesh={"shape": "disc", "edge": 0.05}), Surface.from_mesh(V, F))
    P = surf.anchor_points()
    assert len(P) >= 8
    assert np.allclose(np.linalg.norm(P[:, :2], axis=1), 0.5, atol=0.005)
    az = np.degrees(np.arctan2(P[:, 1], P[:, 0]))
    assert abs(az[0]) < 0.5 and np.allclose(np.diff(az[: len(P) // 2]), 360 / len(P), atol=0.5)
    L = ts.log_metric(surf, 0, 0.25)
    r = np.linalg.norm(V[:, :2], axis=1)
    on = np.abs(r - 0.5) < 0.01
    tang = np.c_[-V[:, 1], V[:, 0], 0 * r] / np.maximum(r, 1e-9)[:, None]
    # dT = 1 + (dN - 1) r_eff / rho with r_eff = radius / 2 for the smooth kernel, rho = 0.5
    assert np.allclose(rate(L, tang)[on], 1 + 0.5 * 0.05 / 0.5, atol=0.005)
    assert rate(L, tang)[on].mean() == pytest.approx(1.05, abs=0.001)
    assert np.allclose(rate(L, np.c_[V[:, :2], 0 * r] / np.maximum(r, 1e-9)[:, None])[on], 1.5, atol=0.01)


def test_normalisation_uses_the_curvature_in_space_on_a_stem():
    # a ring round a cylinder is a geodesic (no geodesic curvature), yet to fold out into a flat flange
    # it must lengthen by r_eff / R: the normalisation's rho is the ring's radius in space
    from growcli.primitives import cylinder

    R = 0.5
    V, F = cylinder(R, 1.0, 0.05)
    a = np.radians(np.arange(0, 360, 15))
    pts = [{"point": [R * np.cos(x), R * np.sin(x), 0.5]} for x in a]
    curve = {"curve": {"name": "ring", "points": pts, "closed": True, "radius": 0.1, "kernel": "smooth",
                       "d_normal": 1.5, "normalize": {"factor": 1}}}
    ts, surf = ToolSet.from_recipe(make_recipe([curve], mesh={"shape": "cylinder", "radius": R, "edge": 0.05}),
                                   Surface.from_mesh(V, F))
    L = ts.log_metric(surf, 0, 0.25)
    on = np.abs(V[:, 2] - 0.5) < 0.01
    r = np.hypot(V[:, 0], V[:, 1])
    around = np.c_[-V[:, 1], V[:, 0], 0 * r] / r[:, None]
    # the 24-gon through the points has the circle's curvature 1 / R (r_eff = radius / 2, smooth kernel)
    assert np.allclose(rate(L, around)[on], 1 + 0.5 * 0.05 / R, atol=0.003)
    assert np.allclose(rate(L, np.tile([0.0, 0.0, 1.0], (len(V), 1)))[on], 1.5, atol=0.01)

def test_half_circle_around_curve_spans_its_arc():
    V, F = disc(1.0, 0.05)
    curve = {"curve": {"name": "leaf", "around": {"apex": [0, 0, 1], "distance": 0.4, "arc": 180, "heading": 90},
                       "radius": 0.1, "d_normal": 1.5}}
    ts, surf = ToolSet.from_recipe(make_recipe([curve], mesh={"shape": "disc", "edge": 0.05}), Surface.from_mesh(V, F))
    assert ts.curves[0].anchors and not make_recipe([curve], mesh={"shape": "disc", "edge": 0.05}).tools[0].curve.closed
    P = surf.anchor_points()
    az = np.degrees(np.arctan2(P[:, 1], P[:, 0]))
    assert az[0] == pytest.approx(0, abs=1) and az[-1] == pytest.approx(180, abs=1)
    assert np.all(P[:, 1] > -0.01)


# ---- state -----------------------------------------------------------------------------------


def test_state_restore_round_trip():
    recipe = make_recipe(
        [spot(radius=0.6, twist=20.0, growth={"d1": 1.4, "d2": 1.1, "angle": 0}),
         {"surface": {"name": "band", "region": {"height": {"max": -0.5}}, "growth": {"d1": 1.2, "d2": 1.0}}}],
        events=[{"at": 0.5, "split": {"tool": "tip", "into": 2, "spread": 0.3}},
                {"at": 1.0, "stop": {"tool": "tip.2"}}],
    )
    ts, surf = ToolSet.from_recipe(recipe, sphere())
    rng = np.random.default_rng(3)
    ts.log_metric(surf, 0.0, 0.5)
    ts.apply_events(surf, 0.0, 0.5, rng)
    ts.apply_events(surf, 0.5, 1.0, rng)
    state = json.loads(json.dumps(ts.state()))
    again = ToolSet.restore(recipe, state)
    assert again.state() == ts.state()
    # a checkpoint of the surface (log_metric re-projects its frame_dir in place)
    saved = Surface(V=surf.V.copy(), F=surf.F.copy(), rest_len=surf.rest_len, rest_H=surf.rest_H,
                    fields={k: v.copy() for k, v in surf.fields.items()}, anchor_face=surf.anchor_face.copy(),
                    anchor_bary=surf.anchor_bary.copy())
    a = ts.log_metric(surf, 1.0, 0.5)
    b = again.log_metric(saved, 1.0, 0.5)
    assert np.array_equal(a, b) and np.abs(a).max() > 0
    assert np.array_equal(surf.fields["frame_dir"], saved.fields["frame_dir"])
    assert np.array_equal(ts.fields(surf)["growth"], again.fields(saved)["growth"])
    assert again.apply_events(surf, 1.0, 4.0, rng) == []  # nothing fires twice
    assert [s.name for s in again.spots] == ["tip.1", "tip.2"] and not again.spots[1].enabled
    with pytest.raises(ValueError, match="version"):
        ToolSet.restore(recipe, {**state, "version": 99})


def test_same_recipe_same_field():
    recipe = make_recipe([spot(growth={"d1": 1.4, "d2": 1.2, "angle": 15})])
    a = ToolSet.from_recipe(recipe, sphere())
    b = ToolSet.from_recipe(recipe, sphere())
    assert np.array_equal(a[0].log_metric(a[1], 0.5, 0.25), b[0].log_metric(b[1], 0.5, 0.25))
