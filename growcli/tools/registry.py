"""The tool kinds, in the order their growth is summed (and their state written).

A kind is one :class:`~growcli.tools.base.ToolKind` module declaring its recipe body model
(``schema``) and its behaviour; a new kind is that module and one line in ``KINDS``. The recipe's
``tools:`` list, ``growcli tools`` and the cross-section checks are assembled from this registry
(``growcli/recipe/tool_schema.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .base import ToolKind
from .curves import CurveKind
from .leaves import LeafKind
from .petals import PetalKind
from .spots import SpotKind
from .surfaces import SurfaceKind

KINDS: list[ToolKind] = [
    SpotKind(),
    CurveKind(),
    SurfaceKind(),
    LeafKind(),
    PetalKind(),  # after the leaves: its finish adds the petals' curl to the blades' override
]

KIND: dict[str, ToolKind] = {k.name: k for k in KINDS}

# What is assembled from the registry and must be again when it changes: the recipe's ``tools:``
# list (growcli/recipe/schema.py adds ``use_tool_kinds`` here; the registry cannot import the recipe).
_ASSEMBLED: list[Callable[[], None]] = []


def on_change(rebuild: Callable[[], None]) -> None:
    """Call ``rebuild`` after every :func:`register` and :func:`unregister`."""
    _ASSEMBLED.append(rebuild)


def register(kind: ToolKind) -> None:
    """Add ``kind`` after the others (its growth summed last) and rebuild what is assembled from
    the registry (the recipe schema): a kind a test defines registers with this one line."""
    if kind.name in KIND:
        raise ValueError(f"a tool kind named {kind.name!r} is already registered")
    KINDS.append(kind)
    KIND[kind.name] = kind
    for rebuild in _ASSEMBLED:
        rebuild()


def unregister(name: str) -> None:
    """Remove the kind ``name`` (a kind a test registered for its own use), and rebuild."""
    KINDS.remove(KIND.pop(name))
    for rebuild in _ASSEMBLED:
        rebuild()


def tool_kind(entry: Any) -> str:
    """The kind of a recipe ``tools:`` entry: its one key (``spot``)."""
    return next(iter(type(entry).model_fields))


def tool_body(entry: Any) -> Any:
    """The tool body inside a ``tools:`` entry (its kind's ``schema`` model)."""
    return getattr(entry, tool_kind(entry))


def kind_of(spec: Any) -> ToolKind:
    """The kind whose ``schema`` a recipe tool body is (a ``Spot`` -> the spot kind)."""
    return next(k for k in KINDS if type(spec) is k.schema)
