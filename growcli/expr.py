"""Procedural expressions (issue 4): a small, safe formula language evaluated on numpy arrays.

A surface tool's ``field`` (docs/recipes.md, "field") gives per-vertex values as formulas such as
``1 + 0.5 * (x > 0)`` or ``mix(1, 1.4, smoothstep(0.2, 0.6, d)) * (1 + 0.1 * noise(4*x, 4*y, 4*z))``.
Text is tokenised and parsed by recursive descent into a tree of :class:`Node` s; the tree is
evaluated with numpy, all vertices at once. Nothing is ever handed to Python's ``eval``, ``exec`` or
``compile``: names are looked up in fixed tables of variables and functions, and there is no
attribute access, indexing, strings or assignment.

Grammar, loosest binding first (``^`` is right-associative and binds tighter than unary minus:
``-x^2`` is ``-(x^2)``, ``2^-1`` is ``0.5``)::

    expr  := or
    or    := and ("or" and)*
    and   := not ("and" not)*
    not   := "not" not | cmp
    cmp   := sum [("<" | "<=" | ">" | ">=" | "==" | "!=") sum]     (comparisons do not chain)
    sum   := prod (("+" | "-") prod)*
    prod  := unary (("*" | "/") unary)*
    unary := ("-" | "+") unary | power
    power := atom ["^" unary]
    atom  := NUMBER | NAME | NAME "(" [expr ("," expr)*] ")" | "(" expr ")"

Numbers are decimal (``2``, ``.5``, ``1e-3``). Comparisons and ``and``/``or``/``not`` give 1 or 0
(any non-zero value is true). ``if(c, a, b)``, ``and`` and ``or`` evaluate a branch only on the
vertices that take it, so ``if(x > 0, log(x), 0)`` is valid everywhere.

Errors are :class:`ExprError` with the 1-based ``column`` in the text: syntax (with a caret,
:meth:`ExprError.caret`), unknown names (listing the known ones), wrong numbers of arguments, and,
at evaluation, division by zero or results that are not finite real numbers (with the vertex,
``row``). Texts are limited to :data:`MAX_LENGTH` characters and trees to :data:`MAX_DEPTH` levels.

``noise(x, y, z)`` is Perlin's improved gradient noise (C² smooth, about [-1, 1], period 256): its
permutation table and a lattice offset come from a seed and a key (:func:`noise_table`), so a run is
the same for the same seed and differs between seeds.
"""

from __future__ import annotations

import difflib
import functools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .streams import stream

__all__ = [
    "CONSTANTS",
    "FUNCTIONS",
    "MAX_DEPTH",
    "MAX_LENGTH",
    "VARIABLES",
    "Expr",
    "ExprError",
    "Node",
    "NoiseTable",
    "evaluate",
    "noise_table",
    "parse",
    "perlin",
]

MAX_LENGTH = 1000  # characters: a formula, not a program
MAX_DEPTH = 48  # tree levels (nesting, and the length of a chain like a + b + c + ...)

#: The variables a recipe may use (growcli.paint.procedural gives each its meaning and value).
VARIABLES = ("x", "y", "z", "r", "rho", "theta", "phi", "h", "u", "v", "d", "t")
CONSTANTS = {"pi": math.pi, "e": math.e}
_KEYWORDS = ("and", "or", "not")


# --------------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------------


class ExprError(ValueError):
    """A bad expression: ``message`` at 1-based ``column`` of ``text`` (0: the whole text); ``row``
    is the index of the first bad element for an evaluation error."""

    def __init__(self, message: str, text: str, column: int = 0, row: int | None = None):
        self.message, self.text, self.column, self.row = message, text, column, row
        super().__init__(self.oneline())

    def oneline(self) -> str:
        """The message on one line (recipe diagnostics): the column and the text before it."""
        if not self.column:
            return self.message
        before = self.text[: self.column - 1].rstrip()
        where = f' (after "{before}")' if before else " (at the start)"
        return f"{self.message} at column {self.column}{where}"

    def caret(self) -> str:
        """The text with a caret under the column, as two lines (empty without a column)."""
        return f"{self.text}\n{' ' * (self.column - 1)}^" if self.column else ""

    def __str__(self) -> str:
        return self.oneline() + (f"\n  {self.caret().replace(chr(10), chr(10) + '  ')}" if self.column else "")


