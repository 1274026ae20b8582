"""Recipes: strict YAML loading with positions, the schema, ``--set`` overrides, and diagnostics.

A recipe is read in three steps, each reporting every problem it finds with ``file:line:col``:

1. YAML → a plain tree of dicts, lists and scalars, with the position of every key and value
   (:class:`_Tree`). Scalars are resolved with the YAML 1.2 core schema (``1e-3`` is a float,
   ``yes``/``on`` are strings) and duplicate keys are errors.
2. ``--set key.path=value`` overrides are applied onto that tree; whatever they touch is reported
   under the override's own text instead of a file position.
3. The tree is validated against the pydantic models below (types, ranges, unknown keys), then a
   few checks that need several sections at once (events against tools and duration, ...).

Paths in messages use the same dotted syntax as ``--set`` (``tools.0.spot.radius``), so a
reported path can be pasted into an override. Units and defaults are documented in
``docs/recipes.md``; ``tests/test_recipe.py`` keeps the two in step.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import re
import types
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    StringConstraints,
    Tag,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)
from pydantic_core import PydanticCustomError

from . import expr

__all__ = [
    "Diagnostic",
    "RecipeError",
    "Recipe",
    "load_recipe",
    "MESH_SUFFIXES",
]

# --------------------------------------------------------------------------------------------
# Diagnostics
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Diagnostic:
    """One problem in a recipe. ``line``/``col`` are 1-based; ``None`` for ``--set`` overrides
    and whole-file problems, where ``file`` names the override or the file."""

    file: str
    line: int | None
    col: int | None
    path: str
    message: str

    def __str__(self) -> str:
        file, message = _oneline(self.file), _oneline(self.message)
        where = file if self.line is None else f"{file}:{self.line}:{self.col}"
        return f"{where}: {self.path}: {message}" if self.path else f"{where}: {message}"


_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def _oneline(text: str) -> str:
    """``text`` with control characters escaped: one diagnostic, one line."""
    return _CONTROL.sub(lambda m: repr(m[0])[1:-1], text)


class RecipeError(Exception):
    """A recipe that cannot be used; ``diagnostics`` lists every problem found."""

    def __init__(self, diagnostics: Sequence[Diagnostic]):
        self.diagnostics = list(diagnostics)
        super().__init__("\n".join(str(d) for d in self.diagnostics))


@dataclass(frozen=True)
class _Pos:
    file: str
    line: int | None
    col: int | None


def _mark_pos(file: str, mark) -> _Pos:
    return _Pos(file, mark.line + 1, mark.column + 1)


# --------------------------------------------------------------------------------------------
# YAML: the YAML 1.2 core schema on top of PyYAML's (1.1) parser, composed to nodes so that every
# value keeps its position.
# --------------------------------------------------------------------------------------------

_NULL, _BOOL, _INT, _FLOAT, _STR = (f"tag:yaml.org,2002:{t}" for t in ("null", "bool", "int", "float", "str"))
_MAP, _SEQ = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"


class _Loader(yaml.SafeLoader):
    """SafeLoader whose implicit scalar types are those of YAML 1.2's core schema."""

    # A fresh table: PyYAML's own resolvers are YAML 1.1 (yes/no booleans, 1e3 as a string,
    # sexagesimal ints, timestamps, merge keys).
    yaml_implicit_resolvers: dict = {}


