"""Hot-surface textures: reading, bilinear sampling, projections, channel mapping (growcli.paint.textures)."""

import json
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from growcli import growth
from growcli import recipe as rc
from growcli.paint import textures as T
from growcli.cli import main
from growcli.primitives import icosphere, rectangle
from growcli.surface import Surface
from growcli.tools.toolset import ToolSet


def write_image(path: Path, pixels: np.ndarray, fmt=oiio.FLOAT) -> Path:
    a = np.ascontiguousarray(pixels, dtype=np.float32)
    if a.ndim == 2:
        a = a[:, :, None]
    out = oiio.ImageOutput.create(str(path))
    assert out is not None, oiio.geterror()
    assert out.open(str(path), oiio.ImageSpec(a.shape[1], a.shape[0], a.shape[2], fmt))
    assert out.write_image(a)
    out.close()
    return path


def ramp(W=4, H=3):
    """``(H, W)`` texel value ``column + 10 · row`` (row 0 at the top)."""
    j, i = np.mgrid[0:H, 0:W]
    return (i + 10.0 * j).astype(np.float32)


def texture(path, **kw) -> rc.Texture:
    data = {"file": str(path), "channels": {"intensity": "r"}}
    data.update(kw)
    return rc.Texture.model_validate(data)


# ---- reading and sampling ---------------------------------------------------------------------


def test_read_image_once_as_float32(tmp_path):
    img = ramp() / 100.0
    p = write_image(tmp_path / "ramp.exr", img)
    a = T.read_image(p)
    assert a.dtype == np.float32 and a.shape == (3, 4, 1)
    assert np.array_equal(a[:, :, 0], img)
    assert T.read_image(tmp_path / "." / "ramp.exr") is a  # cached by resolved path
    q = write_image(tmp_path / "ramp.png", np.stack([np.full((2, 2), 1.0), np.full((2, 2), 51 / 255)], -1),
                    oiio.UINT8)
    assert np.allclose(T.read_image(q)[0, 0], [1.0, 0.2])  # 8-bit channels read as 0..1
    with pytest.raises(ValueError, match="cannot read texture"):
        T.read_image(tmp_path / "nope.png")


def test_bilinear_samples_are_exact():
    img = ramp()  # W = 4, H = 3
    W, H = 4, 3
    # texel centres give the texels
    i, j = np.meshgrid(np.arange(W), np.arange(H))
    s, t = ((i + 0.5) / W).ravel(), (1 - (j + 0.5) / H).ravel()
    assert np.array_equal(T.sample(img, s, t, "clamp"), img.ravel())
    # the ramp is linear in the texel coordinates: bilinear reproduces it exactly inside the image
    x = np.array([0.0, 0.5, 1.25, 2.9, 3.0])
    y = np.array([0.0, 1.5, 0.3, 2.0, 1.75])
    got = T.sample(img, (x + 0.5) / W, 1 - (y + 0.5) / H, "repeat")
    assert np.allclose(got, x + 10 * y, atol=1e-12)
    # one channel of a multi-channel image
    rgb = np.stack([img, 2 * img, -img], axis=-1)
    assert np.allclose(T.sample(rgb, [(1.25 + 0.5) / W], [1 - 0.8 / H]), [[1.25 + 3, 2 * 4.25, -4.25]])


def test_wrap_repeat_and_clamp():
    img = ramp()
    W, H = 4, 3
    left, mid_t = np.array([0.0]), np.array([1 - 1.5 / H])  # s = 0: halfway between the last and first column
    assert T.sample(img, left, mid_t, "repeat")[0] == pytest.approx(0.5 * (0 + 3) + 10)
    assert T.sample(img, left, mid_t, "clamp")[0] == pytest.approx(0 + 10)
    # repeat tiles: s and s + 1 give the same value; clamp extends the edge
    s = np.array([0.3, 0.8])
    assert np.allclose(T.sample(img, s + 1, mid_t.repeat(2), "repeat"), T.sample(img, s, mid_t.repeat(2), "repeat"))
    assert np.allclose(T.sample(img, [5.0, -3.0], [0.5, 0.5], "clamp"), [3 + 10, 0 + 10])
    # t beyond the top (row 0) and the bottom (row H - 1)
    assert np.allclose(T.sample(img, [0.5 / W] * 2, [2.0, -1.0], "clamp"), [0, 20])
    with pytest.raises(ValueError, match="wrap"):
        T.sample(img, s, s, "mirror")


# ---- projections ------------------------------------------------------------------------------


def texel_of(s, t, W, H):
    """(column, row from the top) of the texel containing ``(s, t)`` in [0, 1)."""
    return np.floor(np.mod(s, 1) * W).astype(int), np.floor(np.mod(1 - np.asarray(t), 1) * H).astype(int)


