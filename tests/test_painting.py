"""Painting hot surfaces: mask-image regions, Laplace interpolation of painted points (growcli.paint.painting)
and mesh UVs (growcli.primitives, the ``uv`` projection)."""

from pathlib import Path

import numpy as np
import pytest
from test_textures import left_half_image, write_image

from growcli import growth
from growcli.paint import painting
from growcli import recipe as rc
from growcli.cli import main
from growcli.geodesic import cotan_laplacian
from growcli.mesh import vertex_normals
from growcli.primitives import cylinder, icosphere, load_mesh, primitive_uv, rectangle
from growcli.scene import apply_constraints, initial_surface
from growcli.surface import Surface
from growcli.tools.toolset import ToolSet

SHEET = {"shape": "rectangle", "width": 2.0, "height": 1.0, "edge": 0.1}
# the image of left_half_image spans the 2 x 1 sheet
SPAN = {"size": [2.0, 1.0], "offset": [-1.0, -0.5], "wrap": "clamp"}


def make_recipe(tools_, tmp_path, mesh=None, constraints=()):
    data = {"name": "t", "mesh": mesh or SHEET, "time": {"duration": 1.0, "step": 0.25}, "tools": list(tools_),
            "constraints": list(constraints)}
    return rc.Recipe.model_validate(data, context={"base_dir": str(tmp_path)})


def surface_tool(**body):
    return {"surface": {"name": "p", "region": {"all": True}, **body}}


def sheet():
    return Surface.from_mesh(*rectangle(2.0, 1.0, 0.1))


def rate(L, u):
    """Length factor per unit time of ``logM : (n, 3, 3)`` along unit tangents ``u : (n, 3)``."""
    return np.exp(0.5 * np.einsum("ni,nij,nj->n", u, L, u))


# ---- mask regions ----------------------------------------------------------------------------


def test_mask_image_grows_exactly_the_masked_half(tmp_path):
    left_half_image(tmp_path / "left.png")
    region = {"mask": {"file": "left.png", "threshold": 0.5, **SPAN}}
    recipe = make_recipe([surface_tool(region=region, growth={"d1": 1.5, "d2": 1.5})], tmp_path)
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    x = surf.V[:, 0]
    # bilinear between the texel centres at x = ±1/16 crosses 0.5 at x = 0
    assert np.array_equal(surf.fields["mask:p"], (x <= 0).astype(float))
    logM = ts.log_metric(surf, 0.0, 0.25)
    E = surf.topo.E
    rest, _ = growth.grow(surf.V, surf.F, E, surf.rest_len, surf.rest_H, logM, 0.25)
    g = rest / surf.rest_len
    left, right = x[E].max(axis=1) <= 0, x[E].min(axis=1) > 0
    assert left.sum() > 100 and right.sum() > 100
    assert np.allclose(g[left], 1.5 ** 0.25) and np.allclose(g[right], 1.0, rtol=0, atol=1e-12)
    assert np.all(logM[x > 0] == 0)


def test_soft_mask_is_the_channel_value_and_constraints_take_at_least_half(tmp_path):
    img = np.zeros((2, 16, 4))
    img[:, :8, 2] = 1.0  # blue on the left half
    write_image(tmp_path / "blue.exr", img)
    region = {"mask": {"file": "blue.exr", "channel": "b", **SPAN}}
    recipe = make_recipe([surface_tool(region=region, growth={"d1": 1.2, "d2": 1.2})], tmp_path,
                         constraints=[{"pin": {"select": region}}])
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    x, m = surf.V[:, 0], surf.fields["mask:p"]
    band = np.abs(x) < 1 / 16
    assert band.sum() >= 4
    assert np.allclose(m[band], 0.5 - x[band] * 8)  # the bilinear ramp between the two texel centres
    assert np.all(m[x <= -1 / 16] == 1) and np.all(m[x >= 1 / 16] == 0)
    # a half-strength mask grows at half the log rate
    L = ts.log_metric(surf, 0.0, 1.0)
    ex = np.tile([1.0, 0.0, 0.0], (len(x), 1))
    assert np.allclose(np.log(rate(L, ex)), m * np.log(1.2))
    pinned = apply_constraints(recipe, surf).fields["attach_pin"]
    assert np.array_equal(pinned, m >= 0.5) and 0 < pinned.sum() < len(x)