_Loader.add_implicit_resolver(_NULL, re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""])
_Loader.add_implicit_resolver(_BOOL, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
# int before float: the first matching resolver wins, and "1" must stay an int.
_Loader.add_implicit_resolver(
    _INT, re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"), list("-+0123456789")
)
_Loader.add_implicit_resolver(
    _FLOAT,
    re.compile(
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
    ),
    list("-+0123456789."),
)

_MAX_NODES = 100_000  # guards against alias bombs; real recipes have a few hundred nodes


def _scalar(node: yaml.ScalarNode) -> Any:
    """Python value of a resolved scalar node; raises ValueError for a value its tag rejects."""
    tag, v = node.tag, node.value
    if tag == _STR:
        return v
    if tag == _NULL:
        if v not in ("", "~", "null", "Null", "NULL"):
            raise ValueError(f"cannot read {v!r} as null")
        return None
    if tag == _BOOL:
        if v not in ("true", "True", "TRUE", "false", "False", "FALSE"):
            raise ValueError(f"cannot read {v!r} as a boolean (expected true or false)")
        return v.lower() == "true"
    if tag == _INT:
        s = v.strip()
        sign = -1 if s.startswith("-") else 1
        body = s.lstrip("+-")
        if body.startswith("0o"):
            return sign * int(body[2:], 8)
        if body.startswith("0x"):
            return sign * int(body[2:], 16)
        if not body.isdigit():
            raise ValueError(f"cannot read {v!r} as an integer")
        return sign * int(body)
    if tag == _FLOAT:
        low = v.strip().lower()
        if low in (".inf", "+.inf", "-.inf", ".nan"):
            return float(low.replace(".", ""))
        return float(v)  # ValueError for e.g. !!float abc
    raise ValueError(f"unsupported YAML tag {tag!r} (expected plain values, lists and mappings)")


class _Tree:
    """A recipe as plain data plus the position of every value and key, by path."""

    def __init__(self, file: str):
        self.file = file
        self.data: Any = None
        self.values: dict[tuple, _Pos] = {}
        self.keys: dict[tuple, _Pos] = {}
        self.bad: set[tuple] = set()  # paths already reported by the YAML layer

    def pos(self, path: tuple, kind: str = "value") -> _Pos:
        """Position to report for ``path``: its key (``kind='key'``), or its value, or for a
        missing value (``kind='missing'``) the mapping that lacks it. A mapping or list is
        reported at its key, where a block mapping starts ("mesh:"), not at its first item."""
        if kind == "missing":
            path = path[:-1]
        if path in self.keys and (kind != "value" or isinstance(self.at(path), (dict, list))):
            return self.keys[path]
        for i in range(len(path), -1, -1):
            if path[:i] in self.values:
                return self.values[path[:i]]
        return _Pos(self.file, 1, 1)

    def at(self, path: tuple) -> Any:
        """The value at ``path``, or None where there is none."""
        cur = self.data
        for key in path:
            if isinstance(cur, dict) and key in cur:
                cur = cur[key]
            elif isinstance(cur, list) and isinstance(key, int) and 0 <= key < len(cur):
                cur = cur[key]
            else:
                return None
        return cur

    def diag(self, path: tuple, message: str, kind: str = "value") -> Diagnostic:
        p = self.pos(path, kind)
        return Diagnostic(p.file, p.line, p.col, _path_str(path), message)

    def forget(self, path: tuple) -> None:
        """Drop the positions under ``path`` (it is being replaced)."""
        n = len(path)
        for table in (self.values, self.keys):
            for k in [k for k in table if k[:n] == path]:
                del table[k]
        self.bad = {b for b in self.bad if b[:n] != path}


_PLAIN_KEY = re.compile(r"[\w<>+-]+")


def _path_str(path: Iterable) -> str:
    """Dotted path; a key that is not a plain name is quoted (``mesh."my key"``)."""
    return ".".join(
        str(p) if isinstance(p, int) or _PLAIN_KEY.fullmatch(p) else json.dumps(p, ensure_ascii=False) for p in path
    )


class _Converter:
    """Node tree → plain data, recording positions and YAML-level problems in a _Tree."""

    def __init__(self, tree: _Tree, label: str, located: bool):
        self.tree, self.label, self.located = tree, label, located
        self.diags: list[Diagnostic] = []
        self.count = 0

    def pos(self, node) -> _Pos:
        return _mark_pos(self.label, node.start_mark) if self.located else _Pos(self.label, None, None)

    def fail(self, node, path: tuple, message: str) -> None:
        p = self.pos(node)
        self.diags.append(Diagnostic(p.file, p.line, p.col, _path_str(path), message))
        self.tree.bad.add(path)

    def convert(self, node, path: tuple, stack: frozenset = frozenset()) -> Any:
        self.count += 1
        if self.count > _MAX_NODES:
            raise _TooLarge(node)
        self.tree.values[path] = self.pos(node)
        if id(node) in stack:
            self.fail(node, path, "recursive alias (a value that contains itself)")
            return None
        if isinstance(node, yaml.ScalarNode):
            try:
                return _scalar(node)
            except ValueError as e:
                self.fail(node, path, str(e))
                return None
        inner = stack | {id(node)}
        if isinstance(node, yaml.SequenceNode):
            if node.tag != _SEQ:
                self.fail(node, path, f"unsupported YAML tag {node.tag!r} (expected a plain list)")
                return None
            return [self.convert(item, path + (i,), inner) for i, item in enumerate(node.value)]
        if node.tag != _MAP:
            self.fail(node, path, f"unsupported YAML tag {node.tag!r} (expected a plain mapping)")
            return None
        out: dict[str, Any] = {}
        first_line: dict[str, int] = {}
        for knode, vnode in node.value:
            if not isinstance(knode, yaml.ScalarNode):
                self.fail(knode, path, "a key must be a plain name, not a list or mapping")
                continue
            # Keys are names: take the text as written, so `1:` or `true:` are unknown keys, not
            # numbers or booleans.
            key = knode.value
            kpath = path + (key,)
            if key in first_line:
                p = self.pos(knode)
                first = f"line {first_line[key]}" if self.located else "earlier"
                message = f"duplicate key {key!r} (first defined at {first})"
                self.diags.append(Diagnostic(p.file, p.line, p.col, _path_str(kpath), message))
                continue
            first_line[key] = knode.start_mark.line + 1
            self.tree.keys[kpath] = self.pos(knode)
            out[key] = self.convert(vnode, kpath, inner)
        return out


class _TooLarge(Exception):
    def __init__(self, node):
        self.node = node


def _yaml_error(e: yaml.YAMLError, text: str, label: str) -> Diagnostic:
    """A PyYAML exception as a positioned diagnostic, with plainer words for the usual cases."""
    if isinstance(e, yaml.reader.ReaderError):
        pos = e.position
        line = text.count("\n", 0, pos) + 1
        col = pos - (text.rfind("\n", 0, pos) + 1) + 1
        ch = e.character if isinstance(e.character, str) else chr(e.character)
        return Diagnostic(label, line, col, "", f"control character {ch!r} (#x{ord(ch):04x}) is not allowed in YAML")
    mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
    if mark is None:
        return Diagnostic(label, 1, 1, "", f"YAML error: {e}")
    line, col = mark.line + 1, mark.column + 1
    lines = text.splitlines()
    char = lines[mark.line][mark.column] if mark.line < len(lines) and mark.column < len(lines[mark.line]) else ""
    problem = getattr(e, "problem", None) or str(e)
    if char == "\t" or "'\\t'" in problem:
        return Diagnostic(label, line, col, "", "tab character: YAML indentation and separators must be spaces")
    if isinstance(e, yaml.composer.ComposerError) and "another document" in problem:
        return Diagnostic(label, line, col, "", "a second YAML document ('---'): a recipe is a single document")
    msg = f"YAML syntax error: {problem}"
    context, cmark = getattr(e, "context", None), getattr(e, "context_mark", None)
    if context and cmark is not None and cmark is not mark:
        msg += f" ({context} at line {cmark.line + 1})"
    return Diagnostic(label, line, col, "", msg)


def _parse(raw: bytes, label: str) -> tuple[_Tree | None, list[Diagnostic]]:
    """Recipe bytes → (_Tree, diagnostics); the tree is None when nothing can be validated."""
    tree = _Tree(label)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        col = e.start - (raw.rfind(b"\n", 0, e.start) + 1) + 1
        return None, [Diagnostic(label, line, col, "", "not UTF-8 text (a recipe must be UTF-8 encoded)")]
    try:
        node = yaml.compose(text, Loader=_Loader)
    except yaml.YAMLError as e:
        return None, [_yaml_error(e, text, label)]
    except RecursionError:
        return None, [Diagnostic(label, 1, 1, "", "the YAML is nested too deeply")]
    if node is None:
        return None, [Diagnostic(label, 1, 1, "", "the recipe is empty (expected a mapping with name, mesh and time)")]
    if not isinstance(node, yaml.MappingNode):
        p = _mark_pos(label, node.start_mark)
        kind = "a list" if isinstance(node, yaml.SequenceNode) else "a single value"
        message = f"the recipe is {kind} (expected a mapping of keys such as name, mesh, time)"
        return None, [Diagnostic(label, p.line, p.col, "", message)]
    conv = _Converter(tree, label, located=True)
    try:
        tree.data = conv.convert(node, ())
    except _TooLarge as big:
        p = _mark_pos(label, big.node.start_mark)
        message = f"the recipe expands to more than {_MAX_NODES} values (aliases?)"
        return None, [Diagnostic(label, p.line, p.col, "", message)]
    return tree, conv.diags


# --------------------------------------------------------------------------------------------
# --set overrides
# --------------------------------------------------------------------------------------------


def _set(tree: _Tree, path: tuple, value: Any, value_tree: _Tree | None, label: str) -> list[Diagnostic]:
    """Put ``value`` at ``path`` in ``tree``, creating missing mappings; positions under the path
    then all report as ``label``."""
    here = _Pos(label, None, None)

    def err(message: str) -> list[Diagnostic]:
        return [Diagnostic(label, None, None, _path_str(path), message)]

    cur = tree.data
    for i, key in enumerate(path):
        last = i == len(path) - 1
        done = path[: i + 1]
        if isinstance(cur, dict):
            key = str(key)
            if last:
                break
            if key not in cur or cur[key] is None:
                cur[key] = {}
                tree.forget(done)
                tree.values[done] = here
                tree.keys[done] = here
            cur = cur[key]
        elif isinstance(cur, list):
            if not isinstance(key, int):
                return err(f"{_path_str(done[:-1]) or 'the recipe'} is a list (expected an item number, not {key!r})")
            if not 0 <= key < len(cur):
                items = f"{len(cur)} item{'s' * (len(cur) != 1)}"
                return err(f"item {key} does not exist ({_path_str(done[:-1])} has {items})")
            if last:
                break
            cur = cur[key]
        else:
            return err(
                f"{_path_str(done[:-1])} is {_describe(cur)}, not a mapping or list (cannot set a key inside it)"
            )
    key = path[-1]
    if isinstance(cur, dict):
        key = str(key)
    tree.forget(path)
    cur[key] = value
    tree.values[path] = here
    tree.keys[path] = here
    if value_tree is not None:
        tree.bad |= value_tree.bad
    return []


def _apply_override(tree: _Tree, text: str) -> list[Diagnostic]:
    """Apply one ``key.path=value`` override; ``value`` is read as a YAML flow value."""
    label = f"--set {text}"
    if "=" not in text:
        return [Diagnostic(label, None, None, "", "expected key.path=value")]
    key, raw = text.split("=", 1)
    key = key.strip()
    parts = key.split(".")
    if not key or any(not p for p in parts):
        message = f"{key!r} is not a key path (expected names joined by '.', e.g. mesh.edge)"
        return [Diagnostic(label, None, None, "", message)]
    path = tuple(int(p) if p.isdigit() else p for p in parts)
    vtree = _Tree(label)
    try:
        node = yaml.compose(raw, Loader=_Loader)
    except yaml.YAMLError as e:
        problem = getattr(e, "problem", None) or str(e)
        return [Diagnostic(label, None, None, key, f"cannot read the value: {problem}")]
    conv = _Converter(vtree, label, located=False)
    try:
        value = None if node is None else conv.convert(node, path)
    except _TooLarge:
        return [Diagnostic(label, None, None, key, "the value is too large")]
    except RecursionError:
        return [Diagnostic(label, None, None, key, "the value is nested too deeply")]
    return conv.diags + _set(tree, path, value, vtree, label)


# --------------------------------------------------------------------------------------------
# Schema building blocks
# --------------------------------------------------------------------------------------------

NAME_PATTERN = r"^[A-Za-z0-9_.-]+$"
MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off", ".glb", ".gltf")

Name = Annotated[str, StringConstraints(pattern=NAME_PATTERN)]
PosFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]
UnitFloat = Annotated[float, Field(ge=0, le=1)]
PosInt = Annotated[int, Field(ge=1)]
Kernel = Literal["gaussian", "smooth", "linear", "constant"]


def _check(field: str, message: str) -> PydanticCustomError:
    """A relation between fields of one model, reported at ``field`` (dotted, relative)."""
    return PydanticCustomError("check", "{message}", {"field": field, "message": message})


def _vec3(v: list[float]) -> list[float]:
    if len(v) != 3:
        raise _check("", f"got {len(v)} numbers (expected 3: [x, y, z])")
    return v


def _nonzero(v: list[float]) -> list[float]:
    if not any(v):
        raise _check("", "got [0, 0, 0] (expected a non-zero direction)")
    return v


def _positive3(v: list[float]) -> list[float]:
    if min(v) <= 0:
        raise _check("", f"got {v} (expected three sizes > 0)")
    return v


Vec3 = Annotated[list[float], AfterValidator(_vec3)]
Direction = Annotated[list[float], AfterValidator(_vec3), AfterValidator(_nonzero)]
Size3 = Annotated[list[float], AfterValidator(_vec3), AfterValidator(_positive3)]


def _not_yet(what: str, issue: int):
    """A key that is reserved for a planned feature: accepted by name, rejected with a clear
    message, and left out of resolved recipes."""

    def reject(v: Any) -> Any:
        message = f"{what} not supported yet (issue {issue})"
        raise PydanticCustomError("not_supported", "{message}", {"message": message})

    return Field(default=None, exclude=True), Annotated[Any, BeforeValidator(reject)]


_TAGS: set[str] = set()  # union tags, stripped from pydantic locs to give user paths


def _tag(key: str) -> str:
    t = f"<{key}>"
    _TAGS.add(t)
    return t


# Error type of each union (no error context: it would make the type unhashable) -> its choices.
_ONE_OF: dict[str, list[str]] = {}


def _one_of(what: str, labels: list[str]) -> str:
    _ONE_OF[f"one_of_{what}"] = labels
    return f"one_of_{what}"


def _keyed(choices: Sequence[tuple[str | tuple[str, ...], type]], default: type | None = None, what: str = "") -> Any:
    """A union picked by which key a mapping has: ``choices`` pairs the trigger key(s) with the
    model. Exactly one choice's keys may appear; with none, ``default`` is used if given. Errors
    come from the chosen model only, so they name the user's keys rather than every branch."""
    triggers: dict[str, str] = {}
    by_type: dict[type, str] = {}
    members = []
    labels = []
    for keys, model in choices:
        keys = (keys,) if isinstance(keys, str) else keys
        tag = _tag(keys[0])
        for k in keys:
            triggers[k] = tag
        labels.append("/".join(keys))
        by_type[model] = tag
        members.append(Annotated[model, Tag(tag)])
    default_tag = by_type.get(default)
    first_tag = next(iter(by_type.values()))

    def pick(v: Any) -> str | None:
        if isinstance(v, BaseModel):  # serialising
            return by_type.get(type(v))
        if not isinstance(v, dict):
            return first_tag  # the model reports "expected a mapping"
        found = {triggers[k] for k in v if k in triggers}
        if len(found) == 1:
            return found.pop()
        return default_tag if not found else None

    return Annotated[
        Union[tuple(members)],  # noqa: UP007 - a runtime-built union
        Discriminator(
            pick,
            custom_error_type=_one_of(what, labels),
            custom_error_message="expected exactly one of: " + ", ".join(labels),
        ),
    ]