def test_planar_projection():
    P = np.array([[0.25, 0.75, 5.0], [-0.5, 0.1, 0.0]])
    s, t = T.project(P, "planar")
    assert np.allclose(s, [0.25, -0.5]) and np.allclose(t, [0.75, 0.1])
    s, t = T.project(P, "planar", size=(2.0, 4.0), offset=(-1.0, -2.0))
    assert np.allclose(s, [0.625, 0.25]) and np.allclose(t, [0.6875, 0.525])
    # along x: u = +y (the reference tangent of +x), v = x × y = +z
    s, t = T.project(np.array([[9.0, 0.2, 0.3]]), "planar", axis=(2.0, 0, 0))
    assert np.allclose([s[0], t[0]], [0.2, 0.3])
    # centre shifts the origin
    s, t = T.project(np.array([[1.0, 1.0, 0.0]]), "planar", center=(0.5, 0.25, 0.0))
    assert np.allclose([s[0], t[0]], [0.5, 0.75])


def test_cylindrical_projection():
    P = np.array([[1, 0, 0.1], [0, 2, 0.5], [-1, 0, 0.9], [0, -3, 1.5], [np.cos(1.0), np.sin(1.0), 0]])
    s, t = T.project(P, "cylindrical", size=(1.0, 2.0), offset=(0.0, -0.5))
    assert np.allclose(s, [0, 0.25, 0.5, 0.75, 1.0 / (2 * np.pi)])
    assert np.allclose(t, (P[:, 2] + 0.5) / 2.0)


def test_spherical_projection():
    P = np.array([[0, 0, 2.0], [0, 0, -1.0], [1, 0, 0], [0, 1, 0], [-1, 0, 1], [0.5, -0.5, -np.sqrt(0.5)]])
    s, t = T.project(P, "spherical")
    assert np.allclose(t, [1, 0, 0.5, 0.5, 0.75, 0.25])
    assert np.allclose(s[2:], [0, 0.25, 0.5, 0.875])
    # about +x, centred elsewhere: the +x pole is t = 1
    s, t = T.project(np.array([[3.0, 1.0, 1.0]]), "spherical", axis=(1, 0, 0), center=(1.0, 1.0, 1.0))
    assert t[0] == pytest.approx(1.0)


def test_each_projection_finds_the_expected_texel(tmp_path):
    W, H = 8, 4
    img = np.arange(W * H, dtype=np.float32).reshape(H, W) / (W * H)  # a unique value per texel
    p = write_image(tmp_path / "ids.exr", img)
    cases = {
        # point -> (column, row) by the formulas of docs/recipes.md
        "planar": ({"size": [8.0, 4.0]}, np.array([[2.5, 0.5, 0.0], [7.5, 3.5, 9.0]]), [(2, 3), (7, 0)]),
        "cylindrical": ({"size": [1.0, 4.0]}, np.array([[0.0, 1.0, 1.5], [1.0, -0.01, 3.5]]), [(2, 2), (7, 0)]),
        "spherical": ({}, np.array([[1.0, 0.01, 0.1], [0.0, -1.0, -3.0]]), [(0, 1), (6, 3)]),
    }
    for projection, (kw, P, want) in cases.items():
        tex = texture(p, projection=projection, wrap="clamp", **kw)
        s, t = T.project(P, projection, tex.axis, tex.center, tex.size, tex.offset)
        col, row = texel_of(s, t, W, H)
        assert list(zip(col, row)) == want, projection
        # a point at a texel centre samples exactly that texel
        centre = np.array([[(c + 0.5) / W, 1 - (r + 0.5) / H] for c, r in want])
        assert np.allclose(T.sample(T.read_image(p), centre[:, 0], centre[:, 1], "clamp")[:, 0],
                           [img[r, c] for c, r in want])


def test_channel_mapping_ranges_and_grey_images(tmp_path):
    rgba = np.zeros((1, 1, 4))
    rgba[0, 0] = [0.0, 0.5, 1.0, 0.25]
    p = write_image(tmp_path / "c.exr", rgba)
    tex = rc.Texture.model_validate({"file": str(p), "channels": {
        "d1": {"channel": "g", "range": [1.0, 2.0]}, "d2": "b", "angle": {"channel": "a", "range": [0, 90]},
        "intensity": "r"}})
    out = T.vertex_values(tex, np.zeros((2, 3)))
    assert set(out) == {"d1", "d2", "angle", "intensity"}
    assert np.allclose(out["d1"], 1.5) and np.allclose(out["d2"], 2.0)  # d2: default range [1, 2]
    assert np.allclose(out["angle"], 22.5) and np.allclose(out["intensity"], 0.0)
    grey = write_image(tmp_path / "g.exr", np.full((1, 1), 0.5))
    assert np.allclose(T.vertex_values(texture(grey, channels={"d1": "b"}), np.zeros((1, 3)))["d1"], 1.5)
    with pytest.raises(ValueError, match="channel 'a' is not in the image"):
        T.vertex_values(texture(grey, channels={"intensity": "a"}), np.zeros((1, 3)))


