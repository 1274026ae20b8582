"""Schema: the ``tools:`` list, assembled from the tool kind registry (growcli/tools/registry.py).

Each kind whose tools a recipe lists (its ``schema``, a :class:`~growcli.schema.tool_parts.ToolBody`
model declared in its own module) becomes a one-key entry ``{<kind>: body}`` of the :data:`Tool`
union; :data:`TOOL_KINDS` maps the key to ``(entry model, body model)`` for the cross-section checks
and ``growcli tools``. :func:`assemble` builds both again after a kind is registered.
"""

from __future__ import annotations

from typing import Any

from pydantic import create_model

from ..schema.blocks import keyed, StrictModel
from ..tools import registry
from ..tools.registry import tool_body, tool_kind  # noqa: F401 - the recipe's names for them

TOOL_KINDS: dict[str, tuple[type[StrictModel], type[StrictModel]]] = {}


def assemble() -> Any:
    """Fill :data:`TOOL_KINDS` from the registry (in its order) and return the ``tools:`` entry union.

    Each entry model is also a name of this module (``SpotTool``), so a recipe pickles (growcli
    batch hands recipes to its worker processes)."""
    for entry, _ in TOOL_KINDS.values():
        globals().pop(entry.__name__, None)
    TOOL_KINDS.clear()
    for kind in registry.KINDS:
        if kind.schema is not None:
            body = kind.schema
            entry = create_model(f"{body.__name__}Tool", __base__=StrictModel, __module__=__name__,
                                 **{kind.name: (body, ...)})
            globals()[entry.__name__] = entry
            TOOL_KINDS[kind.name] = (entry, body)
    return keyed([(name, entry) for name, (entry, _) in TOOL_KINDS.items()], what="tool")


Tool = assemble()