class _Model(BaseModel):
    # Strict: a quoted "1" is not a number and 1.0 is not an int; an int is still accepted where a
    # float is expected. Not frozen, so the defaults that depend on other sections can be filled.
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


# --------------------------------------------------------------------------------------------
# Mesh
# --------------------------------------------------------------------------------------------

SHAPES = ("icosphere", "disc", "rectangle", "cylinder", "triangle")


class _Primitive(_Model):
    shape: str  # narrowed to a Literal by each shape; declared here so it is dumped first
    edge: PosFloat = Field(description="target edge length of the initial mesh")

    def _extents(self) -> dict[str, float]:
        """The sizes ``edge`` may not exceed (the limits of growcli.primitives)."""
        raise NotImplementedError

    @model_validator(mode="after")
    def _edge_fits(self):
        for what, size in self._extents().items():
            if self.edge > size:
                raise _check(
                    "edge",
                    f"edge {self.edge:g} is larger than the {self.shape}'s {what} ({size:g}) (expected edge <= {what})",
                )
        return self


class Icosphere(_Primitive):
    shape: Literal["icosphere"]
    radius: PosFloat = 1.0

    def _extents(self):
        return {"diameter": 2 * self.radius}


class Disc(_Primitive):
    shape: Literal["disc"]
    radius: PosFloat = 1.0

    def _extents(self):
        return {"diameter": 2 * self.radius}


class Rectangle(_Primitive):
    shape: Literal["rectangle"]
    width: PosFloat = 1.0
    height: PosFloat = 1.0

    def _extents(self):
        return {"smaller side": min(self.width, self.height)}


class Cylinder(_Primitive):
    """An open tube along +z from z=0 to z=height."""

    shape: Literal["cylinder"]
    radius: PosFloat = 1.0
    height: PosFloat = 1.0

    def _extents(self):
        return {"height": self.height, "diameter": 2 * self.radius}


class Triangle(_Primitive):
    """An equilateral triangle of side ``size``."""

    shape: Literal["triangle"]
    size: PosFloat = 1.0

    def _extents(self):
        return {"size": self.size}


def _recipe_file(v: Any, info: ValidationInfo) -> Path:
    """A file named in a recipe, resolved against the recipe's folder (not checked to exist)."""
    if not isinstance(v, str) or not v:
        raise _check("", f"got {_describe(v)} (expected a file path)")
    return (Path((info.context or {}).get("base_dir", ".")) / v).resolve()


class FileMesh(_Model):
    file: Path = Field(description="mesh file, relative to the recipe's folder")
    edge: PosFloat

    @field_validator("file", mode="before")
    @classmethod
    def _resolve(cls, v: Any, info: ValidationInfo) -> Path:
        p = _recipe_file(v, info)
        if p.suffix.lower() not in MESH_SUFFIXES:
            suffix = p.suffix or "(no suffix)"
            raise _check("", f"unsupported mesh format {suffix!r} (expected one of: {', '.join(MESH_SUFFIXES)})")
        if not p.is_file():
            raise _check("", f"mesh file not found: {p}")
        return p


class _UnknownShape(_Model):
    # Chosen when `shape` is present but not a known shape: reports just that, at mesh.shape.
    model_config = ConfigDict(extra="allow", strict=True)
    shape: Literal[SHAPES]  # type: ignore[valid-type]


def _pick_mesh(v: Any) -> str | None:
    if isinstance(v, BaseModel):  # serialising
        return _tag(getattr(v, "shape", "file"))
    if not isinstance(v, dict):
        return _tag("icosphere")
    if "shape" in v and "file" in v:
        return None
    if "shape" in v:
        return _tag(v["shape"]) if v["shape"] in SHAPES else _tag("shape")
    return _tag("file") if "file" in v else None


Mesh = Annotated[
    Union[
        Annotated[Icosphere, Tag(_tag("icosphere"))],
        Annotated[Disc, Tag(_tag("disc"))],
        Annotated[Rectangle, Tag(_tag("rectangle"))],
        Annotated[Cylinder, Tag(_tag("cylinder"))],
        Annotated[Triangle, Tag(_tag("triangle"))],
        Annotated[FileMesh, Tag(_tag("file"))],
        Annotated[_UnknownShape, Tag(_tag("shape"))],
    ],
    Discriminator(
        _pick_mesh,
        custom_error_type=_one_of("mesh", ["shape", "file"]),
        custom_error_message="expected exactly one of: shape, file",
    ),
]
OPEN_SHAPES = ("disc", "rectangle", "cylinder", "triangle")

# --------------------------------------------------------------------------------------------
# Material, time, solver, remesh, engine-level growth
# --------------------------------------------------------------------------------------------


class Plasticity(_Model):
    threshold: NonNegFloat
    rate: UnitFloat


class Material(_Model):
    young: PosFloat = 1.0
    poisson: Annotated[float, Field(ge=0, lt=0.5)] = 0.3
    thickness: PosFloat = 0.02
    bending: Literal["hinge", "mean_curvature"] = "hinge"
    pressure: float = 0.0
    pressure_mode: Literal["follower", "volume"] = "follower"
    compression_pressure: NonNegFloat = 0.0
    plasticity: Plasticity | None = None
    curvature_plasticity: UnitFloat = 0.0


class FramesEvery(_Model):
    every: PosFloat


class FramesCount(_Model):
    count: PosInt


Frames = _keyed([("every", FramesEvery), ("count", FramesCount)], what="frames")

_STEP_TOL = 1e-9
MAX_STEPS = 1_000_000  # each step is a full solve: more is a typo, and would not fit in memory as frame lists


def _whole(x: float) -> int | None:
    """``x`` as an int if it is one up to rounding noise."""
    n = round(x)
    return n if abs(x - n) <= _STEP_TOL * max(1.0, abs(x)) else None


class Time(_Model):
    duration: PosFloat
    step: PosFloat
    frames: Frames | None = None  # default: one frame at the end

    @model_validator(mode="after")
    def _steps(self):
        # Frame times on the step grid keep the time loop in integer steps: a resumed run and an
        # uninterrupted one write frames at exactly the same steps.
        if self.step > self.duration:
            raise _check(
                "step", f"step {self.step:g} is longer than duration {self.duration:g} (expected step <= duration)"
            )
        n = _whole(self.duration / self.step)
        if n is None:
            raise _check(
                "step",
                f"duration {self.duration:g} is not a whole number of steps of {self.step:g}"
                " (expected duration / step to be an integer)",
            )
        if n > MAX_STEPS:
            raise _check("step", f"duration / step is {n:,} steps, more than {MAX_STEPS:,} (expected a larger step)")
        if self.frames is None:
            self.frames = FramesEvery(every=self.duration)
        if isinstance(self.frames, FramesEvery):
            every = self.frames.every
            if every > self.duration * (1 + _STEP_TOL):
                raise _check(
                    "frames.every",
                    f"every {every:g} is longer than duration {self.duration:g} (expected every <= duration)",
                )
            if _whole(every / self.step) is None:
                raise _check(
                    "frames.every",
                    f"every {every:g} is not a whole number of steps of {self.step:g}"
                    " (expected a multiple of time.step)",
                )
        elif self.frames.count > n:
            raise _check(
                "frames.count",
                f"count {self.frames.count} is more than the {n} steps (expected count <= duration / step)",
            )
        return self

    @property
    def n_steps(self) -> int:
        """Number of growth steps, ``duration / step``."""
        return round(self.duration / self.step)

    def frame_steps(self) -> tuple[int, ...]:
        """Step numbers (1-based, after that step) at which frames 1, 2, … are written."""
        n = self.n_steps
        if isinstance(self.frames, FramesCount):
            c = self.frames.count
            return tuple((2 * k * n + c) // (2 * c) for k in range(1, c + 1))  # nearest step, exact
        m = round(self.frames.every / self.step)
        return tuple(range(m, n + 1, m))

    def frame_times(self) -> tuple[float, ...]:
        return tuple(s * self.step for s in self.frame_steps())


class Solver(_Model):
    method: Literal["lbfgs", "ncg"] = "lbfgs"
    tolerance: PosFloat = 1e-9
    force_tolerance: PosFloat = 1e-6
    max_iterations: PosInt = 500
    substeps: PosInt = 4
    perturbation: NonNegFloat = 1e-6


class Remesh(_Model):
    enabled: bool = True
    edge: PosFloat | None = None  # default: mesh.edge
    # Split above split_ratio·edge, collapse below collapse_ratio·edge; 1 in between keeps the
    # target inside the accepted band (so split_ratio > collapse_ratio always holds).
    split_ratio: Annotated[float, Field(gt=1)] = 4 / 3
    # 0.6, not Botsch & Kobbelt's 0.8: the halves of a split edge (2/3 h) must not be collapse
    # candidates, or splits and collapses undo each other and every collapse strains the rest state.
    collapse_ratio: Annotated[float, Field(gt=0, lt=1)] = 0.6
    every: PosInt = 1


class UniformGrowth(_Model):
    uniform: PosFloat


class TensorGrowth(_Model):
    d1: PosFloat
    d2: PosFloat
    angle: float = 0.0


Growth = _keyed(
    [("uniform", UniformGrowth), (("d1", "d2", "angle"), TensorGrowth)], default=TensorGrowth, what="growth"
)

# --------------------------------------------------------------------------------------------
# Selectors and regions
# --------------------------------------------------------------------------------------------


class PointSel(_Model):
    point: Vec3


class ApexSel(_Model):
    apex: Direction


class VertexSel(_Model):
    vertex: Annotated[int, Field(ge=0)]


_SELECTORS = [("point", PointSel), ("apex", ApexSel), ("vertex", VertexSel)]
Selector = _keyed(_SELECTORS, what="selector")


class AllRegion(_Model):
    all: bool

    @model_validator(mode="after")
    def _true(self):
        if not self.all:
            raise _check("all", "all: false selects nothing (expected true)")
        return self


class BoundaryBand(_Model):
    within: PosFloat


class BoundaryRegion(_Model):
    boundary: BoundaryBand


class HeightBand(_Model):
    axis: Direction = [0.0, 0.0, 1.0]
    min: float | None = None
    max: float | None = None

    @model_validator(mode="after")
    def _order(self):
        if self.min is None and self.max is None:
            raise _check("", "a height band needs min, max or both")
        if self.min is not None and self.max is not None and self.min >= self.max:
            raise _check("max", f"max {self.max:g} is not above min {self.min:g} (expected min < max)")
        return self


class HeightRegion(_Model):
    height: HeightBand


class SectorBand(_Model):
    axis: Direction = [0.0, 0.0, 1.0]
    center: float = 0.0
    width: Annotated[float, Field(gt=0, le=360)]
    repeat: PosInt = 1


class SectorRegion(_Model):
    sector: SectorBand


class Ball(_Model):
    center: Vec3
    radius: PosFloat


class SphereRegion(_Model):
    sphere: Ball


class Box(_Model):
    center: Vec3
    size: Size3


class BoxRegion(_Model):
    box: Box


class VerticesRegion(_Model):
    vertices: Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=1)]


