"""Recipe text: diagnostics, the positioned YAML tree (YAML 1.2 core schema on PyYAML) and
``--set`` overrides applied onto it.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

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
        file, path, message = oneline(self.file), oneline(self.path), oneline(self.message, 500)
        where = file if self.line is None else f"{file}:{self.line}:{self.col}"
        return f"{where}: {path}: {message}" if path else f"{where}: {message}"


_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def oneline(text: str, limit: int = 200) -> str:
    """``text`` with control characters escaped and cut to ``limit`` characters: one diagnostic is
    one short line, however long the key, value or ``--set`` argument it quotes."""
    text = _CONTROL.sub(lambda m: repr(m[0])[1:-1], text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def describe(v: Any) -> str:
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


class PositionLoader(yaml.SafeLoader):
    """SafeLoader whose implicit scalar types are those of YAML 1.2's core schema."""

    # A fresh table: PyYAML's own resolvers are YAML 1.1 (yes/no booleans, 1e3 as a string,
    # sexagesimal ints, timestamps, merge keys).
    yaml_implicit_resolvers: dict = {}


PositionLoader.add_implicit_resolver(_NULL, re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""])
PositionLoader.add_implicit_resolver(_BOOL, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
# int before float: the first matching resolver wins, and "1" must stay an int.
PositionLoader.add_implicit_resolver(
    _INT, re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"), list("-+0123456789")
)
PositionLoader.add_implicit_resolver(
    _FLOAT,
    re.compile(
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
    ),
    list("-+0123456789."),
)

_MAX_NODES = 100_000  # guards against alias bombs; real recipes have a few hundred nodes
MAX_RECIPE_BYTES = 1 << 20  # a recipe names its meshes and textures; it never holds them
MAX_NESTING = 32  # levels of lists and mappings; real recipes use five or six


def _too_deep(text: str) -> yaml.Mark | None:
    """Where ``text`` first nests deeper than :data:`MAX_NESTING`, found by scanning tokens, which
    is iterative: PyYAML's composer recurses per level and would exhaust the stack first."""
    depth = 0
    try:
        for tok in yaml.scan(text, Loader=PositionLoader):
            if isinstance(tok, (yaml.FlowSequenceStartToken, yaml.FlowMappingStartToken,
                                yaml.BlockSequenceStartToken, yaml.BlockMappingStartToken)):
                depth += 1
                if depth > MAX_NESTING:
                    return tok.start_mark
            elif isinstance(tok, (yaml.FlowSequenceEndToken, yaml.FlowMappingEndToken, yaml.BlockEndToken)):
                depth -= 1
    except yaml.YAMLError:
        return None  # reported, with its position, by the composer
    return None


def scalar(node: yaml.ScalarNode) -> Any:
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


class Tree:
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
        return Diagnostic(p.file, p.line, p.col, path_str(path), message)

    def forget(self, path: tuple) -> None:
        """Drop the positions under ``path`` (it is being replaced)."""
        n = len(path)
        for table in (self.values, self.keys):
            for k in [k for k in table if k[:n] == path]:
                del table[k]
        self.bad = {b for b in self.bad if b[:n] != path}


_PLAIN_KEY = re.compile(r"[\w<>+-]+")


def path_str(path: Iterable) -> str:
    """Dotted path; a key that is not a plain name is quoted (``mesh."my key"``)."""
    return ".".join(
        str(p) if isinstance(p, int) or _PLAIN_KEY.fullmatch(p) else json.dumps(p, ensure_ascii=False) for p in path
    )


class _Converter:
    """Node tree → plain data, recording positions and YAML-level problems in a Tree."""

    def __init__(self, tree: Tree, label: str, located: bool):
        self.tree, self.label, self.located = tree, label, located
        self.diags: list[Diagnostic] = []
        self.count = 0

    def pos(self, node) -> _Pos:
        return _mark_pos(self.label, node.start_mark) if self.located else _Pos(self.label, None, None)

    def fail(self, node, path: tuple, message: str) -> None:
        p = self.pos(node)
        self.diags.append(Diagnostic(p.file, p.line, p.col, path_str(path), message))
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
                return scalar(node)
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
                self.diags.append(Diagnostic(p.file, p.line, p.col, path_str(kpath), message))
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
    context, cmark = getattr(e, "context", None), getattr(e, "context_mark", None)
    # PyYAML stops where it cannot go on, which for a construct left open (a bracket, a quote, a key
    # without ':') is the next line: the mistake is where the construct began
    opened = _OPENED.get(context or "")
    if opened and cmark is not None and cmark.line < mark.line:
        return Diagnostic(label, cmark.line + 1, cmark.column + 1, "",
                          f"YAML syntax error: {opened} (PyYAML stopped at line {line}: {problem})")
    if problem == "mapping values are not allowed here":  # a ':' inside a value that began earlier
        prev = next((k for k in range(mark.line - 1, -1, -1)
                     if lines[k].split("#", 1)[0].strip()), None)
        if prev is not None:
            entry = lines[prev].split("#", 1)[0].strip().removeprefix("- ")
            if ": " not in entry and not entry.endswith(":"):
                what = "no space after its ':'" if ":" in entry else "no ':' after it"
                return Diagnostic(label, prev + 1, len(lines[prev]) - len(lines[prev].lstrip()) + 1, "",
                                  f"YAML syntax error: {entry!r} is a key with {what}, so YAML reads it and "
                                  f"line {line} as one value and then finds the ':' at {line}:{col}")
        return Diagnostic(label, line, col, "", "YAML syntax error: mapping values are not allowed here (a line "
                                                "indented deeper than the key above it continues that key's value)")
    msg = f"YAML syntax error: {problem}"
    if context and cmark is not None and cmark is not mark:
        msg += f" ({context} at line {cmark.line + 1})"
    return Diagnostic(label, line, col, "", msg)


# What PyYAML was reading when it stopped, for the constructs it notices only on a later line.
_OPENED = {
    "while parsing a flow sequence": "a '[' list that is not closed with ']'",
    "while parsing a flow mapping": "a '{' mapping that is not closed with '}'",
    "while scanning a quoted scalar": "a quoted string that is not closed",
    "while scanning a simple key": "a key with no ':' after it",
}


def parse_positioned(raw: bytes, label: str) -> tuple[Tree | None, list[Diagnostic]]:
    """Recipe bytes → (Tree, diagnostics); the tree is None when nothing can be validated."""
    tree = Tree(label)
    if len(raw) > MAX_RECIPE_BYTES:  # read with this budget (growcli/inputs.py): the size may be a lower bound
        message = (f"the recipe is over its size limit (at most {MAX_RECIPE_BYTES:,} bytes: it names its meshes "
                   "and textures, it does not hold them)")
        return None, [Diagnostic(label, 1, 1, "", message)]
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        col = e.start - (raw.rfind(b"\n", 0, e.start) + 1) + 1
        return None, [Diagnostic(label, line, col, "", "not UTF-8 text (a recipe must be UTF-8 encoded)")]
    deep = _too_deep(text)
    if deep is not None:
        p = _mark_pos(label, deep)
        return None, [Diagnostic(label, p.line, p.col, "", f"the YAML is nested more than {MAX_NESTING} levels deep")]
    try:
        node = yaml.compose(text, Loader=PositionLoader)
    except yaml.YAMLError as e:
        return None, [_yaml_error(e, text, label)]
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


def set_at(tree: Tree, path: tuple, value: Any, value_tree: Tree | None, label: str) -> list[Diagnostic]:
    """Put ``value`` at ``path`` in ``tree``, creating missing mappings; positions under the path
    then all report as ``label``."""
    here = _Pos(label, None, None)

    def err(message: str) -> list[Diagnostic]:
        return [Diagnostic(label, None, None, path_str(path), message)]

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
                return err(f"{path_str(done[:-1]) or 'the recipe'} is a list (expected an item number, not {key!r})")
            if not 0 <= key < len(cur):
                items = f"{len(cur)} item{'s' * (len(cur) != 1)}"
                return err(f"item {key} does not exist ({path_str(done[:-1])} has {items})")
            if last:
                break
            cur = cur[key]
        else:
            return err(
                f"{path_str(done[:-1])} is {describe(cur)}, not a mapping or list (cannot set a key inside it)"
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


def apply_override(tree: Tree, text: str) -> list[Diagnostic]:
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
    vtree = Tree(label)
    if len(raw) > MAX_RECIPE_BYTES:
        return [Diagnostic(label, None, None, key, f"the value is {len(raw):,} characters (at most {MAX_RECIPE_BYTES:,})")]
    if _too_deep(raw) is not None:
        return [Diagnostic(label, None, None, key, f"the value is nested more than {MAX_NESTING} levels deep")]
    try:
        node = yaml.compose(raw, Loader=PositionLoader)
    except yaml.YAMLError as e:
        problem = getattr(e, "problem", None) or str(e)
        return [Diagnostic(label, None, None, key, f"cannot read the value: {problem}")]
    conv = _Converter(vtree, label, located=False)
    try:
        value = None if node is None else conv.convert(node, path)
    except _TooLarge:
        return [Diagnostic(label, None, None, key, "the value is too large")]
    return conv.diags + set_at(tree, path, value, vtree, label)


