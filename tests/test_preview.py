"""Tests for growcli.output.preview: framing, shading, image files and the ``growcli render`` command."""

from __future__ import annotations

import json

import numpy as np
import OpenImageIO as oiio
import pytest

from growcli.output import state as gio

from growcli.output import meshfile
from growcli.output import preview
from growcli.cli import main
from growcli.primitives import disc, icosphere

SIZE = 128


@pytest.fixture(scope="module")
def sphere():
    return icosphere(1.0, subdivisions=3)


@pytest.fixture(scope="module")
def sphere_image(sphere):
    return preview.render(*sphere, size=SIZE)


def object_mask(img: np.ndarray) -> np.ndarray:
    """Pixels that differ from the flat background."""
    return np.abs(img[..., :3] - preview.BACKGROUND).max(axis=2) > 1e-4


def luminance(img: np.ndarray) -> np.ndarray:
    return img[..., :3] @ np.array([0.2126, 0.7152, 0.0722])


def bbox(mask: np.ndarray) -> tuple[int, int, int, int]:
    rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    return rows[0], rows[-1], cols[0], cols[-1]


def read_image(path):
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    spec = inp.spec()
    pixels = inp.read_image()
    inp.close()
    return spec, pixels


# --------------------------------------------------------------------------------------------------
# Framing and shading
# --------------------------------------------------------------------------------------------------


def test_sphere_is_in_frame_and_round(sphere_image):
    img = sphere_image
    assert img.shape == (SIZE, SIZE, 4) and img.dtype == np.float32
    assert np.all(img[..., 3] == 1.0)
    mask = object_mask(img)
    share = mask.mean()
    assert 0.1 < share < 0.8, share
    top, bottom, left, right = bbox(mask)
    margin = 0.02 * SIZE
    assert top > margin and left > margin and bottom < SIZE - 1 - margin and right < SIZE - 1 - margin
    h, w = bottom - top + 1, right - left + 1
    assert abs(h - w) <= 2, (h, w)  # round: as tall as wide ...
    ellipse_area = np.pi * h * w / 4
    assert abs(mask.sum() / ellipse_area - 1) < 0.05  # ... and filling the inscribed circle
    centre = np.argwhere(mask).mean(axis=0)
    assert np.all(np.abs(centre - (SIZE - 1) / 2) < 1.5)  # centred on the box centre
    for corner in (img[0, 0], img[0, -1], img[-1, 0], img[-1, -1]):
        np.testing.assert_array_equal(corner[:3], preview.BACKGROUND)


def test_lit_side_brighter_than_far_side(sphere_image):
    mask = object_mask(sphere_image)
    lum = luminance(sphere_image)
    rows, cols = np.indices(mask.shape)
    c = (SIZE - 1) / 2
    upper_left = mask & (rows < c) & (cols < c)
    lower_right = mask & (rows > c) & (cols > c)
    assert lum[upper_left].mean() > 1.5 * lum[lower_right].mean()
    assert lum[mask].std() > 0.05 * lum[mask].mean()  # smooth shading, not one flat colour


def test_flat_disc_at_an_angle_is_an_ellipse():
    V, F = disc(1.0, 0.1)
    img = preview.render(V, F, size=SIZE)
    mask = object_mask(img)
    assert 0.1 < mask.mean() < 0.8
    top, bottom, left, right = bbox(mask)
    assert top > 2 and left > 2 and bottom < SIZE - 3 and right < SIZE - 3
    # Seen from 30 degrees above its plane, a circle looks about half as tall as wide.
    ratio = (bottom - top + 1) / (right - left + 1)
    assert 0.4 < ratio < 0.65, ratio


def test_two_sided_colours():
    V, F = disc(1.0, 0.1)  # normals +z: the camera above sees the front side
    front = preview.render(V, F, size=64)
    back = preview.render(V, F[:, ::-1], size=64)  # flipped normals: it now sees the back side
    mf, mb = object_mask(front), object_mask(back)
    np.testing.assert_array_equal(mf, mb)  # same silhouette
    rf, bf = front[mf, 0].mean(), front[mf, 2].mean()
    rb, bb = back[mb, 0].mean(), back[mb, 2].mean()
    assert rf > 1.5 * bf  # clay outside
    assert bb > 1.2 * rb  # blue-grey inside


