"""Loading: read, override, validate (:func:`load_recipe`), and recipe families with their sweep
(:func:`load_family`).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

from pydantic import (
    ValidationError,
)

from .checks import cross_checks
from .messages import to_diagnostics
from .schema import Recipe
from .sweeps import (
    NO_SWEEP,
    SweepPoint,
    apply_point,
    copy_tree,
    sweep_blocks,
    take_sweep,
)
from ..schema.yamltree import MAX_RECIPE_BYTES, Diagnostic, RecipeError, apply_override, parse_positioned, set_at, Tree

# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------


def _validate(tree: Tree, base_dir: Path) -> tuple[Recipe | None, list[Diagnostic]]:
    ctx = {"base_dir": base_dir}
    diags: list[Diagnostic] = []
    recipe = None
    try:
        recipe = Recipe.model_validate(tree.data, context=ctx)
    except ValidationError as e:
        diags += to_diagnostics(e, tree)
    diags += cross_checks(tree, ctx)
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
    return _load(path, _read(path), overrides, seed)


def _read(path: Path) -> bytes:
    """The recipe's bytes, read with its budget; an operating-system refusal (no permission, an
    I/O error) is raised as it is (exit 4), a wrong path is the recipe's diagnostic (exit 2)."""
    from ..exitcodes import is_system_fault, system_fault
    from ..inputs import read_bounded

    try:
        return read_bounded(path, MAX_RECIPE_BYTES)
    except OSError as e:
        if is_system_fault(e):
            raise
        raise RecipeError([Diagnostic(str(path), None, None, "", f"cannot read the recipe: {system_fault(e)}")]) from None


def _load(path: Path, raw: bytes, overrides: Sequence[str], seed: int | None) -> Recipe:
    label = str(path)
    tree, diags = parse_positioned(raw, label)
    if tree is None:
        raise RecipeError(diags)
    applied = list(overrides)
    labels = [f"--set {text}" for text in overrides]
    for text in overrides:
        diags += apply_override(tree, text)
    if seed is not None:
        labels.append(f"--seed {seed}")
        diags += set_at(tree, ("seed",), seed, None, labels[-1])
        applied.append(f"seed={seed}")
    sweep = take_sweep(tree)  # read by growcli batch only (load_family); checked here
    recipe, more = _validate(tree, path.parent)
    diags += more
    if sweep is not NO_SWEEP and not diags:
        diags += sweep_blocks(tree, sweep)[1]
    if diags:
        raise RecipeError(_ordered(diags, label, labels))
    assert recipe is not None
    recipe._source = path
    recipe._sha256 = hashlib.sha256(raw).hexdigest()
    recipe._overrides = tuple(applied)
    return recipe


def setup_diagnostic(recipe: Recipe, message: str) -> Diagnostic:
    """A refusal of the scene set-up (``tools.0.surface.intensity: ...``, :func:`growcli.scene.new_scene`)
    as a diagnostic at the line of the field it names, read again from the recipe's file and
    overrides; at the file alone when the message names no field of it."""
    label = str(recipe.source)
    head, sep, rest = message.partition(": ")
    path = tuple(int(k) if k.isdigit() else k for k in head.split("."))
    tree = None
    if sep and recipe.source is not None and head and " " not in head:
        try:
            tree, _ = parse_positioned(_read(recipe.source), label)
        except (OSError, RecipeError):  # the file changed or went since it was read
            tree = None
    if tree is not None:
        for text in recipe.overrides:
            apply_override(tree, text)
    if tree is None or tree.at(path[:1]) is None:
        return Diagnostic(label, None, None, "", message)
    p = tree.pos(path)  # the field, or the nearest enclosing one the recipe writes (a default is not written)
    return Diagnostic(p.file, p.line, p.col, head, rest)


class RecipeFamily:
    """A recipe and its sweep, as ``growcli batch`` reads them: :func:`load_family`."""

    def __init__(self, base: Recipe, tree: Tree, points: list[SweepPoint], labels: list[str], applied: list[str],
                 base_dir: Path):  # fmt: skip
        self.base, self.points = base, points
        self._tree, self._labels, self._applied, self._base_dir = tree, labels, applied, base_dir

    @property
    def swept(self) -> bool:
        return bool(self.points and self.points[0].assigns)

    def variant(self, point: int, seed: int) -> Recipe:
        """The recipe of sweep point ``point`` with ``seed``; raises RecipeError."""
        tree = copy_tree(self._tree)
        p = self.points[point]
        diags = apply_point(tree, p)
        label = f"--seed {seed}"
        diags += set_at(tree, ("seed",), seed, None, label)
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
    raw = _read(path)  # once: a pipe read twice would give two recipes
    base = _load(path, raw, overrides, None)  # the recipe itself, without the sweep
    tree, diags = parse_positioned(raw, label)
    assert tree is not None and not diags  # load_recipe read the same bytes
    for text in overrides:
        apply_override(tree, text)
    labels = [f"--set {text}" for text in overrides]
    raw = take_sweep(tree)
    if raw is NO_SWEEP:
        return RecipeFamily(base, tree, [SweepPoint()], labels, list(overrides), path.parent)
    blocks, diags = sweep_blocks(tree, raw)
    points: list[SweepPoint] = []
    if not diags:
        import itertools

        for combo in itertools.product(*blocks):
            point = SweepPoint(tuple(a for part in combo for a in part))
            t = copy_tree(tree)
            diags += apply_point(t, point)
            diags += _validate(t, path.parent)[1]
            points.append(point)
    if diags:
        raise RecipeError(_ordered(diags, label, labels))
    return RecipeFamily(base, tree, points or [SweepPoint()], labels, list(overrides), path.parent)


