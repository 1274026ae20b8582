"""Pydantic errors as diagnostics: wording, paths and positions.
"""

from __future__ import annotations

import difflib
import re
import types
from collections.abc import Iterable, Sequence
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import (
    BaseModel,
    Tag,
    ValidationError,
)

from ..schema.blocks import ONE_OF, TAGS, NAME_PATTERN, Meaning
from .schema import Recipe
from ..schema.yamltree import Diagnostic, describe, Tree

# --------------------------------------------------------------------------------------------
# Pydantic errors → diagnostics
# --------------------------------------------------------------------------------------------

_YAML11_BOOLS = {"yes", "no", "on", "off", "y", "n"}
_NUMBER_RE = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _unwrap(tp: Any) -> Any:
    while get_origin(tp) is Annotated:
        tp = get_args(tp)[0]
    return tp


def _step(tp: Any, el: Any) -> Any:
    """The type found at ``el`` inside type ``tp`` (a pydantic loc element), or None."""
    tp = _unwrap(tp)
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if isinstance(el, str) and el in TAGS:
            for a in args:
                if get_origin(a) is Annotated and any(isinstance(m, Tag) and m.tag == el for m in get_args(a)[1:]):
                    return a
            return None
        rest = [a for a in args if a is not type(None)]
        return _step(rest[0], el) if len(rest) == 1 else None
    if origin is list:
        return get_args(tp)[0] if isinstance(el, int) else None
    if isinstance(tp, type) and issubclass(tp, BaseModel) and isinstance(el, str) and el in tp.model_fields:
        return tp.model_fields[el].annotation
    return None


def _fields_at(loc: Sequence) -> list[str]:
    tp: Any = Recipe
    for el in loc:
        tp = _step(tp, el)
        if tp is None:
            return []
    tp = _unwrap(tp)
    if get_origin(tp) in (Union, types.UnionType):
        rest = [a for a in get_args(tp) if a is not type(None)]
        tp = _unwrap(rest[0]) if len(rest) == 1 else None
    return list(tp.model_fields) if isinstance(tp, type) and issubclass(tp, BaseModel) else []


def _type_at(loc: Sequence) -> Any:
    """The annotated type of the value at ``loc`` (a pydantic error location), or None."""
    tp: Any = Recipe
    for el in loc:
        tp = _step(tp, el)
        if tp is None:
            return None
    return tp


def _meaning_at(loc: Sequence) -> str:
    """The :class:`~growcli.schema.blocks.Meaning` of the number at ``loc``, or ''."""
    tp = _type_at(loc)
    while get_origin(tp) is Annotated:
        for meta in get_args(tp)[1:]:
            if isinstance(meta, Meaning):
                return meta.text
        tp = get_args(tp)[0]
    return ""


def _choices_at(loc: Sequence, expected: str) -> list[str]:
    """The allowed values of an enumerated (``Literal``) field at ``loc``; from pydantic's
    ``expected`` text (``'a', 'b' or 'c'``) where the type walk does not reach it."""
    tp = _unwrap(_type_at(loc))
    if get_origin(tp) in (Union, types.UnionType):
        tp = next((_unwrap(a) for a in get_args(tp) if get_origin(_unwrap(a)) is Literal), None)
    if get_origin(tp) is Literal:
        return [str(a) for a in get_args(tp)]
    return re.findall(r"'([^']*)'", expected)


