"""The tool kinds, in the order their growth is summed (and their state written).

A new kind is one :class:`~growcli.tools.base.ToolKind` module, its schema entry in
``growcli/recipe/tool_schema.py`` (``TOOL_KINDS``) and one line here.
"""

from __future__ import annotations

from typing import Any

from .base import ToolKind
from .curves import CurveKind
from .leaves import LeafKind
from .spots import SpotKind
from .surfaces import SurfaceKind

KINDS: tuple[ToolKind, ...] = (
    SpotKind(),
    CurveKind(),
    SurfaceKind(),
    LeafKind(),
)

KIND: dict[str, ToolKind] = {k.name: k for k in KINDS}


def kind_of(spec: Any) -> ToolKind:
    """The kind of a recipe tool model (``recipe.Spot`` -> the spot kind)."""
    from .. import recipe as rc

    return KIND[rc.TOOL_KIND_OF_BODY[type(spec)]]