# --------------------------------------------------------------------------------------------
# Tokens and the tree
# --------------------------------------------------------------------------------------------

_NUMBER = re.compile(r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9]*")
_OPS = ("<=", ">=", "==", "!=", "<", ">", "+", "-", "*", "/", "^", "(", ")", ",")
# Operators of other languages, refused with the spelling to use instead.
_WRONG = {"**": "use ^ for powers", "&&": "use and", "||": "use or", "&": "use and", "|": "use or",
          "=": "use == to compare", "!": "use not, or != to compare", "%": "use mod(a, b)",
          "?": "use if(condition, a, b)"}


@dataclass(frozen=True)
class _Tok:
    kind: str  # "num", "name", "op", "end"
    text: str
    col: int


def _tokens(text: str) -> list[_Tok]:
    out: list[_Tok] = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        col = i + 1
        if c.isspace():
            i += 1
            continue
        m = _NUMBER.match(text, i)
        if m and not (c == "." and out and out[-1].kind == "name"):
            j = m.end()
            if j < n and (text[j].isalpha() or text[j] == "_"):
                raise ExprError(f"missing operator between {m[0]!r} and {text[j]!r} (write e.g. {m[0]}*{text[j]})",
                                text, j + 1)
            out.append(_Tok("num", m[0], col))
            i = j
            continue
        m = _NAME.match(text, i)
        if m:
            j = m.end()
            if j < n and text[j] == "_":
                raise ExprError("'_' is not allowed in names (names are letters and digits)", text, j + 1)
            out.append(_Tok("name", m[0], col))
            i = j
            continue
        if c == "_":
            raise ExprError("'_' is not allowed in names (names are letters and digits)", text, col)
        if c == ".":
            raise ExprError("attribute access ('.') is not allowed", text, col)
        for w in ("**", "&&", "||"):
            if text.startswith(w, i):
                raise ExprError(f"{w!r} is not an operator here ({_WRONG[w]})", text, col)
        op = next((o for o in _OPS if text.startswith(o, i)), None)
        if op is not None:
            out.append(_Tok("op", op, col))
            i += len(op)
            continue
        if c in _WRONG:
            raise ExprError(f"{c!r} is not an operator here ({_WRONG[c]})", text, col)
        if c in "'\"":
            raise ExprError("strings are not allowed", text, col)
        if c in "[]{}":
            raise ExprError(f"unexpected {c!r} (only ( and ) group)", text, col)
        raise ExprError(f"unexpected character {c!r}", text, col)
    out.append(_Tok("end", "", n + 1))
    return out


@dataclass(frozen=True)
class Node:
    """One node of the tree: ``kind`` is ``num`` (``value``), ``var`` or ``call`` (``name``; a call's
    ``args``), ``neg``, ``not``, or a binary operator (``+ - * / ^ < <= > >= == != and or``, two
    ``args``). ``col`` is the 1-based column of its token."""

    kind: str
    col: int
    value: float = 0.0
    name: str = ""
    args: tuple[Node, ...] = ()


# --------------------------------------------------------------------------------------------
# Functions
# --------------------------------------------------------------------------------------------


def _smoothstep(e0, e1, x):
    s = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def _mod(a, b):
    return a - b * np.floor(a / b)


@dataclass(frozen=True)
class _Fn:
    arity: tuple[int, int | None]  # min, max (None: any number)
    impl: object
    doc: str