class Near(_Model):
    at: Selector
    radius: PosFloat


class NearRegion(_Model):
    near: Near


TEXTURE_CHANNELS = ("r", "g", "b", "a")


def _size2(v: Any) -> Any:
    # one number: the same size along both texture directions
    return [v, v] if isinstance(v, (int, float)) and not isinstance(v, bool) else v


def _pair_positive(v: list[float]) -> list[float]:
    if min(v) <= 0:
        raise _check("", f"got {v} (expected sizes > 0)")
    return v


class ImageProjection(_Model):
    """An image and how surface points find their texel: shared by textures and mask regions
    (growcli/textures.py)."""

    file: Path = Field(description="image file, relative to the recipe's folder")
    projection: Literal["planar", "cylindrical", "spherical", "uv"] = "planar"
    axis: Direction = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    center: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    size: Annotated[
        list[float], BeforeValidator(_size2), Field(min_length=2, max_length=2), AfterValidator(_pair_positive)
    ] = Field(default_factory=lambda: [1.0, 1.0])
    offset: Annotated[list[float], Field(min_length=2, max_length=2)] = Field(default_factory=lambda: [0.0, 0.0])
    wrap: Literal["repeat", "clamp"] = "repeat"

    @field_validator("file", mode="before")
    @classmethod
    def _resolve(cls, v: Any, info: ValidationInfo) -> Path:
        p = _recipe_file(v, info)
        if not p.is_file():
            raise _check("", f"texture file not found: {p}")
        return p


class MaskImage(ImageProjection):
    channel: Literal[TEXTURE_CHANNELS] = "r"  # type: ignore[valid-type]
    threshold: UnitFloat | None = None  # None: a soft mask (the channel value); else 1 where value >= threshold


class MaskRegion(_Model):
    mask: MaskImage


_REGIONS = [
    ("all", AllRegion),
    ("boundary", BoundaryRegion),
    ("height", HeightRegion),
    ("sector", SectorRegion),
    ("sphere", SphereRegion),
    ("box", BoxRegion),
    ("vertices", VerticesRegion),
    ("near", NearRegion),
    ("mask", MaskRegion),
]
Region = _keyed(_REGIONS, what="region")
Select = _keyed(_SELECTORS + _REGIONS, what="selection")

# --------------------------------------------------------------------------------------------
# Tools
# --------------------------------------------------------------------------------------------


class Window(_Model):
    start: NonNegFloat = 0.0
    duration: PosFloat | None = None  # None: until the end of the run


class Keys(_Model):
    keys: Annotated[list[Annotated[list[float], Field(min_length=2, max_length=2)]], Field(min_length=1)]
    interpolation: Literal["linear", "smooth", "step"] = "linear"

    @model_validator(mode="after")
    def _keys(self):
        for i, (t, v) in enumerate(self.keys):
            if t < 0:
                raise _check(f"keys.{i}", f"time {t:g} is negative (expected >= 0)")
            if not 0 <= v <= 1:
                raise _check(f"keys.{i}", f"intensity {v:g} is outside [0, 1]")
            if i and t <= self.keys[i - 1][0]:
                before = self.keys[i - 1][0]
                raise _check(f"keys.{i}", f"time {t:g} does not come after {before:g} (expected increasing times)")
        return self


Activation = _keyed([("keys", Keys), (("start", "duration"), Window)], default=Window, what="activation")


class _Tool(_Model):
    name: Name
    enabled: bool = True  # a disabled tool waits for a `start` event
    activation: Activation = Field(default_factory=Window)


class Spot(_Tool):
    at: Selector
    radius: PosFloat
    kernel: Kernel = "gaussian"
    growth: TensorGrowth
    twist: float = 0.0
    # None: `angle` from the radial direction (geodesic polar frame); a direction: from that world
    # direction projected into each tangent plane (a spot that is not symmetric about its anchor)
    frame: Direction | None = None

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        # the default frame is left out of resolved recipes (they stay as they were before frames)
        out = handler(self)
        if self.frame is None and isinstance(out, dict):
            out.pop("frame", None)
        return out


class Normalize(_Model):
    factor: NonNegFloat = 1.0


class Around(_Model):
    apex: Direction
    distance: PosFloat
    arc: Annotated[float, Field(gt=0, le=360)] = 360.0
    heading: float = 0.0
    plane: Literal["normal", "vertical"] = "normal"


class Curve(_Tool):
    points: Annotated[list[Selector], Field(min_length=2)] | None = None
    around: Around | None = None
    closed: bool | None = None  # default: False for points, arc == 360 for around
    radius: PosFloat
    kernel: Kernel = "gaussian"
    d_tangent: PosFloat = 1.0
    d_normal: PosFloat = 1.0
    normalize: Normalize | None = None
    intensity: Annotated[list[UnitFloat], Field(min_length=1)] | None = None
    time_offset: Annotated[list[float], Field(min_length=1)] | None = None
    pace: Annotated[list[PosFloat], Field(min_length=1)] | None = None

    @model_validator(mode="after")
    def _shape(self):
        if (self.points is None) == (self.around is None):
            raise _check("", "a curve needs exactly one of: points, around")
        if self.around is not None:
            full = self.around.arc == 360
            if self.closed is not None and self.closed != full:
                raise _check(
                    "closed",
                    f"closed: {str(self.closed).lower()} contradicts around.arc {self.around.arc:g}"
                    " (an arc closes only at 360; remove closed)",
                )
            self.closed = full
        elif self.closed is None:
            self.closed = False
        return self


def _channel_shorthand(v: Any) -> Any:
    # `d1: r` is short for `d1: {channel: r}` (the value's default range)
    return {"channel": v} if isinstance(v, str) else v


class TextureChannel(_Model):
    channel: Literal[TEXTURE_CHANNELS]  # type: ignore[valid-type]
    range: Annotated[list[float], Field(min_length=2, max_length=2)] | None = None  # None: the value's default


TexChannel = Annotated[TextureChannel, BeforeValidator(_channel_shorthand)]


class TextureChannels(_Model):
    d1: TexChannel | None = None
    d2: TexChannel | None = None
    angle: TexChannel | None = None
    intensity: TexChannel | None = None

    @model_validator(mode="after")
    def _ranges(self):
        names = [k for k in ("d1", "d2", "angle", "intensity") if getattr(self, k) is not None]
        if not names:
            raise _check("", "a texture needs at least one of: d1, d2, angle, intensity")
        for k in ("d1", "d2"):
            ch = getattr(self, k)
            if ch is not None and ch.range is not None and min(ch.range) <= 0:
                raise _check(f"{k}.range", f"got {ch.range} (expected expansion factors > 0)")
        ch = self.intensity
        if ch is not None and ch.range is not None and not all(0 <= x <= 1 for x in ch.range):
            raise _check("intensity.range", f"got {ch.range} (expected intensities in [0, 1])")
        return self


class Texture(ImageProjection):
    channels: TextureChannels


def _expression(v: Any) -> Any:
    # a number is a constant expression (handy with --set); the text is kept as written
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return repr(v)
    return v


def _parsed(v: str) -> str:
    try:
        expr.parse(v)
    except expr.ExprError as e:
        raise _check("", e.oneline()) from None
    return v


Expression = Annotated[str, BeforeValidator(_expression), AfterValidator(_parsed)]
FIELD_VALUES = ("d1", "d2", "angle", "intensity", "time_offset", "pace")


