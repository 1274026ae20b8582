"""The ``sweep:`` section read by ``growcli batch``: blocks, points and their application onto a
recipe tree.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from typing import Any

from ..streams import stream
from .messages import did_you_mean
from ..schema.yamltree import Diagnostic, describe, path_str, set_at, Tree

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
        return tuple((path_str(a.target), a.value) for a in self.assigns)

    def overrides(self) -> list[str]:
        """The point as ``--set`` texts (JSON values are YAML flow values)."""
        return [f"{p}={json.dumps(v, ensure_ascii=False)}" for p, v in self.values]


def take_sweep(tree: Tree) -> Any:
    """Remove and return the raw ``sweep`` section (``NO_SWEEP`` when there is none)."""
    if isinstance(tree.data, dict) and "sweep" in tree.data:
        return tree.data.pop("sweep")
    return NO_SWEEP


NO_SWEEP = object()


def _sweep_path(tree: Tree, key: Any, kpath: tuple) -> tuple[tuple | None, list[Diagnostic]]:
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


def sweep_blocks(tree: Tree, raw: Any) -> tuple[list[list[tuple[_Assign, ...]]], list[Diagnostic]]:
    """The sweep's blocks as lists of partial points (one list per block, in block order)."""
    import numpy as np  # only sweeps need it

    diags: list[Diagnostic] = []
    S = ("sweep",)
    if raw is None:
        return [], []
    if not isinstance(raw, dict):
        message = f"got {describe(raw)} (expected a mapping with any of: {', '.join(SWEEP_BLOCKS)})"
        return [], [tree.diag(S, message)]
    for k in raw:
        if k not in SWEEP_BLOCKS:
            hint = did_you_mean(str(k), SWEEP_BLOCKS)
            diags.append(tree.diag(S + (k,), f"unknown key {k!r} ({hint}expected one of: {', '.join(SWEEP_BLOCKS)})", "key"))
    blocks: list[list[tuple[_Assign, ...]]] = []
    seen: dict[tuple, tuple] = {}  # field path -> block that sweeps it

    def claim(path: tuple, kpath: tuple, block: str) -> bool:
        owner = seen.setdefault(path, (block, kpath))
        if owner[0] != block:
            where = tree.pos(owner[1], "key")
            diags.append(tree.diag(kpath, f"{path_str(path)} is already swept by {owner[0]} (line {where.line})", "key"))
            return False
        return True

    if "grid" in raw:
        G = S + ("grid",)
        grid = raw["grid"]
        if not isinstance(grid, dict) or not grid:
            diags.append(tree.diag(G, f"got {describe(grid)} (expected a mapping of field paths to lists of values)"))
        else:
            axes = []
            for key, values in grid.items():
                path, d = _sweep_path(tree, key, G + (key,))
                diags += d
                if path is None or not claim(path, G + (key,), "grid"):
                    continue
                if not isinstance(values, list) or not values:
                    diags.append(tree.diag(G + (key,), f"got {describe(values)} (expected a non-empty list of values to try)"))
                    continue
                axes.append([_Assign(path, v, G + (key, j)) for j, v in enumerate(values)])
            import itertools

            blocks.append([tuple(c) for c in itertools.product(*axes)])

    if "list" in raw:
        L = S + ("list",)
        items = raw["list"]
        if not isinstance(items, list) or not items:
            diags.append(tree.diag(L, f"got {describe(items)} (expected a non-empty list of parameter sets)"))
        else:
            points = []
            for i, item in enumerate(items):
                if not isinstance(item, dict) or not item:
                    diags.append(tree.diag(L + (i,), f"got {describe(item)} (expected a mapping of field paths to values)"))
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
            diags.append(tree.diag(R, f"got {describe(rnd)} (expected a mapping with samples, fields and seed)"))
        else:
            for k in rnd:
                if k not in ("samples", "seed", "fields"):
                    hint = did_you_mean(str(k), ("samples", "seed", "fields"))
                    diags.append(tree.diag(R + (k,), f"unknown key {k!r} ({hint}expected one of: samples, seed, fields)", "key"))
            samples, seed, fields = rnd.get("samples"), rnd.get("seed", 0), rnd.get("fields")
            ok = True
            for what, v in (("samples", samples), ("seed", seed)):
                low = 1 if what == "samples" else 0
                if what == "samples" and v is None:
                    diags.append(tree.diag(R + (what,), "missing required key 'samples'", "missing"))
                    ok = False
                elif isinstance(v, bool) or not isinstance(v, int):
                    diags.append(tree.diag(R + (what,), f"got {describe(v)} (expected an integer)"))
                    ok = False
                elif v < low or (what == "samples" and v > MAX_SWEEP_POINTS):
                    bound = f">= {low}" if v < low else f"<= {MAX_SWEEP_POINTS}"
                    diags.append(tree.diag(R + (what,), f"got the integer {v} (expected {bound})"))
                    ok = False
            specs = []
            if not isinstance(fields, dict) or not fields:
                kind = "missing" if fields is None else "value"
                message = ("missing required key 'fields'" if fields is None
                           else f"got {describe(fields)} (expected a mapping of field paths to distributions)")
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
                    rng = stream(seed, "sweep", i)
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
        return f"got {describe(spec)} (expected a mapping with exactly one of: {names})"
    (dist, arg), = spec.items()
    if dist not in SWEEP_DISTRIBUTIONS:
        return f"unknown distribution {dist!r} ({did_you_mean(str(dist), SWEEP_DISTRIBUTIONS)}expected one of: {names})"
    if dist == "choice":
        return "" if isinstance(arg, list) and arg else f"choice: got {describe(arg)} (expected a non-empty list)"
    want = int if dist == "integers" else (int, float)
    if not (isinstance(arg, list) and len(arg) == 2 and all(isinstance(x, want) and not isinstance(x, bool) for x in arg)):
        kind = "integers" if dist == "integers" else "numbers"
        return f"{dist}: got {describe(arg)} (expected [low, high], two {kind})"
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


def copy_tree(tree: Tree) -> Tree:
    out = Tree(tree.file)
    out.data = copy.deepcopy(tree.data)
    out.values, out.keys, out.bad = dict(tree.values), dict(tree.keys), set(tree.bad)
    return out


def apply_point(tree: Tree, point: SweepPoint) -> list[Diagnostic]:
    """Set the point's values in ``tree`` (a copy), positions taken from the sweep entries."""
    diags: list[Diagnostic] = []
    for a in point.assigns:
        vpos = tree.values.get(a.src) or tree.pos(a.src)
        kpos = tree.keys.get(a.src) or tree.keys.get(a.src[:-1]) or vpos  # a grid value: its field's key
        src_values = {k: v for k, v in tree.values.items() if k[: len(a.src)] == a.src} if a.copy_children else {}
        src_keys = {k: v for k, v in tree.keys.items() if k[: len(a.src)] == a.src} if a.copy_children else {}
        bad = any(b[: len(a.src)] == a.src for b in tree.bad)
        for d in set_at(tree, a.target, copy.deepcopy(a.value), None, tree.file):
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


