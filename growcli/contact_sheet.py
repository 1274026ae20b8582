"""The contact sheet of a batch: every variant's preview in a labelled grid (docs/batch.md).

Labels are drawn with OpenImageIO's ``render_text`` when a monospace font file is found, else with a
built-in 3x5 digit font, so a machine without fonts still gets readable indices and seeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .io import FINISHED


@dataclass(frozen=True)
class Tile:
    """One variant on the sheet: grid position ``index``, its label (``v0017``) and seed, its run
    folder and that folder's manifest (None if it has none)."""

    index: int
    label: str
    seed: int
    folder: Path
    manifest: dict[str, Any] | None


# 3x5 digits for labels when no font is available (1 = ink).
_DIGITS = {
    "0": "111101101101111", "1": "010110010010111", "2": "111001111100111", "3": "111001111001111",
    "4": "101101111001001", "5": "111100111001111", "6": "111100111101111", "7": "111001001001001",
    "8": "111101111101111", "9": "111101111001111", " ": "000000000000000", "-": "000000111000000",
}


def _draw_digits(img, text: str, x: int, y: int, scale: int = 2) -> None:
    """Draw ``text`` (digits, space, '-') into an (h, w, 3) uint8 array with the 3x5 font."""
    for i, ch in enumerate(text):
        bits = _DIGITS.get(ch, _DIGITS[" "])
        for r in range(5):
            for c in range(3):
                if bits[r * 3 + c] == "1":
                    y0, x0 = y + r * scale, x + (i * 4 + c) * scale
                    img[y0:y0 + scale, x0:x0 + scale] = 255


def tile_picture(tile: Tile, size: int):
    """The variant's preview as (size, size, 3) sRGB uint8, or None if it has none."""
    import numpy as np
    import OpenImageIO as oiio

    folder, m = tile.folder, tile.manifest
    if not m or m.get("status") not in FINISHED:
        return None
    pv = (m.get("extra") or {}).get("preview")
    if pv and (folder / pv).is_file():
        src = oiio.ImageBuf(str(folder / pv))
        if src.has_error:
            return None
        small = oiio.ImageBufAlgo.resize(src, roi=oiio.ROI(0, size, 0, size, 0, 1, 0, src.nchannels))
        px = small.get_pixels(oiio.UINT8)
        if px.shape[2] == 4:  # over a black background
            a = px[..., 3:4].astype(np.float32) / 255.0
            px = np.rint(px[..., :3] * a).astype(np.uint8)
        return np.ascontiguousarray(px[..., :3])
    from . import io
    from .preview import blade_faces, linear_to_srgb, render

    final = m.get("final")
    if not final or not (folder / final).is_file():
        return None
    V, F, attributes = io.read_mesh(folder / final)
    rgba = render(V, F, size=size, sheets=blade_faces(attributes, F))
    return np.rint(linear_to_srgb(np.clip(rgba[..., :3], 0, 1)) * 255).astype(np.uint8)


def write_contact_sheet(tiles: list[Tile], path: Path, tile: int = 128, use_font: bool = True) -> Path:
    """Every tile's preview in a grid, labelled ``v0017`` and its seed (missing or failed
    variants are dark tiles). Text with OpenImageIO's render_text when its font is found, else
    with a built-in digit font."""
    import numpy as np
    import OpenImageIO as oiio

    from . import io

    n = len(tiles)
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    label_h = 28
    pad = 4
    cw, ch = tile + 2 * pad, tile + label_h + 2 * pad
    sheet = np.full((rows * ch, cols * cw, 3), 24, dtype=np.uint8)
    for v in tiles:
        r, c = divmod(v.index, cols)
        y, x = r * ch + pad, c * cw + pad
        pic = tile_picture(v, tile)
        if pic is None:
            sheet[y:y + tile, x:x + tile] = 60
        else:
            sheet[y:y + tile, x:x + tile] = pic
    font = find_font() if use_font else None
    if not _font_works(font):
        font = None
        for v in tiles:
            _label_digits(sheet, v, cols, cw, ch, pad, tile)
    buf = oiio.ImageBuf(oiio.ImageSpec(sheet.shape[1], sheet.shape[0], 3, oiio.UINT8))
    buf.set_pixels(oiio.ROI(0, sheet.shape[1], 0, sheet.shape[0], 0, 1, 0, 3), sheet)
    if font:
        for v in tiles:
            r, c = divmod(v.index, cols)
            x, y = c * cw + pad, r * ch + pad + tile
            oiio.ImageBufAlgo.render_text(buf, x + 1, y + 12, v.label, 12, font, [1, 1, 1])
            oiio.ImageBufAlgo.render_text(buf, x + 1, y + 25, f"s {v.seed}", 9, font, [0.75, 0.75, 0.75])
    buf.specmod().attribute("oiio:ColorSpace", "sRGB")

    def write(tmp: Path) -> None:
        if not buf.write(str(tmp), oiio.UINT8):
            raise OSError(f"{path}: OpenImageIO failed to write: {buf.geterror()}")

    io.atomic_write(path, write)
    return path


FONT_DIRS = ("/usr/share/fonts", "/usr/local/share/fonts", "~/.fonts", "~/.local/share/fonts",
             "/System/Library/Fonts", "/Library/Fonts", "C:/Windows/Fonts")


def find_font() -> str | None:
    """A monospace TrueType font for labels, or None: OpenImageIO is given a file path, since
    finding fonts by name depends on how it was built."""
    for d in FONT_DIRS:
        root = Path(d).expanduser()
        if root.is_dir():
            for name in ("DejaVuSansMono.ttf", "LiberationMono-Regular.ttf", "Menlo.ttc", "consola.ttf"):
                hits = sorted(root.rglob(name))
                if hits:
                    return str(hits[0])
    return None


def _font_works(font: str | None) -> bool:
    """Whether OpenImageIO renders text with ``font``."""
    import OpenImageIO as oiio

    if font is None:
        return False
    scratch = oiio.ImageBuf(oiio.ImageSpec(16, 16, 3, oiio.UINT8))
    ok = oiio.ImageBufAlgo.render_text(scratch, 1, 12, "0", 12, font, [1, 1, 1])
    scratch.geterror()  # clear the message of a failed attempt
    oiio.geterror()
    return bool(ok) and bool(scratch.get_pixels(oiio.UINT8).any())


def _label_digits(sheet, v: Tile, cols, cw, ch, pad, tile) -> None:
    r, c = divmod(v.index, cols)
    x, y = c * cw + pad, r * ch + pad + tile
    _draw_digits(sheet, str(v.index), x + 1, y + 3, 2)
    _draw_digits(sheet, str(v.seed)[: (tile - 2) // 4], x + 1, y + 17, 1)