class Procedural(_Model):
    """Per-vertex values as expressions of the material position, distance and time (growcli/procedural.py)."""

    d1: Expression | None = None
    d2: Expression | None = None
    angle: Expression | None = None
    intensity: Expression | None = None
    time_offset: Expression | None = None
    pace: Expression | None = None
    source: Selector | None = None  # where d (geodesic distance) is measured from
    center: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    axis: Direction = Field(default_factory=lambda: [0.0, 0.0, 1.0])

    def expressions(self) -> dict[str, str]:
        """The values given, ``{value: text}`` in :data:`FIELD_VALUES` order."""
        return {k: getattr(self, k) for k in FIELD_VALUES if getattr(self, k) is not None}

    @model_validator(mode="after")
    def _uses(self):
        given = self.expressions()
        if not given:
            raise _check("", f"a field needs at least one of: {', '.join(FIELD_VALUES)}")
        for k, text in given.items():
            ex = expr.parse(text)
            if "d" in ex.names and self.source is None:
                raise _check(k, "uses d, the geodesic distance from source, but there is no source"
                                " (add source: a selector, e.g. {apex: [0, 0, 1]})")
            if k in ("time_offset", "pace") and "t" in ex.names:
                raise _check(k, f"{k} may not depend on t (it sets when each vertex grows)")
            if ex.constant:  # the same everywhere: check its value now
                try:
                    value = float(expr.evaluate(ex, {}, 1)[0])
                except expr.ExprError as e:
                    raise _check(k, e.oneline()) from None
                if k in ("d1", "d2", "pace") and value <= 0:
                    raise _check(k, f"{text!r} is {value:g} (expected > 0)")
        return self


class PaintedPoint(_Model):
    """Values painted at one surface point, spread over the surface by :class:`Interpolate`."""

    at: Selector
    d1: PosFloat | None = None
    d2: PosFloat | None = None
    angle: float | None = None  # degrees from the painted frame; 0 when d1, d2 are given without it
    intensity: UnitFloat | None = None

    @model_validator(mode="after")
    def _values(self):
        if (self.d1 is None) != (self.d2 is None):
            raise _check("d2" if self.d2 is None else "d1", "d1 and d2 are painted together (give both)")
        if self.d1 is None and self.angle is not None:
            raise _check("angle", "an angle needs d1 and d2 (the tensor it orients)")
        if self.d1 is None and self.intensity is None:
            raise _check("", "a painted point needs d1 and d2, intensity, or both")
        if self.d1 is not None and self.angle is None:
            self.angle = 0.0
        return self

    def painted(self) -> tuple[str, ...]:
        """The values this point paints, among ``d1, d2, angle, intensity``."""
        tensor = ("d1", "d2", "angle") if self.d1 is not None else ()
        return tensor + (("intensity",) if self.intensity is not None else ())


class Interpolate(_Model):
    """Sparse painted values spread by harmonic (Laplace) interpolation (growcli/painting.py)."""

    points: Annotated[list[PaintedPoint], Field(min_length=1)]

    @model_validator(mode="after")
    def _same_values(self):
        first = self.points[0].painted()
        for i, p in enumerate(self.points[1:], 1):
            if p.painted() != first:
                raise _check(f"points.{i}", f"paints {', '.join(p.painted())} but points.0 paints {', '.join(first)} "
                             "(every point paints the same values)")
        return self

    def painted(self) -> tuple[str, ...]:
        return self.points[0].painted()


class Surface(_Tool):
    region: Region
    growth: TensorGrowth | None = None
    intensity: UnitFloat = 1.0
    time_offset: float = 0.0
    pace: PosFloat | None = None  # None: no end
    rigid: bool = False
    stiffness: PosFloat = 1.0
    texture: Texture | None = None  # per-vertex values painted from an image (growcli/textures.py)
    field: Procedural | None = None  # per-vertex values from expressions (growcli/procedural.py)
    interpolate: Interpolate | None = None  # sparse painted values, spread by Laplace interpolation

    @model_validator(mode="after")
    def _growth(self):
        if self.rigid and self.growth is not None:
            raise _check("growth", "a rigid surface does not grow (remove growth or rigid)")
        if self.rigid and self.texture is not None:
            raise _check("texture", "a rigid surface does not grow (remove texture or rigid)")
        if self.rigid and self.interpolate is not None:
            raise _check("interpolate", "a rigid surface does not grow (remove interpolate or rigid)")
        if self.rigid and self.field is not None:
            raise _check("field", "a rigid surface does not grow (remove field or rigid)")
        mapped = () if self.texture is None else tuple(
            k for k in ("d1", "d2", "angle", "intensity") if getattr(self.texture.channels, k) is not None)
        spread = () if self.interpolate is None else self.interpolate.painted()
        both = [k for k in mapped if k in spread]
        if both:
            raise _check("interpolate", f"the texture and interpolate both paint {', '.join(both)} (keep one source "
                         "per value)")
        computed = () if self.field is None else tuple(self.field.expressions())
        for k in computed:
            if k in mapped + spread:
                source = "the texture" if k in mapped else "interpolate"
                raise _check(f"field.{k}", f"{source} and field both paint {k} (keep one source per value)")
        painted = {"d1", "d2"} <= set(mapped + spread + computed)
        if not self.rigid and self.growth is None and not painted:
            raise _check("growth", "missing required key 'growth' (a surface that is not rigid needs growth)")
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        # an absent texture is left out of resolved recipes (they stay as they were before textures)
        out = handler(self)
        if isinstance(out, dict):
            for key in ("texture", "interpolate", "field"):
                if getattr(self, key) is None:
                    out.pop(key, None)
        return out


class SpotTool(_Model):
    spot: Spot


class CurveTool(_Model):
    curve: Curve


class SurfaceTool(_Model):
    surface: Surface


Tool = _keyed([("spot", SpotTool), ("curve", CurveTool), ("surface", SurfaceTool)], what="tool")


def tool_body(entry: SpotTool | CurveTool | SurfaceTool) -> Spot | Curve | Surface:
    """The tool inside a ``tools`` entry."""
    return getattr(entry, tool_kind(entry))


def tool_kind(entry: SpotTool | CurveTool | SurfaceTool) -> str:
    return {SpotTool: "spot", CurveTool: "curve", SurfaceTool: "surface"}[type(entry)]


# --------------------------------------------------------------------------------------------
# Constraints, colliders, contact, events, limits, output
# --------------------------------------------------------------------------------------------


class Pin(_Model):
    select: Select


class PlaneAttach(_Model):
    select: Select
    normal: Direction


class LineAttach(_Model):
    select: Select
    direction: Direction


class PinConstraint(_Model):
    pin: Pin


class PlaneConstraint(_Model):
    plane: PlaneAttach


class LineConstraint(_Model):
    line: LineAttach


Constraint = _keyed([("pin", PinConstraint), ("plane", PlaneConstraint), ("line", LineConstraint)], what="constraint")


class HalfSpace(_Model):
    point: Vec3
    normal: Direction


class Capsule(_Model):
    a: Vec3
    b: Vec3
    radius: PosFloat


class PlaneCollider(_Model):
    plane: HalfSpace


class SphereCollider(_Model):
    sphere: Ball


class BoxCollider(_Model):
    box: Box


class CapsuleCollider(_Model):
    capsule: Capsule


Collider = _keyed(
    [("plane", PlaneCollider), ("sphere", SphereCollider), ("box", BoxCollider), ("capsule", CapsuleCollider)],
    what="collider",
)


class Contact(_Model):
    """Self-contact: folds repel instead of passing through each other."""

    enabled: bool = False
    distance: PosFloat | None = None  # default: half of mesh.edge
    stiffness: PosFloat = 10.0  # relative to young · thickness / edge
    rings: Annotated[int, Field(ge=0)] = 3


class Split(_Model):
    tool: Name
    into: Annotated[int, Field(ge=2)]
    spread: PosFloat


class ToolRef(_Model):
    tool: Name


class SplitEvent(_Model):
    at: NonNegFloat
    split: Split


class StopEvent(_Model):
    at: NonNegFloat
    stop: ToolRef


class StartEvent(_Model):
    at: NonNegFloat
    start: ToolRef


Event = _keyed([("split", SplitEvent), ("stop", StopEvent), ("start", StartEvent)], what="event")


def event_action(ev: SplitEvent | StopEvent | StartEvent) -> str:
    return {SplitEvent: "split", StopEvent: "stop", StartEvent: "start"}[type(ev)]


class Limits(_Model):
    max_vertices: PosInt = 200_000
    max_seconds: PosFloat = 3600.0


FORMATS = ("ply", "obj", "glb", "stl")
ATTRIBUTE_FORMATS = ("ply", "glb")


class Preview(_Model):
    enabled: bool = True
    format: Literal["png", "exr"] = "png"
    size: Annotated[int, Field(ge=16, le=8192)] = 512
    every_frame: bool = False


def _pick_preview(v: Any) -> str | None:
    if isinstance(v, bool):
        return _tag("bool")
    return _tag("preview") if isinstance(v, (dict, Preview)) else None


class Output(_Model):
    formats: Annotated[list[Literal[FORMATS]], Field(min_length=1)] = ["ply"]  # type: ignore[valid-type]
    attributes: list[Literal["growth", "strain", "age", "rest_ratio"]] = []
    lod: list[Annotated[float, Field(gt=0, lt=1)]] = []
    preview: Annotated[
        Union[Annotated[bool, Tag(_tag("bool"))], Annotated[Preview, Tag(_tag("preview"))]],
        Discriminator(
            _pick_preview,
            custom_error_type=_one_of("preview", []),
            custom_error_message="expected true, false or a mapping",
        ),
    ] = Field(default_factory=lambda: Preview(enabled=False))

    @model_validator(mode="after")
    def _lists(self):
        if isinstance(self.preview, bool):  # shorthand: `preview: true` is `preview: {}`
            self.preview = Preview(enabled=self.preview)
        for name in ("formats", "attributes", "lod"):
            items = getattr(self, name)
            for j, x in enumerate(items):
                if x in items[:j]:
                    raise _check(f"{name}.{j}", f"{x!r} is listed twice (expected each value once)")
        if self.attributes and not set(self.formats) & set(ATTRIBUTE_FORMATS):
            raise _check(
                "attributes",
                f"attributes are written only to {' and '.join(ATTRIBUTE_FORMATS)}"
                f" (formats has {', '.join(self.formats)})",
            )
        return self