def test_attribute_colours_through_the_colour_map():
    V, F = disc(1.0, 0.1)
    # The camera's right is +x+y: the attribute grows from the left of the picture to the right.
    img = preview.render(V, F, size=SIZE, attribute=V[:, 0] + V[:, 1])
    mask = object_mask(img)
    cols = np.nonzero(mask.any(axis=0))[0]
    left = img[:, cols[0] : cols[0] + 6][mask[:, cols[0] : cols[0] + 6]].mean(axis=0)
    right = img[:, cols[-1] - 5 : cols[-1] + 1][mask[:, cols[-1] - 5 : cols[-1] + 1]].mean(axis=0)
    assert left[2] > left[1]  # viridis low end: purple (blue over green)
    assert right[1] > 2 * right[2] and right[0] > right[2]  # high end: yellow
    flat = preview.render(V, F, size=SIZE, attribute=np.full(len(V), 3.0))  # constant: mid colour
    assert not np.array_equal(flat, img) and object_mask(flat).sum() == mask.sum()


def test_render_is_deterministic_and_band_independent(sphere, monkeypatch):
    a = preview.render(*sphere, size=96)
    b = preview.render(sphere[0].copy(), sphere[1].copy(), size=96)
    assert a.tobytes() == b.tobytes()
    monkeypatch.setattr(preview, "_BAND_SAMPLES", 96 * 9 * 5)  # 5 rows per band
    c = preview.render(*sphere, size=96)
    assert a.tobytes() == c.tobytes()


def test_supersampling_averages_a_finer_grid(sphere):
    # 4x4 samples per pixel at 48 px are exactly the pixel centres of a 192 px picture.
    fine = preview.render(*sphere, size=192, supersample=1)
    coarse = preview.render(*sphere, size=48, supersample=4)
    np.testing.assert_allclose(coarse, fine.reshape(48, 4, 48, 4, 4).mean(axis=(1, 3)), atol=1e-6)
    # So silhouette pixels blend object and background, where one sample per pixel cannot.
    hard = preview.render(*sphere, size=48, supersample=1)
    bg_dist = lambda img: np.abs(img[..., :3] - preview.BACKGROUND).max(axis=2)  # noqa: E731
    assert ((bg_dist(coarse) > 1e-4) & (bg_dist(coarse) < 0.02)).sum() > ((bg_dist(hard) > 1e-4) & (bg_dist(hard) < 0.02)).sum()


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(V=np.full((3, 3), np.nan), F=np.array([[0, 1, 2]])), "NaN"),
        (dict(V=np.eye(3), F=np.zeros((0, 3), dtype=int)), "non-empty"),
        (dict(V=np.eye(3), F=np.array([[0, 1, 3]])), "outside"),
        (dict(V=np.eye(3), F=np.array([[0, 1, 2]]), size=8), "size"),
        (dict(V=np.eye(3), F=np.array([[0, 1, 2]]), supersample=5), "supersample"),
        (dict(V=np.eye(3), F=np.array([[0, 1, 2]]), attribute=np.zeros(2)), "attribute"),
    ],
)
def test_render_rejects_bad_input(kwargs, message):
    V, F = kwargs.pop("V"), kwargs.pop("F")
    with pytest.raises(ValueError, match=message):
        preview.render(V, F, **kwargs)


# --------------------------------------------------------------------------------------------------
# Image files
# --------------------------------------------------------------------------------------------------


def test_png_round_trip(tmp_path, sphere_image):
    path = tmp_path / "s.png"
    preview.write_image(path, sphere_image)
    spec, pixels = read_image(path)
    assert (spec.width, spec.height, spec.nchannels) == (SIZE, SIZE, 4)
    assert spec.format == oiio.TypeDesc("uint8")
    expected = preview.linear_to_srgb(sphere_image[..., :3])
    assert np.abs(pixels[..., :3] - expected).max() <= 0.5 / 255 + 1e-6
    assert np.all(pixels[..., 3] == 1.0)


def test_exr_round_trip(tmp_path, sphere_image):
    path = tmp_path / "s.exr"
    preview.write_image(path, sphere_image)
    spec, pixels = read_image(path)
    assert (spec.width, spec.height, spec.nchannels) == (SIZE, SIZE, 4)
    assert spec.format == oiio.TypeDesc("half")
    np.testing.assert_allclose(pixels, sphere_image, rtol=1e-3, atol=1e-4)  # linear, half precision


@pytest.mark.parametrize("suffix", ["png", "exr"])
def test_image_bytes_are_reproducible(tmp_path, sphere_image, suffix):
    a, b = tmp_path / f"a.{suffix}", tmp_path / f"b.{suffix}"
    preview.write_image(a, sphere_image)
    preview.write_image(b, sphere_image.copy())
    assert a.read_bytes() == b.read_bytes()
    # nor would they differ a second later: no time stamp (OpenImageIO reads PNG tIME and EXR capDate
    # as DateTime)
    assert read_image(a)[0].getattribute("DateTime") is None
    assert b"tIME" not in a.read_bytes() and b"capDate" not in a.read_bytes()


