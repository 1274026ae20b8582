"""A batch's plan (growcli/batch/__init__.py): its variants, each one's sweep point and seed, the
``--only`` and ``--shard`` selections, and a variant's own ``growcli run`` command line."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import recipe as rc


class BatchUsageError(Exception):
    """Bad options (exit 2)."""


def variant_seed(sha256: str, batch_seed: int, index: int) -> int:
    """Seed of variant ``index`` (63 bits, a valid recipe seed)."""
    import numpy as np

    from ..streams import seed_sequence

    ss = seed_sequence((int(sha256, 16), int(batch_seed)), "variant", index)
    return int(ss.generate_state(1, np.uint64)[0]) >> 1


@dataclass(frozen=True)
class Variant:
    index: int
    point: int
    seed: int
    folder: str


@dataclass
class Plan:
    name: str
    recipe_path: Path
    sha256: str
    batch_seed: int
    replicas: int
    family: rc.RecipeFamily
    variants: list[Variant]
    selected: list[int]
    root: Path  # DIR/<name>

    @property
    def points(self) -> int:
        return len(self.family.points)

    def recipe(self, v: Variant) -> rc.Recipe:
        return self.family.variant(v.point, v.seed)


def parse_only(spec: str, total: int) -> list[int]:
    """Variant numbers (0-based) of ``--only``: ``17``, ``0-9``, ``1,3,5-7``."""
    out: set[int] = set()
    for item in spec.split(","):
        m = re.fullmatch(r"\s*(\d+)(?:-(\d+))?\s*", item)
        if not m:
            raise BatchUsageError(f"--only {spec}: {item.strip()!r} is not a variant number or range (e.g. 17, 0-9, 1,3,5-7)")
        a = int(m[1])
        b = int(m[2]) if m[2] else a
        if b < a:
            raise BatchUsageError(f"--only {spec}: {item.strip()!r} ends before it starts")
        if b >= total:
            raise BatchUsageError(f"--only {spec}: variant {b} does not exist (the batch has {total}: 0-{total - 1})")
        out.update(range(a, b + 1))
    return sorted(out)


def parse_shard(spec: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", spec)
    if not m:
        raise BatchUsageError(f"--shard {spec}: expected i/N, e.g. 0/4 (shard i of N, counted from 0)")
    i, n = int(m[1]), int(m[2])
    if n < 1 or i >= n:
        raise BatchUsageError(f"--shard {spec}: expected 0 <= i < N")
    return i, n


def slurm_shard(environ: dict[str, str]) -> tuple[int, int] | None:
    """(i, N) from SLURM_ARRAY_TASK_ID / _COUNT (/ _MIN), or None outside an array job."""
    if "SLURM_ARRAY_TASK_COUNT" not in environ or "SLURM_ARRAY_TASK_ID" not in environ:
        return None
    try:
        n = int(environ["SLURM_ARRAY_TASK_COUNT"])
        i = int(environ["SLURM_ARRAY_TASK_ID"]) - int(environ.get("SLURM_ARRAY_TASK_MIN", "0"))
    except ValueError:
        raise BatchUsageError("SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT / SLURM_ARRAY_TASK_MIN are not integers") from None
    if n < 1 or not 0 <= i < n:
        raise BatchUsageError(f"SLURM array task {i} of {n}: expected a contiguous array such as --array=0-{max(n - 1, 0)}")
    return i, n


def make_plan(family: rc.RecipeFamily, *, replicas: int, batch_seed: int | None, output, only: str | None,
              shard: str | None, environ: dict[str, str] | None = None) -> Plan:  # fmt: skip
    base = family.base
    seed = base.seed if batch_seed is None else batch_seed
    P = len(family.points)
    total = P * replicas
    width = max(4, len(str(total - 1)))
    variants = [Variant(k, k % P, variant_seed(base.sha256, seed, k), f"v{k:0{width}d}") for k in range(total)]
    selected = list(range(total))
    if only is not None:
        selected = parse_only(only, total)
    sh = parse_shard(shard) if shard is not None else slurm_shard(dict(os.environ if environ is None else environ))
    if sh is not None:
        i, n = sh
        selected = [k for k in selected if k % n == i]
    return Plan(base.name, Path(base.source), base.sha256, seed, replicas, family, variants, selected,
                Path(output) / base.name)


def _flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for k, v in obj.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out or {prefix[:-1]: {}}
    if isinstance(obj, list) and obj and any(isinstance(x, (dict, list)) for x in obj):
        out = {}
        for i, v in enumerate(obj):
            out.update(_flatten(v, f"{prefix}{i}."))
        return out
    return {prefix[:-1]: obj}


def parameter_differences(base: dict, variant: dict) -> dict[str, Any]:
    """Dotted paths whose resolved value differs from the base recipe's (seed left out)."""
    a, b = _flatten(base), _flatten(variant)
    return {k: b.get(k) for k in sorted(set(a) | set(b)) if k != "seed" and a.get(k) != b.get(k)}


def variant_command(plan: Plan, v: Variant, overrides) -> list[str]:
    """A ``growcli run`` command line that grows this variant by itself, into
    ``DIR/<name>.runs/vNNNN/<name>/``: beside the batch, never into it (``-o DIR`` would make the
    run set the whole batch folder aside as an earlier run)."""
    cmd = ["growcli", "run", str(plan.recipe_path), "--seed", str(v.seed)]
    for text in (*overrides, *plan.family.points[v.point].overrides()):
        cmd += ["--set", text]
    return cmd + ["-o", str(plan.root.with_name(plan.root.name + ".runs") / v.folder)]


class Recipes(dict):
    """Variant number -> its recipe, validated on first use (a plan may hold many thousands)."""

    def __init__(self, plan: Plan):
        super().__init__()
        self.plan = plan

    def __missing__(self, k: int) -> rc.Recipe:
        r = self[k] = self.plan.recipe(self.plan.variants[k])
        return r