# ---- Laplace interpolation -------------------------------------------------------------------


def test_harmonic_interpolation_is_linear_between_two_painted_sides():
    V, F = rectangle(2.0, 0.5, 0.1)
    x = V[:, 0]
    sides = np.flatnonzero(np.isclose(np.abs(x), 1.0))
    u = painting.harmonic(cotan_laplacian(V, F), sides, np.where(x[sides] < 0, 1.0, 3.0))
    assert np.allclose(u, 2.0 + x, atol=1e-10)  # the cotan Laplacian reproduces linear functions
    # two points: reproduced there, and within their values elsewhere (maximum principle)
    a, b = (int(np.argmin(np.linalg.norm(V - [s, 0, 0], axis=1))) for s in (-0.5, 0.5))
    u = painting.harmonic(cotan_laplacian(V, F), [a, b], [[1.0, -2.0], [2.0, 5.0]])
    assert np.allclose(u[[a, b]], [[1.0, -2.0], [2.0, 5.0]])
    assert u[:, 0].min() >= 1.0 - 1e-12 and u[:, 0].max() <= 2.0 + 1e-12
    assert np.ptp(u[:, 0]) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no painted point"):
        V2, F2 = np.vstack([V, V + [5.0, 0, 0]]), np.vstack([F, F + len(V)])
        painting.harmonic(cotan_laplacian(V2, F2), [a], [1.0])


def test_interpolated_intensity_through_the_recipe(tmp_path):
    V, _ = rectangle(2.0, 1.0, 0.1)
    x = V[:, 0]
    sides = np.flatnonzero(np.isclose(np.abs(x), 1.0))
    points = [{"at": {"vertex": int(v)}, "intensity": 0.0 if x[v] < 0 else 1.0} for v in sides]
    recipe = make_recipe([surface_tool(growth={"d1": 1.5, "d2": 1.5}, interpolate={"points": points})], tmp_path)
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    w = surf.fields["tex:p:intensity"]
    assert np.allclose(w, (x + 1) / 2, atol=1e-10)
    L = ts.log_metric(surf, 0.0, 1.0)
    assert np.allclose(np.log(rate(L, np.tile([0.0, 1.0, 0.0], (len(x), 1)))), w * np.log(1.5))


def painted_tensors(tmp_path, points, mesh=None, surf=None):
    recipe = make_recipe([surface_tool(interpolate={"points": points})], tmp_path, mesh=mesh)
    ts, surf = ToolSet.from_recipe(recipe, surf or sheet())
    return ts, surf, {k: surf.fields[f"tex:p:{k}"] for k in ("d1", "d2", "angle")}


