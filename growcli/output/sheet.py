"""Labelled picture grids: a batch's contact sheet (:mod:`growcli.output.contact_sheet`) and the views of
a mesh (``growcli render --views``, :mod:`growcli.output.preview`).

Labels are drawn with OpenImageIO's ``render_text`` when a monospace font file is found, else with a
built-in 3x5 digit font (each cell's ``digits``), so a machine without fonts still gets readable
numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["Cell", "find_font", "write_sheet"]


@dataclass(frozen=True)
class Cell:
    """One picture on a sheet: grid position, a label and a smaller second line, the label for
    the built-in digit font (digits, space and '-' only: one or two lines), and the picture,
    ``(tile, tile, 3)`` sRGB uint8 (None: a dark tile)."""

    row: int
    col: int
    label: str
    sublabel: str
    digits: tuple[str, str]
    picture: Any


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


def write_sheet(cells: list[Cell], path: Path, tile: int = 128, use_font: bool = True) -> Path:
    """The cells' pictures in a grid, each labelled under it; written atomically as 8-bit sRGB."""
    import numpy as np
    import OpenImageIO as oiio

    from . import atomic
    rows = 1 + max(c.row for c in cells)
    cols = 1 + max(c.col for c in cells)
    label_h = 28
    pad = 4
    cw, ch = tile + 2 * pad, tile + label_h + 2 * pad
    sheet = np.full((rows * ch, cols * cw, 3), 24, dtype=np.uint8)
    for c in cells:
        y, x = c.row * ch + pad, c.col * cw + pad
        sheet[y:y + tile, x:x + tile] = 60 if c.picture is None else c.picture
    font = find_font() if use_font else None
    if not _font_works(font):
        font = None
        for c in cells:
            x, y = c.col * cw + pad, c.row * ch + pad + tile
            _draw_digits(sheet, c.digits[0], x + 1, y + 3, 2)
            _draw_digits(sheet, c.digits[1][: (tile - 2) // 4], x + 1, y + 17, 1)
    buf = oiio.ImageBuf(oiio.ImageSpec(sheet.shape[1], sheet.shape[0], 3, oiio.UINT8))
    buf.set_pixels(oiio.ROI(0, sheet.shape[1], 0, sheet.shape[0], 0, 1, 0, 3), sheet)
    if font:
        for c in cells:
            x, y = c.col * cw + pad, c.row * ch + pad + tile
            oiio.ImageBufAlgo.render_text(buf, x + 1, y + 12, c.label, 12, font, [1, 1, 1])
            oiio.ImageBufAlgo.render_text(buf, x + 1, y + 25, c.sublabel, 9, font, [0.75, 0.75, 0.75])
    buf.specmod().attribute("oiio:ColorSpace", "sRGB")

    def write(tmp: Path) -> None:
        if not buf.write(str(tmp), oiio.UINT8):
            raise OSError(f"{path}: OpenImageIO failed to write: {buf.geterror()}")

    atomic.atomic_write(path, write)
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