# --------------------------------------------------------------------------------------------
# Rules (issue 5): L-system-like productions acting on spots; semantics in growcli/rules.py
# --------------------------------------------------------------------------------------------


class Bounds(_Model):
    """A condition ``min <= value <= max`` (either side optional, not both)."""

    min: float | None = None
    max: float | None = None

    @model_validator(mode="after")
    def _order(self):
        if self.min is None and self.max is None:
            raise _check("", "a condition needs min, max or both")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise _check("max", f"max {self.max:g} is below min {self.min:g} (expected min <= max)")
        return self


class RuleSplit(_Model):
    into: Annotated[int, Field(ge=2, le=16)]
    angle: Annotated[float, Field(gt=0, le=180)] | None = None  # None: 360 / into, evenly around
    spread: PosFloat
    divergence: float | None = None  # None: a random phase from the tool's stream

    @model_validator(mode="after")
    def _fits(self):
        if self.angle is not None and self.angle * self.into > 360 * (1 + 1e-9):
            raise _check("angle", f"{self.into} children {self.angle:g} deg apart go past a full turn"
                                  f" (expected angle <= {360 / self.into:g})")
        return self


class RuleSpawn(_Model):
    name: Name = "leaf"
    distance: PosFloat
    arc: Annotated[float, Field(gt=0, le=360)] = 180.0
    heading: float = 0.0
    divergence: float = 0.0
    plane: Literal["normal", "vertical"] = "normal"
    radius: PosFloat
    kernel: Kernel = "gaussian"
    d_tangent: PosFloat = 1.0
    d_normal: PosFloat = 1.0
    normalize: Normalize | None = None
    duration: PosFloat | None = None  # None: the leaf curve grows until the end of the run


class RuleSet(_Model):
    growth: TensorGrowth | None = None
    radius: PosFloat | None = None
    twist: float | None = None
    symbol: Name | None = None

    @model_validator(mode="after")
    def _some(self):
        if self.growth is None and self.radius is None and self.twist is None and self.symbol is None:
            raise _check("", "set needs at least one of: growth, radius, twist, symbol")
        return self


RULE_ACTIONS = ("split", "spawn", "stop", "set")


class Production(_Model):
    match: Name
    age: Bounds | None = None
    time: Bounds | None = None
    depth: Bounds | None = None
    height: HeightBand | None = None
    tools: Bounds | None = None
    weight: PosFloat = 1.0
    split: RuleSplit | None = None
    spawn: RuleSpawn | None = None
    stop: Literal[True] | None = None
    set: RuleSet | None = None

    @model_validator(mode="after")
    def _one_action(self):
        given = [a for a in RULE_ACTIONS if getattr(self, a) is not None]
        if len(given) != 1:
            has = f" (has: {', '.join(given)})" if given else ""
            raise _check("", f"a production needs exactly one action: {', '.join(RULE_ACTIONS)}{has}")
        return self

    @property
    def action(self) -> str:
        return next(a for a in RULE_ACTIONS if getattr(self, a) is not None)


class RuleLimits(_Model):
    max_depth: Annotated[int, Field(ge=0)] = 6
    max_tools: PosInt = 64
    on_limit: Literal["stop", "prune"] = "stop"


class Rules(_Model):
    limits: RuleLimits = Field(default_factory=RuleLimits)
    productions: Annotated[list[Production], Field(min_length=1)]



class Recipe(_Model):
    """A validated recipe. Built by :func:`load_recipe`, which also sets ``source`` and
    ``sha256``; :meth:`resolved` gives every value with defaults filled in."""

    name: Name
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    description: str | None = None
    mesh: Mesh
    material: Material = Field(default_factory=Material)
    time: Time
    solver: Solver = Field(default_factory=Solver)
    remesh: Remesh = Field(default_factory=Remesh)
    growth: Growth | None = None
    tools: list[Tool] = []
    constraints: list[Constraint] = []
    colliders: list[Collider] = []
    contact: Contact = Field(default_factory=Contact)
    events: list[Event] = []
    rules: Rules | None = None
    limits: Limits = Field(default_factory=Limits)
    output: Output = Field(default_factory=Output)

    _source: Path | None = PrivateAttr(default=None)
    _sha256: str | None = PrivateAttr(default=None)
    _overrides: tuple[str, ...] = PrivateAttr(default=())

    @model_validator(mode="after")
    def _defaults(self):
        if self.remesh.edge is None:
            self.remesh.edge = self.mesh.edge
        if self.contact.distance is None:
            self.contact.distance = 0.5 * self.mesh.edge
        return self

    @property
    def source(self) -> Path | None:
        """The recipe file this was loaded from."""
        return self._source

    @property
    def sha256(self) -> str | None:
        """SHA-256 of the recipe file's bytes (overrides not included: see ``overrides``)."""
        return self._sha256

    @property
    def overrides(self) -> tuple[str, ...]:
        """The ``--set`` overrides applied, in order (``--seed N`` appears as ``seed=N``)."""
        return self._overrides

    def resolved(self) -> dict[str, Any]:
        """Every parameter, defaults filled in, as JSON-ready data (for the manifest). It
        validates back to an equal recipe."""
        return self.model_dump(mode="json")

    def tool_names(self) -> list[str]:
        return [tool_body(t).name for t in self.tools]


# --------------------------------------------------------------------------------------------
# Pydantic errors → diagnostics
# --------------------------------------------------------------------------------------------