def test_tensor_interpolation_frame_from_coefficients_eigenvalues_interpolated(tmp_path):
    P = [([-0.9, -0.4, 0], 2.0, 1.0, 30.0), ([0.9, 0.4, 0], 1.2, 1.8, 100.0), ([0.0, 0.45, 0], 1.5, 1.5, 0.0),
         ([0.5, -0.45, 0], 1.0, 2.5, 170.0)]
    V, F = rectangle(2.0, 1.0, 0.1)
    verts = np.array([int(np.argmin(np.linalg.norm(V - p, axis=1))) for p, *_ in P])
    points = [{"at": {"vertex": int(v)}, "d1": d1, "d2": d2, "angle": a} for v, (_, d1, d2, a) in zip(verts, P)]
    ts, surf, got = painted_tensors(tmp_path, points)
    d1p, d2p, ap = (np.array([q[i] for q in P]) for i in (1, 2, 3))
    # the painted values come back at the painted vertices (angles modulo 180, where anisotropic)
    assert np.allclose(got["d1"][verts], d1p) and np.allclose(got["d2"][verts], d2p)
    aniso = d1p != d2p
    assert np.allclose(np.cos(np.radians(2 * (got["angle"][verts] - ap)))[aniso], 1.0)
    # eigenvalues: d1 and d2 interpolated separately (harmonic, within the painted range)
    Lc = cotan_laplacian(V, F)
    assert np.allclose(got["d1"], painting.harmonic(Lc, verts, d1p))
    assert np.allclose(got["d2"], painting.harmonic(Lc, verts, d2p))
    # frame: the major axis of the coefficient-interpolated tensors (the frame of a flat sheet is +x)
    def R(a):
        return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])

    T = np.array([R(np.radians(a)) @ np.diag([d1, d2]) @ R(np.radians(a)).T for _, d1, d2, a in P])
    Ti = painting.harmonic(Lc, verts, T.reshape(-1, 4)).reshape(-1, 2, 2)
    w, U = np.linalg.eigh(Ti)
    major = U[:, :, 1]
    th = np.radians(got["angle"])
    e1 = np.stack([np.cos(th), np.sin(th)], axis=1)
    along_major = np.where((got["d1"] >= got["d2"])[:, None], e1, np.stack([-e1[:, 1], e1[:, 0]], axis=1))
    clear = (w[:, 1] - w[:, 0]) > 1e-6
    assert clear.mean() > 0.95
    assert np.allclose(np.abs(np.einsum("ni,ni->n", along_major, major))[clear], 1.0, atol=1e-9)
    # the growth field: d1 along the rebuilt frame, d2 across it; SPD (positive factors) everywhere
    L = ts.log_metric(surf, 0.0, 1.0)
    e1_3 = np.c_[e1, np.zeros(len(e1))]
    e2_3 = np.c_[-e1[:, 1], e1[:, 0], np.zeros(len(e1))]
    assert np.allclose(rate(L, e1_3), got["d1"]) and np.allclose(rate(L, e2_3), got["d2"])
    assert got["d1"].min() >= 1.0 and got["d2"].min() >= 1.0 and np.all(np.isfinite(L))
    # a plain coefficient average would lose anisotropy: its eigenvalues are not the interpolated ones
    assert np.abs(np.sort(w, axis=1) - np.sort(np.c_[got["d1"], got["d2"]], axis=1)).max() > 0.1


def test_tensor_interpolation_uses_a_common_frame_on_a_sphere(tmp_path):
    """Tensors painted along the parallels of a sphere (d1 around z) stay along them in between,
    though the painted frame direction (the meridians, growth.axis_frames) turns from point to
    point, and by 180 degrees across a pole."""
    V, F = icosphere(1.0, 0.3)
    surf = Surface.from_mesh(V, F)
    N = vertex_normals(V, F)
    frame = growth.axis_frames(N)
    azim = np.cross([0.0, 0.0, 1.0], N)
    azim /= np.maximum(np.linalg.norm(azim, axis=1, keepdims=True), 1e-12)
    picks = [int(np.argmax(V @ d)) for d in
             ([1, 0, 0.3], [0, 1, -0.3], [-1, 0.2, 0.2], [0.3, -1, 0], [0.7, 0.7, -0.6], [-0.6, -0.6, 0.6])]
    ang = np.degrees(np.arctan2(np.einsum("ij,ij->i", np.cross(frame[picks], azim[picks]), N[picks]),
                                np.einsum("ij,ij->i", frame[picks], azim[picks])))
    points = [{"at": {"vertex": v}, "d1": 1.6, "d2": 1.1, "angle": float(a)} for v, a in zip(picks, ang)]
    _, surf, got = painted_tensors(tmp_path, points, mesh={"shape": "icosphere", "edge": 0.3}, surf=surf)
    th = np.radians(got["angle"])
    e1 = np.cos(th)[:, None] * frame + np.sin(th)[:, None] * np.cross(N, frame)
    belt = np.abs(V[:, 2]) < 0.6
    assert np.allclose(got["d1"], 1.6) and np.allclose(got["d2"], 1.1)
    # measured 0.976; interpolating angles in each vertex's own frame instead gives 0.001
    assert np.abs(np.einsum("ij,ij->i", e1, azim))[belt].min() > 0.95