# ---- the surface tool -------------------------------------------------------------------------


def left_half_image(path: Path) -> Path:
    img = np.zeros((2, 16, 3))
    img[:, :8, 0] = 1.0  # red on the left half only
    return write_image(path, img, oiio.UINT8)


def tool(tex: dict, **kw) -> dict:
    body = {"name": "paint", "region": {"all": True}, "growth": {"d1": 1.5, "d2": 1.5}, "texture": tex}
    body.update(kw)
    return {"surface": body}


def make_recipe(tools_, tmp_path, mesh=None):
    data = {"name": "t", "mesh": mesh or {"shape": "rectangle", "width": 2.0, "height": 1.0, "edge": 0.1},
            "time": {"duration": 1.0, "step": 0.25}, "tools": tools_}
    return rc.Recipe.model_validate(data, context={"base_dir": str(tmp_path)})


def sheet():
    return Surface.from_mesh(*rectangle(2.0, 1.0, 0.1))


def test_texture_grows_only_the_left_half(tmp_path):
    left_half_image(tmp_path / "left.png")
    tex = {"file": "left.png", "size": [2.0, 1.0], "offset": [-1.0, -0.5], "wrap": "clamp",
           "channels": {"intensity": "r"}}
    recipe = make_recipe([tool(tex)], tmp_path)
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    w = surf.fields["tex:paint:intensity"]
    x = surf.V[:, 0]
    # texel centres at x = ±0.0625 around the edge at 0: full on the left, none on the right
    assert np.all(w[x < -0.0625] == 1.0) and np.all(w[x > 0.0625] == 0.0)
    logM = ts.log_metric(surf, 0.0, 0.25)
    E = surf.topo.E
    rest, _ = growth.grow(surf.V, surf.F, E, surf.rest_len, surf.rest_H, logM, 0.25)
    g = rest / surf.rest_len
    xe = x[E]
    left, right = xe.max(axis=1) < -0.0625, xe.min(axis=1) > 0.0625
    assert np.allclose(g[left], 1.5 ** 0.25) and np.allclose(g[right], 1.0, rtol=0, atol=1e-12)
    assert np.all(logM[x > 0.0625] == 0)
    assert left.sum() > 100 and right.sum() > 100


def test_painted_d1_d2_replace_growth_and_growth_may_be_omitted(tmp_path):
    img = np.zeros((1, 2, 3))
    img[0, 0] = [1.0, 0.0, 0.0]  # left texel: d1 = 2, d2 = 1; right texel: d1 = d2 = 1
    write_image(tmp_path / "aniso.exr", img)
    tex = {"file": "aniso.exr", "size": [2.0, 1.0], "offset": [-1.0, -0.5], "wrap": "clamp",
           "channels": {"d1": {"channel": "r", "range": [1.0, 2.0]}, "d2": "g"}}
    body = tool(tex)
    del body["surface"]["growth"]
    ts, surf = ToolSet.from_recipe(make_recipe([body], tmp_path), sheet())
    L = ts.log_metric(surf, 0.0, 1.0)
    x = surf.V[:, 0]
    far_left, far_right = x < -0.5, x > 0.5
    ex = np.array([1.0, 0.0, 0.0])  # the painted frame of a flat sheet: +x
    ey = np.array([0.0, 1.0, 0.0])
    along = np.exp(0.5 * np.einsum("i,nij,j->n", ex, L, ex))
    across = np.exp(0.5 * np.einsum("i,nij,j->n", ey, L, ey))
    assert np.allclose(along[far_left], 2.0) and np.allclose(across[far_left], 1.0)
    assert np.allclose(along[far_right], 1.0) and np.allclose(across[far_right], 1.0)
    with pytest.raises(Exception, match="missing required key 'growth'"):
        t2 = tool({**tex, "channels": {"d1": "r"}})
        del t2["surface"]["growth"]
        make_recipe([t2], tmp_path)