_YAML11_BOOLS = {"yes", "no", "on", "off", "y", "n"}
_NUMBER_RE = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _describe(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return f"the integer {v}"
    if isinstance(v, float):
        return f"the number {v:g}"
    if isinstance(v, str):
        s = v if len(v) <= 40 else v[:37] + "..."
        return f"the string {s!r}" if v else "an empty string"
    if isinstance(v, list):
        return f"a list of {len(v)} item{'s' * (len(v) != 1)}"
    if isinstance(v, dict):
        return "a mapping"
    return type(v).__name__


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
        if isinstance(el, str) and el in _TAGS:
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


def _did_you_mean(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f"did you mean {close[0]!r}? " if close else ""


def _message(err: dict) -> tuple[str, str]:
    """(message, position kind) for one pydantic error."""
    typ, ctx, v = err["type"], err.get("ctx") or {}, err.get("input")
    loc = err["loc"]
    got = _describe(v)
    if typ == "missing":
        return f"missing required key {loc[-1]!r}", "missing"
    if typ == "extra_forbidden":
        if loc[-1] == "<<":
            return "YAML merge keys (<<) are not supported (write the keys out)", "key"
        allowed = _fields_at(loc[:-1])
        hint = _did_you_mean(str(loc[-1]), allowed)
        return f"unknown key {loc[-1]!r} ({hint}expected one of: {', '.join(allowed)})", "key"
    if typ in _ONE_OF:
        choices = _ONE_OF[typ]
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
            if hint := _did_you_mean(str(k), flat):
                return f"unknown key {k!r} here ({hint}{expected})", "value"
        has = f" (has: {', '.join(map(str, v))})" if v else ""
        return f"needs exactly one of: {', '.join(choices)}{has}", "value"
    if typ in ("check", "not_supported"):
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
    if typ == "literal_error":
        return f"got {got} (expected {ctx['expected']})", "value"
    bounds = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}
    if typ in bounds:
        bound = next(iter(ctx.values()))
        return f"got {got} (expected {bounds[typ]} {bound:g})", "value"
    if typ == "too_short":
        n = ctx.get("actual_length")
        return f"got {n} item{'s' * (n != 1)} (expected at least {ctx.get('min_length')})", "value"
    if typ == "too_long":
        return f"got {ctx.get('actual_length')} items (expected at most {ctx.get('max_length')})", "value"
    if typ == "string_pattern_mismatch" and ctx.get("pattern") == NAME_PATTERN:
        return f"got {got} (expected letters, digits, '_', '.' and '-' only)", "value"
    return err["msg"], "value"


def _to_diagnostics(e: ValidationError, tree: _Tree) -> list[Diagnostic]:
    out = []
    for err in e.errors(include_url=False):
        path = tuple(p for p in err["loc"] if not (isinstance(p, str) and p in _TAGS))
        if err["type"] == "check" and err["ctx"]["field"]:
            path += tuple(int(p) if p.isdigit() else p for p in err["ctx"]["field"].split("."))
        if any(path[: len(b)] == b for b in tree.bad):
            continue  # its value was already reported by the YAML layer
        msg, kind = _message(err)
        out.append(tree.diag(path, msg, kind))
    return out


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


def _cross_checks(tree: _Tree, ctx: dict) -> list[Diagnostic]:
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
        if kind not in ("spot", "curve", "surface") or not isinstance(body, dict):
            continue
        if not isinstance(body.get("name"), str):
            continue
        name, npath = body["name"], ("tools", i, kind, "name")
        if name in first:
            out.append(tree.diag(npath, f"duplicate tool name {name!r} (first used at {where(first[name])})"))
            continue
        first[name], kinds[name] = npath, kind
        typed = _typed(Tool, entry, ctx)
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
        if time is not None and ev.at > time.duration * (1 + _STEP_TOL):
            message = f"at {ev.at:g} is after the end of the run (expected 0 <= at <= duration {time.duration:g})"
            out.append(tree.diag(("events", i, "at"), message))
        name = body.tool
        if name not in alive:
            if name in gone:
                out.append(tree.diag(tpath, f"tool {name!r} no longer exists at t={ev.at:g}: {gone[name]}"))
            else:
                known = ", ".join(alive) or "none"
                message = f"unknown tool {name!r} ({_did_you_mean(name, alive)}tools at t={ev.at:g}: {known})"
                out.append(tree.diag(tpath, message))
            continue
        if action != "split":
            continue
        if alive[name] != "spot":
            out.append(tree.diag(tpath, f"only spots can split, and {name!r} is a {alive[name]}"))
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


def _rule_checks(tree: _Tree, data: dict, kinds: dict[str, str], typed_tools: dict[str, Any], ctx: dict) -> list[Diagnostic]:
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
            out.append(tree.diag(mpath, f"unknown symbol {p.match!r} ({_did_you_mean(p.match, symbols)}"
                                        f"symbols are spot names and set.symbol values: {known})"))
        spot = typed_tools.get(p.match)
        if p.split is not None and isinstance(spot, Spot) and p.split.spread > spot.radius:
            message = (f"spread {p.split.spread:g} is larger than the radius of {p.match!r} ({spot.radius:g})"
                       " (expected spread <= radius)")
            out.append(tree.diag(("rules", "productions", i, "split", "spread"), message))
    return out


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------


def _validate(tree: _Tree, base_dir: Path) -> tuple[Recipe | None, list[Diagnostic]]:
    ctx = {"base_dir": base_dir}
    diags: list[Diagnostic] = []
    recipe = None
    try:
        recipe = Recipe.model_validate(tree.data, context=ctx)
    except ValidationError as e:
        diags += _to_diagnostics(e, tree)
    diags += _cross_checks(tree, ctx)
    return recipe, diags


def _ordered(diags: list[Diagnostic], file: str, labels: Sequence[str]) -> list[Diagnostic]:
    """File diagnostics by position, then those of each override in the order given."""
    rank = {label: i + 1 for i, label in enumerate(labels)}
    unique = dict.fromkeys(diags)
    return sorted(unique, key=lambda d: (rank.get(d.file, 0), d.line or 0, d.col or 0))


def load_recipe(path: str | Path, overrides: Sequence[str] = (), seed: int | None = None) -> Recipe:
    """Read, override and validate a recipe.

    Parameters
    ----------
    path : the recipe file; relative mesh paths inside it are relative to its folder.
    overrides : ``"key.path=value"`` strings, applied in order; ``value`` is a YAML flow value
        (``0.05``, ``[ply, obj]``, ``{every: 0.5}``). List items are addressed by number
        (``tools.0.spot.radius``).
    seed : replaces ``seed`` after the overrides (the ``--seed`` option).

    Raises
    ------
    RecipeError
        with every problem found, each with file, line, column and field path.
    """
    path = Path(path)
    label = str(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise RecipeError([Diagnostic(label, None, None, "", f"cannot read the recipe: {e.strerror or e}")]) from None
    tree, diags = _parse(raw, label)
    if tree is None:
        raise RecipeError(diags)
    applied = list(overrides)
    labels = [f"--set {text}" for text in overrides]
    for text in overrides:
        diags += _apply_override(tree, text)
    if seed is not None:
        labels.append(f"--seed {seed}")
        diags += _set(tree, ("seed",), seed, None, labels[-1])
        applied.append(f"seed={seed}")
    sweep = _take_sweep(tree)  # read by growcli batch only (load_family); checked here
    recipe, more = _validate(tree, path.parent)
    diags += more
    if sweep is not _NO_SWEEP and not diags:
        diags += _sweep_blocks(tree, sweep)[1]
    if diags:
        raise RecipeError(_ordered(diags, label, labels))
    assert recipe is not None
    recipe._source = path
    recipe._sha256 = hashlib.sha256(raw).hexdigest()
    recipe._overrides = tuple(applied)
    return recipe


# --------------------------------------------------------------------------------------------
# Sweeps (``growcli batch``): the ``sweep:`` section
# --------------------------------------------------------------------------------------------
#
# ``sweep:`` is read by ``growcli batch`` only (``growcli run`` grows the recipe without it, and
# ``growcli validate`` checks it). It has up to three blocks, combined as a cartesian product
# (grid x list x random, in that order, the last one varying fastest):
#
#   grid:   {field.path: [v1, v2, ...], ...}        every combination of the lists
#   list:   [{field.path: v, ...}, ...]              explicit parameter sets
#   random: {samples: N, seed: S, fields: {field.path: {uniform|loguniform: [lo, hi]
#            | integers: [lo, hi] | choice: [v1, ...]}}}
#
# Field paths are those of ``--set``; each value is validated like an override, and reported at
# the line of the sweep entry that gave it.

SWEEP_BLOCKS = ("grid", "list", "random")
SWEEP_DISTRIBUTIONS = ("uniform", "loguniform", "integers", "choice")
MAX_SWEEP_POINTS = 100_000
_NOT_SWEPT = {
    "name": "the name sets the batch folder (expected a field that changes the shape)",
    "seed": "seeds are set per variant (use --variants N and --seed)",
    "sweep": "a sweep cannot sweep itself",
}


@dataclass(frozen=True)
class _Assign:
    target: tuple  # field path in the recipe
    value: Any
    src: tuple  # path of the value inside the recipe tree (under ``sweep``), for positions
    copy_children: bool = True


@dataclass(frozen=True)
class SweepPoint:
    """One combination of swept values: ``values`` pairs dotted field paths with values."""

    assigns: tuple[_Assign, ...] = ()

    @property
    def values(self) -> tuple[tuple[str, Any], ...]:
        return tuple((_path_str(a.target), a.value) for a in self.assigns)

    def overrides(self) -> list[str]:
        """The point as ``--set`` texts (JSON values are YAML flow values)."""
        return [f"{p}={json.dumps(v, ensure_ascii=False)}" for p, v in self.values]


def _take_sweep(tree: _Tree) -> Any:
    """Remove and return the raw ``sweep`` section (``_NO_SWEEP`` when there is none)."""
    if isinstance(tree.data, dict) and "sweep" in tree.data:
        return tree.data.pop("sweep")
    return _NO_SWEEP


_NO_SWEEP = object()


def _sweep_path(tree: _Tree, key: Any, kpath: tuple) -> tuple[tuple | None, list[Diagnostic]]:
    """A sweep key (``mesh.edge``) as a field path, or a diagnostic at the key."""
    text = str(key).strip()
    parts = text.split(".")
    if not text or any(not p for p in parts):
        message = f"{text!r} is not a key path (expected names joined by '.', e.g. mesh.edge)"
        return None, [tree.diag(kpath, message, "key")]
    path = tuple(int(p) if p.isdigit() else p for p in parts)
    if path[0] in _NOT_SWEPT:
        return None, [tree.diag(kpath, f"{text!r} cannot be swept: {_NOT_SWEPT[path[0]]}", "key")]
    return path, []


def _sweep_blocks(tree: _Tree, raw: Any) -> tuple[list[list[tuple[_Assign, ...]]], list[Diagnostic]]:
    """The sweep's blocks as lists of partial points (one list per block, in block order)."""
    import numpy as np  # only sweeps need it

    diags: list[Diagnostic] = []
    S = ("sweep",)
    if raw is None:
        return [], []
    if not isinstance(raw, dict):
        message = f"got {_describe(raw)} (expected a mapping with any of: {', '.join(SWEEP_BLOCKS)})"
        return [], [tree.diag(S, message)]
    for k in raw:
        if k not in SWEEP_BLOCKS:
            hint = _did_you_mean(str(k), SWEEP_BLOCKS)
            diags.append(tree.diag(S + (k,), f"unknown key {k!r} ({hint}expected one of: {', '.join(SWEEP_BLOCKS)})", "key"))
    blocks: list[list[tuple[_Assign, ...]]] = []
    seen: dict[tuple, tuple] = {}  # field path -> block that sweeps it

    def claim(path: tuple, kpath: tuple, block: str) -> bool:
        owner = seen.setdefault(path, (block, kpath))
        if owner[0] != block:
            where = tree.pos(owner[1], "key")
            diags.append(tree.diag(kpath, f"{_path_str(path)} is already swept by {owner[0]} (line {where.line})", "key"))
            return False
        return True

    if "grid" in raw:
        G = S + ("grid",)
        grid = raw["grid"]
        if not isinstance(grid, dict) or not grid:
            diags.append(tree.diag(G, f"got {_describe(grid)} (expected a mapping of field paths to lists of values)"))
        else:
            axes = []
            for key, values in grid.items():
                path, d = _sweep_path(tree, key, G + (key,))
                diags += d
                if path is None or not claim(path, G + (key,), "grid"):
                    continue
                if not isinstance(values, list) or not values:
                    diags.append(tree.diag(G + (key,), f"got {_describe(values)} (expected a non-empty list of values to try)"))
                    continue
                axes.append([_Assign(path, v, G + (key, j)) for j, v in enumerate(values)])
            import itertools

            blocks.append([tuple(c) for c in itertools.product(*axes)])

    if "list" in raw:
        L = S + ("list",)
        items = raw["list"]
        if not isinstance(items, list) or not items:
            diags.append(tree.diag(L, f"got {_describe(items)} (expected a non-empty list of parameter sets)"))
        else:
            points = []
            for i, item in enumerate(items):
                if not isinstance(item, dict) or not item:
                    diags.append(tree.diag(L + (i,), f"got {_describe(item)} (expected a mapping of field paths to values)"))
                    continue
                point = []
                for key, v in item.items():
                    path, d = _sweep_path(tree, key, L + (i, key))
                    diags += d
                    if path is not None and claim(path, L + (i, key), "list"):
                        point.append(_Assign(path, v, L + (i, key)))
                points.append(tuple(point))
            blocks.append(points)

    if "random" in raw:
        R = S + ("random",)
        rnd = raw["random"]
        if not isinstance(rnd, dict):
            diags.append(tree.diag(R, f"got {_describe(rnd)} (expected a mapping with samples, fields and seed)"))
        else:
            for k in rnd:
                if k not in ("samples", "seed", "fields"):
                    hint = _did_you_mean(str(k), ("samples", "seed", "fields"))
                    diags.append(tree.diag(R + (k,), f"unknown key {k!r} ({hint}expected one of: samples, seed, fields)", "key"))
            samples, seed, fields = rnd.get("samples"), rnd.get("seed", 0), rnd.get("fields")
            ok = True
            for what, v in (("samples", samples), ("seed", seed)):
                low = 1 if what == "samples" else 0
                if what == "samples" and v is None:
                    diags.append(tree.diag(R + (what,), "missing required key 'samples'", "missing"))
                    ok = False
                elif isinstance(v, bool) or not isinstance(v, int):
                    diags.append(tree.diag(R + (what,), f"got {_describe(v)} (expected an integer)"))
                    ok = False
                elif v < low or (what == "samples" and v > MAX_SWEEP_POINTS):
                    bound = f">= {low}" if v < low else f"<= {MAX_SWEEP_POINTS}"
                    diags.append(tree.diag(R + (what,), f"got the integer {v} (expected {bound})"))
                    ok = False
            specs = []
            if not isinstance(fields, dict) or not fields:
                kind = "missing" if fields is None else "value"
                message = ("missing required key 'fields'" if fields is None
                           else f"got {_describe(fields)} (expected a mapping of field paths to distributions)")
                diags.append(tree.diag(R + ("fields",), message, kind))
                ok = False
            else:
                for key, spec in fields.items():
                    F = R + ("fields", key)
                    path, d = _sweep_path(tree, key, F)
                    diags += d
                    if path is None or not claim(path, F, "random"):
                        ok = False
                        continue
                    problem = _distribution_problem(spec)
                    if problem:
                        diags.append(tree.diag(F, problem))
                        ok = False
                        continue
                    specs.append((path, F, spec))
            if ok:
                points = []
                for i in range(samples):
                    rng = np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(i,)))
                    point = []
                    for path, F, spec in specs:
                        (dist, arg), = spec.items()
                        if dist == "uniform":
                            point.append(_Assign(path, float(rng.uniform(arg[0], arg[1])), F, False))
                        elif dist == "loguniform":
                            v = float(np.exp(rng.uniform(np.log(arg[0]), np.log(arg[1]))))
                            point.append(_Assign(path, v, F, False))
                        elif dist == "integers":
                            point.append(_Assign(path, int(rng.integers(arg[0], arg[1], endpoint=True)), F, False))
                        else:
                            j = int(rng.integers(len(arg)))
                            point.append(_Assign(path, arg[j], F + ("choice", j)))
                    points.append(tuple(point))
                blocks.append(points)
    total = 1
    for b in blocks:
        total *= len(b)
    if total > MAX_SWEEP_POINTS:
        diags.append(tree.diag(S, f"the sweep makes {total} combinations (expected at most {MAX_SWEEP_POINTS})"))
    return blocks, diags