FUNCTIONS: dict[str, _Fn] = {
    "sin": _Fn((1, 1), np.sin, "sine (radians)"),
    "cos": _Fn((1, 1), np.cos, "cosine (radians)"),
    "tan": _Fn((1, 1), np.tan, "tangent (radians)"),
    "asin": _Fn((1, 1), np.arcsin, "arc sine, in radians"),
    "acos": _Fn((1, 1), np.arccos, "arc cosine, in radians"),
    "atan": _Fn((1, 1), np.arctan, "arc tangent, in radians"),
    "atan2": _Fn((2, 2), np.arctan2, "atan2(y, x): the angle of (x, y), in radians, in [-pi, pi]"),
    "exp": _Fn((1, 1), np.exp, "e to the power"),
    "log": _Fn((1, 1), np.log, "natural logarithm (of a number > 0)"),
    "sqrt": _Fn((1, 1), np.sqrt, "square root (of a number >= 0)"),
    "pow": _Fn((2, 2), np.power, "pow(a, b) = a ^ b"),
    "abs": _Fn((1, 1), np.abs, "absolute value"),
    "sign": _Fn((1, 1), np.sign, "-1, 0 or 1"),
    "floor": _Fn((1, 1), np.floor, "largest integer <= x"),
    "ceil": _Fn((1, 1), np.ceil, "smallest integer >= x"),
    "fract": _Fn((1, 1), lambda a: a - np.floor(a), "x - floor(x), in [0, 1)"),
    "mod": _Fn((2, 2), _mod, "mod(a, b) = a - b floor(a / b) (the sign of b)"),
    "min": _Fn((2, None), lambda *a: functools.reduce(np.minimum, a), "smallest argument"),
    "max": _Fn((2, None), lambda *a: functools.reduce(np.maximum, a), "largest argument"),
    "clamp": _Fn((3, 3), lambda a, lo, hi: np.minimum(np.maximum(a, lo), hi), "clamp(x, lo, hi)"),
    "mix": _Fn((3, 3), lambda a, b, s: a + (b - a) * s, "mix(a, b, s) = a + (b - a) s"),
    "step": _Fn((2, 2), lambda e, a: (a >= e) * 1.0, "step(edge, x): 0 below edge, 1 from it on"),
    "smoothstep": _Fn((3, 3), _smoothstep, "smoothstep(e0, e1, x): 0 below e0, 1 above e1, C1 cubic between"),
    "radians": _Fn((1, 1), np.radians, "degrees to radians"),
    "degrees": _Fn((1, 1), np.degrees, "radians to degrees"),
    "if": _Fn((3, 3), None, "if(c, a, b): a where c is non-zero, else b (each evaluated only where taken)"),
    "noise": _Fn((3, 3), None, "noise(x, y, z): seeded smooth gradient noise in about [-1, 1], period 256"),
}

# Why a result is not finite, by function: the argument(s) that caused it.
_DOMAIN = {
    "log": "log of {0} (expected a number > 0)",
    "sqrt": "sqrt of {0} (expected a number >= 0)",
    "asin": "asin of {0} (expected a number in [-1, 1])",
    "acos": "acos of {0} (expected a number in [-1, 1])",
    "mod": "mod by zero",
    "smoothstep": "smoothstep with equal edges {0} and {1}",
    "pow": "{0} ^ {1} is not a finite real number",
}


# --------------------------------------------------------------------------------------------
# Parsing
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Expr:
    """A parsed expression: its ``text``, tree ``root``, and the ``names`` (variables) and
    ``functions`` it uses."""

    text: str
    root: Node
    names: frozenset[str]
    functions: frozenset[str]

    @property
    def constant(self) -> bool:
        """No variables and no noise: the same value everywhere, always."""
        return not self.names and "noise" not in self.functions


def _known_names() -> str:
    return ", ".join(VARIABLES + tuple(CONSTANTS))


def _hint(word: str, options) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f"did you mean {close[0]!r}? " if close else ""


