"""Checks that need several sections at once (tool names and events, rules against tools, ...).
"""

from __future__ import annotations

from typing import Any

from pydantic import (
    TypeAdapter,
    ValidationError,
)

from .messages import did_you_mean
from .schema import Event, Production, event_action
from ..schema.sections import STEP_TOL, OPEN_SHAPES, Material, Mesh, Time
from ..schema.tool_parts import Window
from ..tools.spots import Spot
from ..tools import registry
from . import tool_schema
from .tool_schema import TOOL_KINDS, tool_body
from ..schema.yamltree import Diagnostic, Tree

# --------------------------------------------------------------------------------------------
# Checks across sections
# --------------------------------------------------------------------------------------------


_ADAPTERS: dict[int, TypeAdapter] = {}


def _typed(tp: Any, value: Any, ctx: dict) -> Any:
    """``value`` validated as ``tp``, or None if it is not valid (already reported)."""
    adapter = _ADAPTERS.get(id(tp))
    if adapter is None:
        adapter = _ADAPTERS[id(tp)] = TypeAdapter(tp)
    try:
        return adapter.validate_python(value, context=ctx)
    except ValidationError:
        return None


def cross_checks(tree: Tree, ctx: dict) -> list[Diagnostic]:
    data = tree.data
    if not isinstance(data, dict):
        return []
    out: list[Diagnostic] = []

    def where(path: tuple) -> str:
        p = tree.pos(path)
        return f"line {p.line}" if p.line is not None else p.file

    mesh = _typed(Mesh, data.get("mesh"), ctx)
    material = _typed(Material, data.get("material", {}), ctx)
    time = _typed(Time, data.get("time"), ctx)
    open_mesh = getattr(mesh, "shape", None) in OPEN_SHAPES
    if open_mesh and material is not None and material.pressure_mode == "volume":
        message = (
            f"volume pressure needs a closed mesh, and a {mesh.shape} is open"
            " (expected follower, or an icosphere or closed file mesh)"
        )
        out.append(tree.diag(("material", "pressure_mode"), message))

    # Tool names: taken leniently from the raw tree, so a tool with an unrelated error still counts
    # as defined for the event checks.
    raw_tools = data.get("tools") if isinstance(data.get("tools"), list) else []
    kinds: dict[str, str] = {}
    first: dict[str, tuple] = {}
    typed_tools: dict[str, Any] = {}
    for i, entry in enumerate(raw_tools):
        if not (isinstance(entry, dict) and len(entry) == 1):
            continue
        (kind, body), = entry.items()
        if kind not in TOOL_KINDS or not isinstance(body, dict):
            continue
        if not isinstance(body.get("name"), str):
            continue
        name, npath = body["name"], ("tools", i, kind, "name")
        if name in first:
            out.append(tree.diag(npath, f"duplicate tool name {name!r} (first used at {where(first[name])})"))
            continue
        first[name], kinds[name] = npath, kind
        typed = _typed(tool_schema.Tool, entry, ctx)
        if typed is not None:
            typed_tools[name] = tool_body(typed)
            act = typed_tools[name].activation
            start = act.start if isinstance(act, Window) else act.keys[0][0]
            if time is not None and start > time.duration:
                field = "start" if isinstance(act, Window) else "keys.0"
                apath = ("tools", i, kind, "activation", *field.split("."))
                message = f"activation starts at {start:g}, after the end of the run (duration {time.duration:g})"
                out.append(tree.diag(apath, message))

    # Events run in time order (list order for equal times); a split replaces its spot with
    # children named <name>.1 … <name>.N.
    raw_events = data.get("events") if isinstance(data.get("events"), list) else []
    typed_events = [(i, _typed(Event, ev, ctx)) for i, ev in enumerate(raw_events)]
    alive = dict(kinds)
    gone: dict[str, str] = {}
    radius = {n: t.radius for n, t in typed_tools.items() if isinstance(t, Spot)}
    for i, ev in sorted(((i, ev) for i, ev in typed_events if ev is not None), key=lambda p: (p[1].at, p[0])):
        action = event_action(ev)
        body = getattr(ev, action)
        tpath = ("events", i, action, "tool")
        if time is not None and ev.at > time.duration * (1 + STEP_TOL):
            message = f"at {ev.at:g} is after the end of the run (expected 0 <= at <= duration {time.duration:g})"
            out.append(tree.diag(("events", i, "at"), message))
        name = body.tool
        if name not in alive:
            if name in gone:
                out.append(tree.diag(tpath, f"tool {name!r} no longer exists at t={ev.at:g}: {gone[name]}"))
            else:
                known = ", ".join(alive) or "none"
                message = f"unknown tool {name!r} ({did_you_mean(name, alive)}tools at t={ev.at:g}: {known})"
                out.append(tree.diag(tpath, message))
            continue
        takes = [k.name for k in registry.KINDS if action in k.events]  # what each kind declares it takes
        if alive[name] not in takes:  # refused at run time too (ToolSet._find)
            doers = " and ".join(f"{k}s" for k in takes) or "no tools"
            out.append(tree.diag(tpath, f"only {doers} can {action}, and {name!r} is a {alive[name]}"))
            continue
        if action != "split":
            continue
        if name in radius and body.spread > radius[name]:
            message = (
                f"spread {body.spread:g} is larger than the radius of {name!r} ({radius[name]:g})"
                " (expected spread <= radius)"
            )
            out.append(tree.diag(("events", i, "split", "spread"), message))
        children = [f"{name}.{k}" for k in range(1, body.into + 1)]
        clash = [c for c in children if c in alive or c in gone]
        if clash:
            out.append(tree.diag(tpath, f"splitting {name!r} makes {clash[0]!r}, which is already a tool name"))
            continue
        del alive[name]
        gone[name] = f"it was split at t={ev.at:g} into {', '.join(children)}"
        for c in children:
            alive[c] = "spot"
            if name in radius:
                radius[c] = radius[name]
    out += _rule_checks(tree, data, kinds, typed_tools, ctx)
    return out


def _rule_checks(tree: Tree, data: dict, kinds: dict[str, str], typed_tools: dict[str, Any], ctx: dict) -> list[Diagnostic]:
    """Productions against the tools: ``match`` names a spot (or a symbol a ``set`` gives), a
    split's ``spread`` fits in the matched spot's radius."""
    rules = data.get("rules")
    raw = rules.get("productions") if isinstance(rules, dict) else None
    if not isinstance(raw, list):
        return []
    typed = [(i, _typed(Production, p, ctx)) for i, p in enumerate(raw)]
    symbols = {n for n, k in kinds.items() if k == "spot"}
    symbols |= {p.set.symbol for _, p in typed if p is not None and p.set is not None and p.set.symbol}
    out = []
    for i, p in typed:
        if p is None:
            continue
        mpath = ("rules", "productions", i, "match")
        if p.match in kinds and kinds[p.match] != "spot":
            out.append(tree.diag(mpath, f"rules act on spots, and {p.match!r} is a {kinds[p.match]}"))
        elif p.match not in symbols:
            known = ", ".join(sorted(symbols)) or "none"
            out.append(tree.diag(mpath, f"unknown symbol {p.match!r} ({did_you_mean(p.match, symbols)}"
                                        f"symbols are spot names and set.symbol values: {known})"))
        spot = typed_tools.get(p.match)
        if p.split is not None and isinstance(spot, Spot) and p.split.spread > spot.radius:
            message = (f"spread {p.split.spread:g} is larger than the radius of {p.match!r} ({spot.radius:g})"
                       " (expected spread <= radius)")
            out.append(tree.diag(("rules", "productions", i, "split", "spread"), message))
    return out