def _distribution_problem(spec: Any) -> str:
    """Why ``spec`` is not a random-sweep distribution ('' if it is one)."""
    names = ", ".join(SWEEP_DISTRIBUTIONS)
    if not isinstance(spec, dict) or len(spec) != 1:
        return f"got {_describe(spec)} (expected a mapping with exactly one of: {names})"
    (dist, arg), = spec.items()
    if dist not in SWEEP_DISTRIBUTIONS:
        return f"unknown distribution {dist!r} ({_did_you_mean(str(dist), SWEEP_DISTRIBUTIONS)}expected one of: {names})"
    if dist == "choice":
        return "" if isinstance(arg, list) and arg else f"choice: got {_describe(arg)} (expected a non-empty list)"
    want = int if dist == "integers" else (int, float)
    if not (isinstance(arg, list) and len(arg) == 2 and all(isinstance(x, want) and not isinstance(x, bool) for x in arg)):
        kind = "integers" if dist == "integers" else "numbers"
        return f"{dist}: got {_describe(arg)} (expected [low, high], two {kind})"
    lo, hi = arg
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{dist}: got [{lo}, {hi}] (expected finite numbers)"
    if dist == "integers" and lo > hi:
        return f"integers: got [{lo}, {hi}] (expected low <= high)"
    if dist != "integers" and not lo < hi:
        return f"{dist}: got [{lo:g}, {hi:g}] (expected low < high)"
    if dist == "loguniform" and lo <= 0:
        return f"loguniform: got [{lo:g}, {hi:g}] (expected 0 < low)"
    return ""


def _copy_tree(tree: _Tree) -> _Tree:
    out = _Tree(tree.file)
    out.data = copy.deepcopy(tree.data)
    out.values, out.keys, out.bad = dict(tree.values), dict(tree.keys), set(tree.bad)
    return out


def _apply_point(tree: _Tree, point: SweepPoint) -> list[Diagnostic]:
    """Set the point's values in ``tree`` (a copy), positions taken from the sweep entries."""
    diags: list[Diagnostic] = []
    for a in point.assigns:
        vpos = tree.values.get(a.src) or tree.pos(a.src)
        kpos = tree.keys.get(a.src) or tree.keys.get(a.src[:-1]) or vpos  # a grid value: its field's key
        src_values = {k: v for k, v in tree.values.items() if k[: len(a.src)] == a.src} if a.copy_children else {}
        src_keys = {k: v for k, v in tree.keys.items() if k[: len(a.src)] == a.src} if a.copy_children else {}
        bad = any(b[: len(a.src)] == a.src for b in tree.bad)
        for d in _set(tree, a.target, copy.deepcopy(a.value), None, tree.file):
            diags.append(Diagnostic(kpos.file, kpos.line, kpos.col, d.path, d.message))
        n = len(a.src)
        tree.values[a.target], tree.keys[a.target] = vpos, kpos
        for k, v in src_values.items():
            tree.values[a.target + k[n:]] = v
        for k, v in src_keys.items():
            if len(k) > n:
                tree.keys[a.target + k[n:]] = v
        if bad:
            tree.bad.add(a.target)
    return diags


class RecipeFamily:
    """A recipe and its sweep, as ``growcli batch`` reads them: :func:`load_family`."""

    def __init__(self, base: Recipe, tree: _Tree, points: list[SweepPoint], labels: list[str], applied: list[str],
                 base_dir: Path):  # fmt: skip
        self.base, self.points = base, points
        self._tree, self._labels, self._applied, self._base_dir = tree, labels, applied, base_dir

    @property
    def swept(self) -> bool:
        return bool(self.points and self.points[0].assigns)

    def variant(self, point: int, seed: int) -> Recipe:
        """The recipe of sweep point ``point`` with ``seed``; raises RecipeError."""
        tree = _copy_tree(self._tree)
        p = self.points[point]
        diags = _apply_point(tree, p)
        label = f"--seed {seed}"
        diags += _set(tree, ("seed",), seed, None, label)
        recipe, more = _validate(tree, self._base_dir)
        diags += more
        if diags:
            raise RecipeError(_ordered(diags, tree.file, [*self._labels, label]))
        recipe._source, recipe._sha256 = self.base.source, self.base.sha256
        recipe._overrides = (*self._applied, *p.overrides(), f"seed={seed}")
        return recipe


def load_family(path: str | Path, overrides: Sequence[str] = ()) -> RecipeFamily:
    """Read a recipe, its ``--set`` overrides and its ``sweep:`` section, and check every sweep
    point (each point validated as a whole recipe: errors point at the sweep entry's line).

    Raises
    ------
    RecipeError
        with every problem found.
    """
    path = Path(path)
    label = str(path)
    base = load_recipe(path, overrides)  # the recipe itself, without the sweep
    tree, diags = _parse(path.read_bytes(), label)
    assert tree is not None and not diags  # load_recipe read the same bytes
    for text in overrides:
        _apply_override(tree, text)
    labels = [f"--set {text}" for text in overrides]
    raw = _take_sweep(tree)
    if raw is _NO_SWEEP:
        return RecipeFamily(base, tree, [SweepPoint()], labels, list(overrides), path.parent)
    blocks, diags = _sweep_blocks(tree, raw)
    points: list[SweepPoint] = []
    if not diags:
        import itertools

        for combo in itertools.product(*blocks):
            point = SweepPoint(tuple(a for part in combo for a in part))
            t = _copy_tree(tree)
            diags += _apply_point(t, point)
            diags += _validate(t, path.parent)[1]
            points.append(point)
    if diags:
        raise RecipeError(_ordered(diags, label, labels))
    return RecipeFamily(base, tree, points or [SweepPoint()], labels, list(overrides), path.parent)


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
    for kind, model in (("spot", Spot), ("curve", Curve), ("surface", Surface)):
        schema = model.model_json_schema()
        defs = schema.get("$defs", {})
        required = set(schema.get("required", []))
        out.append(f"{kind}:  (docs/recipes.md, tools)")
        for name, prop in schema["properties"].items():
            field = model.model_fields[name]
            if field.exclude:  # reserved keys of planned features
                out.append(f"  {name:<12} not supported yet")
                continue
            if name in required:
                default = "required"
            elif field.default_factory is not None:
                default = f"default {json.dumps(field.default_factory().model_dump(mode='json'))}"
            else:
                default = f"default {json.dumps(field.default) if field.default is not None else 'none'}"
            out.append(f"  {name:<12} {_schema_type(prop, defs)}  [{default}]")
        out.append("")
    return "\n".join(out).rstrip() + "\n"