class _Parser:
    def __init__(self, text: str):
        self.text = text
        self.toks = _tokens(text)
        self.i = 0
        self.depth = 0

    def peek(self) -> _Tok:
        return self.toks[self.i]

    def take(self) -> _Tok:
        t = self.toks[self.i]
        self.i += 1
        return t

    def fail(self, message: str, tok: _Tok):
        raise ExprError(message, self.text, tok.col)

    def at(self, *ops: str) -> bool:
        t = self.peek()
        return (t.kind == "op" and t.text in ops) or (t.kind == "name" and t.text in ops and t.text in _KEYWORDS)

    def nest(self, tok: _Tok):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.fail(f"the expression is nested too deeply (more than {MAX_DEPTH} levels)", tok)

    def expr(self) -> Node:
        return self.or_()

    def _chain(self, ops: tuple[str, ...], sub) -> Node:
        left = sub()
        while self.at(*ops):
            t = self.take()
            left = Node(t.text, t.col, args=(left, sub()))
        return left

    def or_(self):
        return self._chain(("or",), self.and_)

    def and_(self):
        return self._chain(("and",), self.not_)

    def not_(self):
        if self.at("not"):
            t = self.take()
            self.nest(t)
            node = Node("not", t.col, args=(self.not_(),))
            self.depth -= 1
            return node
        return self.cmp()

    def cmp(self):
        left = self.sum()
        cmps = ("<", "<=", ">", ">=", "==", "!=")
        if self.at(*cmps):
            t = self.take()
            left = Node(t.text, t.col, args=(left, self.sum()))
            if self.at(*cmps):
                self.fail("comparisons do not chain (write (a < b) and (b < c))", self.peek())
        return left

    def sum(self):
        return self._chain(("+", "-"), self.prod)

    def prod(self):
        return self._chain(("*", "/"), self.unary)

    def unary(self):
        if self.at("-", "+"):
            t = self.take()
            self.nest(t)
            arg = self.unary()
            self.depth -= 1
            return Node("neg", t.col, args=(arg,)) if t.text == "-" else arg
        return self.power()

    def power(self):
        base = self.atom()
        if self.at("^"):
            t = self.take()
            self.nest(t)
            base = Node("^", t.col, args=(base, self.unary()))
            self.depth -= 1
        return base

    def atom(self) -> Node:
        t = self.take()
        if t.kind == "num":
            return Node("num", t.col, value=float(t.text))
        if t.kind == "op" and t.text == "(":
            self.nest(t)
            node = self.expr()
            self.depth -= 1
            close = self.take()
            if not (close.kind == "op" and close.text == ")"):
                self.fail(f"expected ')' to close the '(' at column {t.col}, got {_what(close)}", close)
            return node
        if t.kind == "name":
            if t.text in _KEYWORDS:
                self.fail(f"expected a value, got {t.text!r}", t)
            if self.at("("):
                return self.call(t)
            if t.text in FUNCTIONS:
                self.fail(f"{t.text} is a function: call it as {t.text}(...)", t)
            if t.text in CONSTANTS:
                return Node("num", t.col, value=CONSTANTS[t.text])
            if t.text not in VARIABLES:
                hint = _hint(t.text, VARIABLES + tuple(CONSTANTS))
                self.fail(f"unknown name {t.text!r} ({hint}known names: {_known_names()})", t)
            return Node("var", t.col, name=t.text)
        self.fail(f"expected a value, got {_what(t)}", t)

    def call(self, name: _Tok) -> Node:
        fn = FUNCTIONS.get(name.text)
        if fn is None:
            if name.text in VARIABLES or name.text in CONSTANTS:
                self.fail(f"{name.text} is not a function", name)
            hint = "did you mean 'if'? " if name.text == "where" else _hint(name.text, FUNCTIONS)
            self.fail(f"unknown function {name.text!r} ({hint}known functions: {', '.join(FUNCTIONS)})", name)
        open_ = self.take()
        self.nest(open_)
        args: list[Node] = []
        if not self.at(")"):
            args.append(self.expr())
            while self.at(","):
                self.take()
                args.append(self.expr())
        close = self.take()
        if not (close.kind == "op" and close.text == ")"):
            self.fail(f"expected ',' or ')' in the call to {name.text}, got {_what(close)}", close)
        self.depth -= 1
        lo, hi = fn.arity
        if len(args) < lo or (hi is not None and len(args) > hi):
            want = f"{lo}" if lo == hi else (f"at least {lo}" if hi is None else f"{lo} to {hi}")
            self.fail(f"{name.text} takes {want} argument{'s' * (want != '1')} (got {len(args)})", name)
        return Node("call", name.col, name=name.text, args=tuple(args))