# ---- UVs ---------------------------------------------------------------------------------------


def test_uv_projection_on_a_rectangle_equals_the_planar_one(tmp_path):
    img = np.random.default_rng(0).random((5, 7, 3))
    write_image(tmp_path / "noise.exr", img)
    chans = {"d1": "r", "angle": "g", "intensity": "b"}
    tex_uv = {"file": "noise.exr", "projection": "uv", "channels": chans}
    tex_planar = {"file": "noise.exr", "size": [2.0, 1.0], "offset": [-1.0, -0.5], "channels": chans}
    fields = []
    for tex in (tex_uv, tex_planar):
        recipe = make_recipe([surface_tool(growth={"d1": 1.5, "d2": 1.5}, texture=tex)], tmp_path)
        _, surf = ToolSet.from_recipe(recipe, initial_surface(recipe))
        fields.append({k: v for k, v in surf.fields.items() if k.startswith("tex:")})
    assert set(fields[0]) == {"tex:p:d1", "tex:p:angle", "tex:p:intensity"}
    for k in fields[0]:
        assert np.allclose(fields[0][k], fields[1][k], rtol=0, atol=1e-12)
    # the cylinder's (azimuth, height) UVs are its cylindrical projection
    V, _ = cylinder(0.5, 2.0, 0.2)
    from growcli.paint import textures

    s, t = textures.project(V, "cylindrical", size=(1.0, 2.0))
    uv = primitive_uv("cylinder", V, radius=0.5, height=2.0, edge=0.2)
    assert np.allclose(uv, np.c_[s, t]) and uv.min() >= 0 and uv[:, 0].max() < 1
    assert primitive_uv("icosphere", icosphere(1.0, 0.5)[0], radius=1.0, edge=0.5) is None


def test_uv_field_survives_remeshing_and_a_mask_reads_it(tmp_path):
    from growcli.remeshing.remesh import remesh

    recipe = make_recipe([], tmp_path)
    surf = initial_surface(recipe)
    uv = surf.fields["uv"]
    assert uv.shape == (len(surf.V), 2)
    assert np.allclose(uv, np.c_[surf.V[:, 0] / 2 + 0.5, surf.V[:, 1] + 0.5])
    out = remesh(surf.V, surf.F, surf.rest_len, surf.rest_H, 0.06, fields=surf.fields)
    assert len(out.V) > 1.5 * len(surf.V)
    assert np.allclose(out.fields["uv"], np.c_[out.V[:, 0] / 2 + 0.5, out.V[:, 1] + 0.5], atol=1e-12)
    # a mask region through the uv projection, on the initial mesh
    left_half_image(tmp_path / "left.png")
    recipe = make_recipe([surface_tool(region={"mask": {"file": "left.png", "projection": "uv", "threshold": 0.5,
                                                                   "wrap": "clamp"}},
                                       growth={"d1": 1.2, "d2": 1.2})], tmp_path)
    _, s2 = ToolSet.from_recipe(recipe, initial_surface(recipe))
    assert np.array_equal(s2.fields["mask:p"], (s2.V[:, 0] <= 1e-12).astype(float))


