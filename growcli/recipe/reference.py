"""``growcli tools``: the tool reference, generated from the schema so it cannot drift.
"""

from __future__ import annotations

import json

from .tool_schema import TOOL_KINDS

# --------------------------------------------------------------------------------------------
# `growcli tools`: the tool reference, generated from the schema so it cannot drift
# --------------------------------------------------------------------------------------------


def _schema_type(prop: dict, defs: dict) -> str:
    """One-line description of a JSON-schema property."""
    if "$ref" in prop:
        name = prop["$ref"].rsplit("/", 1)[-1]
        keys = ", ".join(defs.get(name, {}).get("properties", {}))
        return f"{{{keys}}}"
    for union in ("oneOf", "anyOf"):
        if union in prop:
            alts = [_schema_type(p, defs) for p in prop[union] if p.get("type") != "null"]
            text = " | ".join(alts)
            return text + (" or null" if any(p.get("type") == "null" for p in prop[union]) else "")
    if "enum" in prop:
        return " | ".join(map(str, prop["enum"]))
    t = prop.get("type", "any")
    if t == "array":
        return f"list of {_schema_type(prop.get('items', {}), defs)}"
    bounds = [f"{op} {prop[k]}" for k, op in (("exclusiveMinimum", ">"), ("minimum", ">="),
                                               ("exclusiveMaximum", "<"), ("maximum", "<=")) if k in prop]
    return t + (f" ({', '.join(bounds)})" if bounds else "")


def describe_tools() -> str:
    """Every growth tool with its fields, types and defaults (``growcli tools``)."""
    out = []
    for kind, (_, model) in TOOL_KINDS.items():
        schema = model.model_json_schema()
        defs = schema.get("$defs", {})
        required = set(schema.get("required", []))
        out.append(f"{kind}:  (docs/recipes.md, tools)")
        for name, prop in schema["properties"].items():
            field = model.model_fields[name]
            if name in required:
                default = "required"
            elif field.default_factory is not None:
                default = f"default {json.dumps(field.default_factory().model_dump(mode='json'))}"
            else:
                default = f"default {json.dumps(field.default) if field.default is not None else 'none'}"
            out.append(f"  {name:<12} {_schema_type(prop, defs)}  [{default}]")
        out.append("")
    return "\n".join(out).rstrip() + "\n"