def _what(t: _Tok) -> str:
    return "the end" if t.kind == "end" else repr(t.text)


def _depth(root: Node) -> int:
    # iterative: a long chain (a + b + c ...) is a deep tree, and parse() must not hit the recursion limit
    deepest, stack = 0, [(root, 1)]
    while stack:
        node, d = stack.pop()
        deepest = max(deepest, d)
        stack.extend((a, d + 1) for a in node.args)
    return deepest


def _collect(node: Node, kind: str, out: set) -> set:
    if node.kind == kind:
        out.add(node.name)
    for a in node.args:
        _collect(a, kind, out)
    return out


@functools.lru_cache(maxsize=512)
def parse(text: str) -> Expr:
    """Parse ``text`` into an :class:`Expr` (cached: parse the same text as often as needed).

    Raises
    ------
    ExprError
        A syntax error, an unknown name or function, a wrong number of arguments, or a text or tree
        over the limits.
    """
    if not isinstance(text, str):
        raise TypeError(f"an expression is a string, not {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExprError(f"the expression is {len(text)} characters long (at most {MAX_LENGTH})", text)
    if not text.strip():
        raise ExprError("the expression is empty", text)
    p = _Parser(text)
    try:
        root = p.expr()
    except RecursionError:  # the nesting limit comes first; this guards a caller already deep in the stack
        raise ExprError(f"the expression is nested too deeply (more than {MAX_DEPTH} levels)", text) from None
    end = p.peek()
    if end.kind != "end":
        if end.kind == "op" and end.text == ")":
            p.fail("unexpected ')' (no '(' to close)", end)
        p.fail(f"expected an operator or the end, got {_what(end)}", end)
    # Chains (a + b + c ...) are parsed by loops, so check the tree itself too: evaluation recurses.
    if _depth(root) > MAX_DEPTH:
        raise ExprError(f"the expression is nested too deeply (more than {MAX_DEPTH} levels)", text)
    return Expr(text, root, frozenset(_collect(root, "var", set())), frozenset(_collect(root, "call", set())))


# --------------------------------------------------------------------------------------------
# Noise
# --------------------------------------------------------------------------------------------

# Perlin's 12 edge directions of the cube, padded to 16 (improved noise, 2002).
_GRAD = np.array([[1, 1, 0], [-1, 1, 0], [1, -1, 0], [-1, -1, 0], [1, 0, 1], [-1, 0, 1], [1, 0, -1], [-1, 0, -1],
                  [0, 1, 1], [0, -1, 1], [0, 1, -1], [0, -1, -1], [1, 1, 0], [0, -1, 1], [-1, 1, 0], [0, -1, -1]],
                 dtype=np.float64)


@dataclass(frozen=True, eq=False)
class NoiseTable:
    """A seeded noise: ``perm : (512,) int64`` (a permutation of 0..255, twice) and the lattice
    ``offset : (3,) float64`` added to the coordinates."""

    perm: np.ndarray
    offset: np.ndarray

    @functools.cached_property
    def gradients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The gradient components of each hash value: ``_GRAD[perm & 15]`` by column."""
        G = _GRAD[self.perm & 15]
        return G[:, 0].copy(), G[:, 1].copy(), G[:, 2].copy()


def noise_table(seed: int, key: str = "") -> NoiseTable:
    """The noise of ``seed`` and ``key`` (e.g. a tool name): order-independent, the same on every
    machine (growcli/streams.py: a SHA-256 of the key, not Python's salted ``hash``)."""
    rng = stream(seed, "noise:" + key)
    p = rng.permutation(256).astype(np.int64)
    return NoiseTable(np.concatenate([p, p]), rng.uniform(0.0, 256.0, 3))


def _fade(s):
    return s * s * s * (s * (s * 6.0 - 15.0) + 10.0)


def perlin(table: NoiseTable, x, y, z) -> np.ndarray:
    """Improved Perlin noise at ``(x, y, z)`` (arrays of one shape, or scalars), shifted by the
    table's offset: C² (quintic fade), about [-1, 1], period 256 along each axis."""
    p = table.perm
    x, y, z = np.broadcast_arrays(*(np.asarray(c, dtype=np.float64) + o for c, o in zip((x, y, z), table.offset)))
    fx, fy, fz = np.floor(x), np.floor(y), np.floor(z)
    X, Y, Z = (np.mod(f, 256.0).astype(np.int64) for f in (fx, fy, fz))
    x, y, z = x - fx, y - fy, z - fz
    u, v, w = _fade(x), _fade(y), _fade(z)
    A, B = p[X] + Y, p[X + 1] + Y
    AA, AB, BA, BB = p[A] + Z, p[A + 1] + Z, p[B] + Z, p[B + 1] + Z

    gx, gy, gz = table.gradients

    def g(h, dx, dy, dz):
        return gx[h] * dx + gy[h] * dy + gz[h] * dz

    def lerp(s, a, b):
        return a + s * (b - a)

    x1, y1, z1 = x - 1.0, y - 1.0, z - 1.0
    return lerp(w,
                lerp(v, lerp(u, g(AA, x, y, z), g(BA, x1, y, z)), lerp(u, g(AB, x, y1, z), g(BB, x1, y1, z))),
                lerp(v, lerp(u, g(AA + 1, x, y, z1), g(BA + 1, x1, y, z1)),
                     lerp(u, g(AB + 1, x, y1, z1), g(BB + 1, x1, y1, z1))))


# --------------------------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------------------------

_BINARY = {
    "+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide, "^": np.power,
    "<": lambda a, b: (a < b) * 1.0, "<=": lambda a, b: (a <= b) * 1.0, ">": lambda a, b: (a > b) * 1.0,
    ">=": lambda a, b: (a >= b) * 1.0, "==": lambda a, b: (a == b) * 1.0, "!=": lambda a, b: (a != b) * 1.0,
}


class _Eval:
    """Evaluation on a subset of the elements: ``rows`` are their indices in the caller's arrays."""

    def __init__(self, ex: Expr, noise: NoiseTable | None):
        self.ex, self.noise = ex, noise

    def fail(self, message: str, node: Node, rows, bad) -> None:
        row = None
        if np.ndim(bad):
            i = int(np.flatnonzero(bad)[0])
            row = int(rows[i]) if rows is not None else i
        raise ExprError(message, self.ex.text, node.col, row)

    def run(self, node: Node, env: Mapping, rows):
        k = node.kind
        if k == "num":
            return node.value
        if k == "var":
            try:
                val = env[node.name]
            except KeyError:
                raise ExprError(f"{node.name} has no value here", self.ex.text, node.col) from None
            bad = ~np.isfinite(val)
            if np.any(bad):
                self.fail(f"{node.name} is not finite", node, rows, bad)
            return val
        if k == "call" and node.name == "if":
            return self.branch(node, env, rows)
        if k in ("and", "or"):
            c = self.truth(self.run(node.args[0], env, rows))
            # a and b: b only where a holds; a or b: b only where a does not
            out = self.where(1.0 - c if k == "or" else c, node.args[1], None, env, rows, truth=True)
            return np.maximum(out, c) if k == "or" else out
        args = [self.run(a, env, rows) for a in node.args]
        with np.errstate(all="ignore"):
            if k == "neg":
                val = -args[0]
            elif k == "not":
                val = 1.0 - self.truth(args[0])
            elif k == "call" and node.name == "noise":
                if self.noise is None:
                    raise ExprError("noise needs a seed here (no noise table given)", self.ex.text, node.col)
                val = perlin(self.noise, *args)
            elif k == "call":
                val = FUNCTIONS[node.name].impl(*args)
            else:
                val = _BINARY[k](*args)
        bad = ~np.isfinite(val)
        if np.any(bad):
            self.fail(self.why(node, args, bad), node, rows, bad)
        return val

    @staticmethod
    def truth(val):
        return (np.asarray(val) != 0) * 1.0 if np.ndim(val) else float(val != 0)

    def why(self, node: Node, args, bad) -> str:
        i = int(np.flatnonzero(bad)[0]) if np.ndim(bad) else 0
        at = [float(a[i]) if np.ndim(a) else float(a) for a in args]
        k = node.kind
        if k == "/" and at[1] == 0:
            return "division by zero"
        if k == "^":
            return f"{at[0]:g} ^ {at[1]:g} is not a finite real number"
        if k == "call" and node.name in _DOMAIN:
            return _DOMAIN[node.name].format(*(f"{a:g}" for a in at))
        what = f"{node.name}()" if k == "call" else f"'{k}'"
        return f"{what} of {', '.join(f'{a:g}' for a in at)} overflows (the result is not a finite number)"

    def branch(self, node: Node, env: Mapping, rows):
        c = self.truth(self.run(node.args[0], env, rows))
        return self.where(c, node.args[1], node.args[2], env, rows)

    def where(self, c, a: Node, b: Node | None, env: Mapping, rows, truth: bool = False):
        """``a`` where ``c`` is 1 and ``b`` (``None``: 0) where it is 0, each evaluated only there."""
        def value(node: Node | None, e, r):
            if node is None:
                return 0.0
            v = self.run(node, e, r)
            return self.truth(v) if truth else v

        if not np.ndim(c):
            return value(a if c else b, env, rows)
        m = len(c)
        out = np.zeros(m)
        on = c != 0
        for sel, node in ((on, a), (~on, b)):
            idx = np.flatnonzero(sel)
            if len(idx) == 0 or node is None:
                continue
            sub = {k: (v[idx] if np.ndim(v) else v) for k, v in env.items()}
            out[idx] = value(node, sub, idx if rows is None else rows[idx])
        return out


def evaluate(ex: Expr | str, env: Mapping[str, float | np.ndarray], n: int | None = None,
             noise: NoiseTable | None = None) -> np.ndarray:
    """Values of ``ex`` with the variables of ``env``.

    Parameters
    ----------
    ex : an :func:`parse` result, or a text to parse
    env : variable name -> float or ``(n,)`` float64
        Every variable ``ex`` uses must be there (``ExprError`` otherwise).
    n : number of elements of the result (default: the length of the arrays in ``env``, else 1).
    noise : the :class:`NoiseTable` of ``noise(...)``, needed only if ``ex`` calls it.

    Returns
    -------
    (n,) float64

    Raises
    ------
    ExprError
        A result that is not a finite number (division by zero, ``log`` of a number <= 0, overflow…),
        with the column of the operation and the first bad element in ``row``.
    """
    if isinstance(ex, str):
        ex = parse(ex)
    if n is None:
        n = next((len(v) for v in env.values() if np.ndim(v)), 1)
    env = {k: (np.asarray(v, dtype=np.float64) if np.ndim(v) else float(v)) for k, v in env.items()}
    for k, v in env.items():
        if np.ndim(v) and v.shape != (n,):
            raise ValueError(f"variable {k} has shape {v.shape} (expected ({n},))")
    val = _Eval(ex, noise).run(ex.root, env, None)
    return np.array(np.broadcast_to(np.asarray(val, dtype=np.float64), (n,)))