def test_write_image_is_atomic(tmp_path, monkeypatch, sphere_image):
    path = tmp_path / "s.png"
    path.write_bytes(b"old picture")
    monkeypatch.setattr(gio.os, "replace", lambda *a: (_ for _ in ()).throw(OSError("disk gone")))
    with pytest.raises(OSError, match="disk gone"):
        preview.write_image(path, sphere_image)
    assert path.read_bytes() == b"old picture"
    assert [p.name for p in tmp_path.iterdir()] == ["s.png"]
    with pytest.raises(ValueError, match="format"):
        preview.write_image(tmp_path / "s.jpg", sphere_image)
    with pytest.raises(ValueError, match="shape"):
        preview.write_image(tmp_path / "t.png", sphere_image[..., 0])


# --------------------------------------------------------------------------------------------------
# growcli render
# --------------------------------------------------------------------------------------------------


@pytest.fixture()
def run_dir(tmp_path):
    """A small finished run folder: two frames and a final mesh, with a manifest."""
    run = tmp_path / "runs" / "blob"
    m = gio.Manifest(run / "manifest.json", name="blob", recipe_path=tmp_path / "blob.yaml",
                     recipe_sha256="0" * 64, seed=1, parameters={}, versions=gio.versions(),
                     command=["growcli", "run", "blob.yaml"])  # fmt: skip
    V, F = icosphere(1.0, subdivisions=1)
    for i in (1, 2):
        path = meshfile.frame_path(run, "blob", i)
        meshfile.write_mesh(path, V * i, F, {"growth": V[:, 2]})
        m.add_frame(index=i, time=float(i), path=path, vertices=len(V), faces=len(F), energy=0.0,
                    iterations=1, stop="ftol", seconds=0.0)  # fmt: skip
    meshfile.write_mesh(run / "blob.ply", V * 3, F, {"growth": V[:, 2]})
    m.finish(run / "blob.ply")
    return run


def test_render_mesh_file_next_to_it(tmp_path, capsys):
    V, F = icosphere(1.0, subdivisions=1)
    meshfile.write_mesh(tmp_path / "ball.glb", V, F)
    assert main(["render", str(tmp_path / "ball.glb"), "--size", "32"]) == 0
    spec, _ = read_image(tmp_path / "ball.png")
    assert (spec.width, spec.height) == (32, 32)
    assert capsys.readouterr().out.split() == [str(tmp_path / "ball.png")]