def write_obj(path: Path, V, F, uv, uv_faces=None) -> Path:
    uv_faces = F if uv_faces is None else uv_faces
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in V] + [f"vt {u:.17g} {v:.17g}" for u, v in uv]
    lines += [f"f {a + 1}/{ta + 1} {b + 1}/{tb + 1} {c + 1}/{tc + 1}" for (a, b, c), (ta, tb, tc) in zip(F, uv_faces)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_obj_with_uvs_round_trips_and_seams_are_welded_and_refused(tmp_path):
    V, F = rectangle(2.0, 1.0, 0.25)
    uv = primitive_uv("rectangle", V, width=2.0, height=1.0)
    p = write_obj(tmp_path / "sheet.obj", V, F, uv)
    V2, F2, uv2 = load_mesh(p, uv=True)
    assert np.array_equal(V2, V) and np.array_equal(F2, F) and np.allclose(uv2, uv, rtol=0, atol=1e-15)
    assert load_mesh(p)[0].shape == V.shape
    # glTF (a scene in trimesh) keeps them too
    import trimesh

    m = trimesh.Trimesh(V, F, process=False)
    m.visual = trimesh.visual.TextureVisuals(uv=uv, material=trimesh.visual.material.PBRMaterial())
    (tmp_path / "sheet.glb").write_bytes(m.export(file_type="glb"))
    V4, F4, uv4 = load_mesh(tmp_path / "sheet.glb", uv=True)
    assert np.allclose(V4, V, atol=1e-6) and np.array_equal(F4, F) and np.allclose(uv4, uv, atol=1e-6)
    # a texture through the file's UVs, end to end
    left_half_image(tmp_path / "left.png")
    tex = {"file": "left.png", "projection": "uv", "wrap": "clamp", "channels": {"intensity": "r"}}
    recipe = make_recipe([surface_tool(growth={"d1": 1.5, "d2": 1.5}, texture=tex)], tmp_path,
                         mesh={"file": "sheet.obj", "edge": 0.25})
    _, surf = ToolSet.from_recipe(recipe, initial_surface(recipe))
    w, x = surf.fields["tex:p:intensity"], surf.V[:, 0]
    assert np.all(w[x < -0.0625] == 1) and np.all(w[x > 0.0625] == 0)
    # a seam: vertex 0 has another UV in its first face; trimesh splits it, load_mesh welds it back
    uv_seam = np.vstack([uv, [[0.9, 0.9]]])
    tf = F.copy()
    f0 = int(np.flatnonzero((F == 0).any(axis=1))[0])
    tf[f0][F[f0] == 0] = len(uv)
    write_obj(tmp_path / "seam.obj", V, F, uv_seam, tf)
    V3, _, uv3 = load_mesh(tmp_path / "seam.obj", uv=True)
    assert len(V3) == len(V) and np.array_equal(np.sort(V3, axis=0), np.sort(V, axis=0))
    assert np.count_nonzero(np.isnan(uv3).any(axis=1)) == 1
    recipe = make_recipe([surface_tool(growth={"d1": 1.5, "d2": 1.5}, texture=tex)], tmp_path,
                         mesh={"file": "seam.obj", "edge": 0.25})
    with pytest.raises(ValueError, match=r"tools\.0\.surface\.texture\.projection: the mesh's UV map has seams \(1 "):
        ToolSet.from_recipe(recipe, initial_surface(recipe))


# ---- recipe errors ---------------------------------------------------------------------------


def write_recipe(tmp_path, tool_yaml: str) -> Path:
    p = tmp_path / "r.yaml"
    p.write_text("name: t\nmesh: {shape: rectangle, width: 2.0, height: 1.0, edge: 0.25}\n"
                 "time: {duration: 0.5, step: 0.25}\ntools:\n  - surface:\n      name: s\n" + tool_yaml)
    return p


@pytest.mark.parametrize("tool_yaml, where", [
    ("      region: {mask: {file: left.png, channel: q}}\n      growth: {d1: 1.2, d2: 1.2}\n",
     "7:48: tools.0.surface.region.mask.channel: got the string 'q' (expected 'r', 'g', 'b' or 'a')"),
    ("      region: {mask: {file: nope.png}}\n      growth: {d1: 1.2, d2: 1.2}\n",
     "7:29: tools.0.surface.region.mask.file: texture file not found"),
    ("      region: {all: true}\n      interpolate: {points: []}\n",
     "8:21: tools.0.surface.interpolate.points: got 0 items (expected at least 1)"),
    (("      region: {all: true}\n      texture: {file: left.png, channels: {d1: r, d2: g}}\n"
      "      interpolate: {points: [{at: {vertex: 0}, d1: 1.5, d2: 1.1}]}\n"),
     "9:7: tools.0.surface.interpolate: the texture and interpolate both paint d1, d2"),
    ("      region: {all: true}\n      interpolate: {points: [{at: {vertex: 0}, d1: 1.5}]}\n",
     "8:30: tools.0.surface.interpolate.points.0.d2: d1 and d2 are painted together"),
])
def test_cli_reports_painting_errors_with_line_and_column(tmp_path, capsys, tool_yaml, where):
    left_half_image(tmp_path / "left.png")
    p = write_recipe(tmp_path, tool_yaml)
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"{p}:{where}" in err, err
    assert "Traceback" not in err


def test_cli_reports_setup_errors_of_painted_points(tmp_path, capsys):
    p = write_recipe(tmp_path, "      region: {all: true}\n      interpolate: {points: [{at: {vertex: 0}, intensity: 1},"
                               " {at: {vertex: 0}, intensity: 0}]}\n      growth: {d1: 1.2, d2: 1.2}\n")
    words = "tools.0.surface.interpolate.points.1.at: lands on vertex 0, like points.0"
    assert main(["validate", str(p)]) == 2  # validate sets the scene up as run does (docs/recipes.md)
    err = capsys.readouterr().err
    assert err.startswith(f"{p}:") and words in err, err
    assert main(["run", str(p), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    assert words in capsys.readouterr().err


@pytest.mark.slow  # a shipped recipe grown whole through the CLI, 5.5 CPU-seconds
def test_painted_rim_recipe_lengthens_its_rim_not_its_radius(tmp_path):
    """recipes/painted_rim.yaml at a reduced size: strokes of circumferential growth painted at eight
    rim points (d1 = 1.35 along the rim, d2 = 1 across) and spread by interpolation lengthen the rim
    by up to 1.35 per unit time all around, not the radius, and the rim ruffles out of the plane."""
    from growcli.output import meshfile
    recipe = Path(__file__).resolve().parent.parent / "recipes" / "painted_rim.yaml"
    out = tmp_path / "out"
    assert main(["run", str(recipe), "-o", str(out), "--quiet", "--set", "mesh.edge=0.08", "--set", "time.duration=1.0",
                 "--set", "output.preview=false", "--set", "output.attributes=[]"]) == 0
    V, F, _ = meshfile.read_mesh(out / "painted_rim" / "painted_rim.ply")
    F = np.asarray(F, dtype=np.int64)
    E = np.sort(np.r_[F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1)
    edges, count = np.unique(E, axis=0, return_counts=True)
    rim = edges[count == 1]
    rim_growth = np.linalg.norm(V[rim[:, 0]] - V[rim[:, 1]], axis=1).sum() / (2 * np.pi)
    assert 1.2 < rim_growth < 1.35  # measured 1.305
    from scipy.spatial import cKDTree

    # the centre: the vertex furthest from the rim (remeshing renumbers vertices, so V[0] is anywhere)
    centre = V[np.argmax(cKDTree(V[np.unique(rim)]).query(V)[0])]  # nothing grows radially
    assert np.linalg.norm(V[np.unique(rim)] - centre, axis=1).mean() < 1.02  # measured 0.94
    assert np.ptp(V[:, 2]) > 0.2  # measured 0.74