def test_texture_fields_survive_remeshing_like_the_mask(tmp_path):
    from growcli.remeshing.remesh import remesh

    left_half_image(tmp_path / "left.png")
    tex = {"file": "left.png", "size": [2.0, 1.0], "offset": [-1.0, -0.5], "wrap": "clamp",
           "channels": {"intensity": "r"}}
    ts, surf = ToolSet.from_recipe(make_recipe([tool(tex)], tmp_path), sheet())
    out = remesh(surf.V, surf.F, surf.rest_len, surf.rest_H, 0.07, fields=surf.fields)
    f = out.fields["tex:paint:intensity"]
    assert len(f) == len(out.V) > len(surf.V)
    assert np.all(f[out.V[:, 0] < -0.2] == 1.0) and np.all(f[out.V[:, 0] > 0.2] == 0.0)


def test_uv_projection_without_uvs_is_refused_at_setup(tmp_path):
    left_half_image(tmp_path / "left.png")
    recipe = make_recipe([tool({"file": "left.png", "projection": "uv", "channels": {"intensity": "r"}})], tmp_path)
    with pytest.raises(ValueError, match=r"tools\.0\.surface\.texture\.projection: the mesh has no UV"):
        ToolSet.from_recipe(recipe, sheet())


def write_recipe(tmp_path, texture_yaml: str) -> Path:
    p = tmp_path / "r.yaml"
    p.write_text("name: t\nmesh: {shape: icosphere, radius: 1.0, edge: 0.4}\ntime: {duration: 0.5, step: 0.25}\n"
                 "tools:\n  - surface:\n      name: s\n      region: {all: true}\n      growth: {d1: 1.2, d2: 1.2}\n"
                 f"      texture: {texture_yaml}\n")
    return p


def test_cli_reports_bad_textures_with_line_and_column(tmp_path, capsys):
    p = write_recipe(tmp_path, "{file: nope.png, channels: {intensity: r}}")
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"{p}:9:23: tools.0.surface.texture.file: texture file not found: {tmp_path.resolve() / 'nope.png'}" in err
    left_half_image(tmp_path / "left.png")
    p = write_recipe(tmp_path, "{file: left.png, projection: uv, channels: {intensity: r}}")
    assert main(["validate", str(p)]) == 2  # validate sets the scene up as run does: the mesh has no UVs
    err = capsys.readouterr().err
    assert f"{p}:9:" in err and "tools.0.surface.texture.projection: the mesh has no UV" in err, err
    assert main(["run", str(p), "-o", str(tmp_path / "out")]) == 2
    assert "tools.0.surface.texture.projection: the mesh has no UV" in capsys.readouterr().err


def test_texture_recipe_is_deterministic_and_round_trips(tmp_path):
    left_half_image(tmp_path / "left.png")
    tex = {"file": "left.png", "projection": "spherical", "channels": {"intensity": "r", "angle": "g"}}
    recipe = make_recipe([tool(tex)], tmp_path, mesh={"shape": "icosphere", "edge": 0.3})
    res = recipe.resolved()
    assert res["tools"][0]["surface"]["texture"]["file"] == str((tmp_path / "left.png").resolve())
    assert rc.Recipe.model_validate(json.loads(json.dumps(res))).resolved() == res
    runs = []
    for _ in range(2):
        ts, surf = ToolSet.from_recipe(recipe, Surface.from_mesh(*icosphere(1.0, 0.3)))
        runs.append(ts.log_metric(surf, 0.0, 0.25))
    assert np.array_equal(runs[0], runs[1])
    assert 0 < np.count_nonzero(np.abs(runs[0]).sum(axis=(1, 2))) < len(runs[0])  # the left half of the image


@pytest.mark.slow  # writes a 20-megapixel image and runs a child, 2.1 CPU-seconds
def test_an_image_over_the_pixel_limit_is_refused_from_its_header(tmp_path, capsys):
    from measured import run_cli

    from growcli.paint.textures import MAX_TEXTURE_PIXELS

    w, h = 5000, 4000  # 20 M pixels, a 20 kB PNG
    assert w * h > MAX_TEXTURE_PIXELS
    oiio.ImageBuf(oiio.ImageSpec(w, h, 1, oiio.UINT8)).write(str(tmp_path / "bomb.png"))
    r = tmp_path / "r.yaml"
    r.write_text("name: x\nmesh: {shape: disc, radius: 1.0, edge: 0.2}\ntime: {duration: 1.0, step: 0.1}\n"
                 "tools:\n  - surface: {name: s, region: {all: true},\n"
                 "      texture: {file: bomb.png, projection: planar, channels: {d1: r}}}\n")
    done, rss = run_cli("run", str(r), "-o", str(tmp_path / "o"))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"{r}:6:23: tools.0.surface.texture.file: " in done.stderr and "5000 x 4000 pixels" in done.stderr
    assert 0 < rss < 400 * 1024  # KiB: nothing decoded (20 M pixels as float32 would be 80 MB more)
    assert not (tmp_path / "o").exists()