def test_render_run_folder_final_and_frames(run_dir, tmp_path):
    assert main(["render", str(run_dir), "--size", "32"]) == 0
    assert (run_dir / "blob.png").is_file() and not (run_dir / "frames" / "blob.0001.png").exists()
    out = tmp_path / "pics"
    assert main(["render", str(run_dir), "--frames", "--size", "32", "--format", "exr", "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["blob.0001.exr", "blob.0002.exr", "blob.exr"]
    assert read_image(out / "blob.exr")[0].format == oiio.TypeDesc("half")


def test_render_failed_run_shows_last_frame(run_dir, capsys):
    data = json.loads((run_dir / "manifest.json").read_text())
    data.update(status="failed", reason="diverged", final=None)
    (run_dir / "manifest.json").write_text(json.dumps(data))
    assert main(["render", str(run_dir), "-o", str(run_dir / "last.png"), "--size", "32"]) == 0
    assert "last frame" in capsys.readouterr().err
    expected = preview.render(*meshfile.read_mesh(run_dir / "frames" / "blob.0002.ply")[:2], size=32)
    _, pixels = read_image(run_dir / "last.png")
    assert np.abs(pixels[..., :3] - preview.linear_to_srgb(expected[..., :3])).max() <= 0.5 / 255 + 1e-6


def test_render_attribute_option(run_dir, tmp_path):
    plain, coloured = tmp_path / "plain.png", tmp_path / "col.png"
    mesh = str(run_dir / "blob.ply")
    assert main(["render", mesh, "-o", str(plain), "--size", "32"]) == 0
    assert main(["render", mesh, "-o", str(coloured), "--size", "32", "--attribute", "growth"]) == 0
    assert plain.read_bytes() != coloured.read_bytes()


@pytest.mark.parametrize(
    "argv, message",
    [
        (lambda t, r: [str(t / "missing.ply")], "no such file"),
        (lambda t, r: [str(t / "junk.ply")], "cannot read mesh"),
        (lambda t, r: [str(t)], "no manifest.json"),
        (lambda t, r: [str(r), "--size", "4"], "--size"),
        (lambda t, r: [str(r), "-o", str(t / "x.png"), "--format", "exr"], "--format"),
        (lambda t, r: [str(r), "--frames", "-o", str(t / "x.png")], "names one picture"),
        (lambda t, r: [str(r / "blob.ply"), "--attribute", "nope"], "no attribute 'nope'"),
        (lambda t, r: [str(r / "manifest.json")], "cannot read mesh"),
    ],
)
def test_render_bad_input_exit_2_without_traceback(run_dir, tmp_path, capsys, argv, message):
    (tmp_path / "junk.ply").write_bytes(b"ply\nthis is not really a mesh\n")
    assert main(["render", *argv(tmp_path, run_dir)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err


def test_render_invalid_manifest_exit_2(run_dir, capsys):
    (run_dir / "manifest.json").write_text('{"status": "done"}')
    assert main(["render", str(run_dir)]) == 2
    assert "invalid manifest" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------------
# Views (`--views`)
# --------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def brick():
    """A box 3 long (x), 1 deep (y), 2 tall (z), with a bump on its +x end's top (which side is which)."""
    import trimesh

    box = trimesh.creation.box(extents=[3.0, 1.0, 2.0]).subdivide().subdivide()
    return np.asarray(box.vertices, dtype=np.float64), np.asarray(box.faces, dtype=np.int64)


def extent(img) -> tuple[int, int]:
    top, bottom, left, right = bbox(object_mask(img))
    return bottom - top + 1, right - left + 1  # (height, width)


@pytest.mark.parametrize("view, ratio", [("front", 3 / 2), ("side", 1 / 2), ("top", 3 / 1)])
def test_each_view_looks_from_its_side(brick, view, ratio):
    """Width over height of the box's silhouette: front (from -y) 3 by 2, side (from +x) 1 by 2,
    top (from +z, +y up on screen) 3 by 1; perspective makes the near face a little larger."""
    h, w = extent(preview.render(*brick, size=SIZE, view=preview.VIEWS[view]))
    assert w / h == pytest.approx(ratio, rel=0.12), (view, h, w)


def test_the_top_view_has_plus_y_up_and_the_front_view_plus_x_right():
    # a single triangle at +x +y, seen from the top: upper right of the picture
    V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.9, 0.9, 0.05]])
    F = np.array([[0, 1, 2], [1, 2, 3]])
    mask = object_mask(preview.render(V, F, size=SIZE, view=preview.VIEWS["top"]))
    rows, cols = np.nonzero(mask)
    corner = np.argmax(cols - rows)  # the pixel furthest right and up
    assert cols[corner] > SIZE / 2 and rows[corner] < SIZE / 2
    mask = object_mask(preview.render(V, F, size=SIZE, view=preview.VIEWS["front"]))
    rows, cols = np.nonzero(mask)
    assert cols.max() - cols.min() > 0.5 * SIZE  # the triangle spans x: wide from the front


def test_parse_views_rows_and_errors():
    rows = preview.parse_views("top,front,turntable:4")
    assert [v[0] for v in rows[0]] == ["top", "front"] and [v[1] for v in rows[1]] == [-90, 0, 90, 180]
    assert len(preview.parse_views("turntable")[0]) == preview.TURNTABLE_STEPS
    for spec, message in [("fron", "did you mean 'front'"), ("top,top", "twice"), ("turntable:1", "2 to"),
                          ("turntable:x", "whole number"), ("side,turntable,turntable", "one turntable")]:
        with pytest.raises(ValueError, match=message):
            preview.parse_views(spec)


def test_render_views_writes_one_labelled_sheet(tmp_path, brick, capsys):
    meshfile.write_mesh(tmp_path / "brick.ply", *brick)
    argv = ["render", str(tmp_path / "brick.ply"), "--size", "48", "--views", "front,side,top,three_quarter,turntable:6"]
    assert main(argv) == 0
    sheet = tmp_path / "brick.views.png"
    assert capsys.readouterr().out.split() == [str(sheet)]
    spec, px = read_image(sheet)
    assert (spec.width, spec.height) == (6 * (48 + 8), 2 * (48 + 28 + 8))  # named views, then the turntable row
    tiles = [px[4 + r * 84:4 + r * 84 + 48, 4 + c * 56:4 + c * 56 + 48] for r, c in [(0, 0), (0, 1), (0, 2), (1, 1)]]
    for a in range(len(tiles)):
        for b in range(a):
            assert np.abs(tiles[a] - tiles[b]).mean() > 0.01, (a, b)  # different sides (pixels in [0, 1])
    assert main(["render", str(tmp_path / "brick.ply"), "--size", "48", "--views", "top"]) == 0
    assert read_image(tmp_path / "brick.top.png")[0].width == 48  # one view: a plain picture
    assert main(argv + ["--format", "exr"]) == 2
    assert "PNG sheet" in capsys.readouterr().err