def did_you_mean(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f"did you mean {close[0]!r}? " if close else ""


def message_text(err: dict) -> tuple[str, str]:
    """(message, position kind) for one pydantic error."""
    typ, ctx, v = err["type"], err.get("ctx") or {}, err.get("input")
    loc = err["loc"]
    got = describe(v)
    if typ == "missing":
        return f"missing required key {loc[-1]!r}", "missing"
    if typ == "extra_forbidden":
        if loc[-1] == "<<":
            return "YAML merge keys (<<) are not supported (write the keys out)", "key"
        allowed = _fields_at(loc[:-1])
        hint = did_you_mean(str(loc[-1]), allowed)
        return f"unknown key {loc[-1]!r} ({hint}expected one of: {', '.join(allowed)})", "key"
    if typ in ONE_OF:
        choices = ONE_OF[typ]
        expected = f"expected exactly one of: {', '.join(choices)}"
        if typ == "one_of_preview":
            return f"got {got} (expected true, false or a mapping)", "value"
        if not isinstance(v, dict):
            return f"got {got} (expected a mapping with one of: {', '.join(choices)})", "value"
        flat = [k for c in choices for k in c.split("/")]
        present = [k for k in v if k in flat]
        if len(present) > 1:
            return f"has {' and '.join(repr(k) for k in present)} ({expected})", "value"
        for k in v:  # a misspelt choice?
            if hint := did_you_mean(str(k), flat):
                return f"unknown key {k!r} here ({hint}{expected})", "value"
        has = f" (has: {', '.join(map(str, v))})" if v else ""
        return f"needs exactly one of: {', '.join(choices)}{has}", "value"
    if typ == "check":
        return ctx["message"], "value"
    if typ in ("float_type", "int_type"):
        want = "a number" if typ == "float_type" else "an integer"
        hint = ""
        if isinstance(v, str) and _NUMBER_RE.fullmatch(v.strip()):
            hint = "; remove the quotes"
        elif typ == "int_type" and isinstance(v, float) and v.is_integer():
            hint = f"; write {int(v)}"
        return f"got {got} (expected {want}{hint})", "value"
    if typ == "bool_type":
        hint = ""
        if isinstance(v, str) and v.lower() in _YAML11_BOOLS:
            hint = "; YAML 1.2 reads only true and false as booleans"
        return f"got {got} (expected true or false{hint})", "value"
    simple = {
        "string_type": "a string",
        "list_type": "a list",
        "dict_type": "a mapping",
        "model_type": "a mapping",
        "model_attributes_type": "a mapping",
        "finite_number": "a finite number",
    }
    if typ in simple:
        return f"got {got} (expected {simple[typ]})", "value"
    if typ == "literal_error":  # every enumerated choice: the closest one, if any is close
        hint = did_you_mean(str(v), _choices_at(loc, ctx["expected"])) if isinstance(v, str) else ""
        return f"got {got} ({hint}expected {ctx['expected']})", "value"
    bounds = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}
    if typ in bounds:
        bound = next(iter(ctx.values()))
        want = f"{bounds[typ]} {bound:,}" if isinstance(bound, int) else f"{bounds[typ]} {bound:g}"
        meaning = _meaning_at(loc)  # what the number is and its range, where the schema says
        if meaning:
            want = meaning
            if "fraction" in meaning and isinstance(v, (int, float)) and float(v).is_integer() and 2 <= v <= 100:
                want += f"; {v:g}% is {v / 100:g}"  # a percentage written for a fraction
        return f"got {got} (expected {want})", "value"
    if typ == "too_short":
        n = ctx.get("actual_length")
        return f"got {n} item{'s' * (n != 1)} (expected at least {ctx.get('min_length')})", "value"
    if typ == "too_long":
        return f"got {ctx.get('actual_length')} items (expected at most {ctx.get('max_length')})", "value"
    if typ == "string_pattern_mismatch" and ctx.get("pattern") == NAME_PATTERN:
        return f"got {got} (expected letters, digits, '_', '.' and '-' only)", "value"
    return err["msg"], "value"


def to_diagnostics(e: ValidationError, tree: Tree) -> list[Diagnostic]:
    out = []
    for err in e.errors(include_url=False):
        path = tuple(p for p in err["loc"] if not (isinstance(p, str) and p in TAGS))
        if err["type"] == "check" and err["ctx"]["field"]:
            path += tuple(int(p) if p.isdigit() else p for p in err["ctx"]["field"].split("."))
        if any(path[: len(b)] == b for b in tree.bad):
            continue  # its value was already reported by the YAML layer
        msg, kind = message_text(err)
        out.append(tree.diag(path, msg, kind))
    return out


