"""The contact sheet of a batch: every variant's preview in a labelled grid (docs/batch.md), drawn
by :func:`growcli.output.sheet.write_sheet` (a font's labels, or the built-in digit font's index and seed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .state import FINISHED
from .sheet import Cell, write_sheet


@dataclass(frozen=True)
class Tile:
    """One variant on the sheet: grid position ``index``, its label (``v0017``) and seed, its run
    folder and that folder's manifest (None if it has none)."""

    index: int
    label: str
    seed: int
    folder: Path
    manifest: dict[str, Any] | None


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
    from . import meshfile
    from .preview import blade_faces, linear_to_srgb, render

    final = m.get("final")
    if not final or not (folder / final).is_file():
        return None
    V, F, attributes = meshfile.read_mesh(folder / final)
    rgba = render(V, F, size=size, sheets=blade_faces(attributes, F))
    return np.rint(linear_to_srgb(np.clip(rgba[..., :3], 0, 1)) * 255).astype(np.uint8)


def write_contact_sheet(tiles: list[Tile], path: Path, tile: int = 128, use_font: bool = True) -> Path:
    """Every tile's preview in a grid (:func:`growcli.output.sheet.write_sheet`), labelled ``v0017`` and
    its seed (missing or failed variants are dark tiles; the digit font shows index and seed)."""
    cols = math.ceil(math.sqrt(len(tiles)))
    cells = [Cell(*divmod(v.index, cols), v.label, f"s {v.seed}", (str(v.index), str(v.seed)), tile_picture(v, tile))
             for v in tiles]
    return write_sheet(cells, path, tile, use_font)
