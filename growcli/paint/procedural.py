"""Procedural fields of hot surfaces (issue 4): a surface tool's ``field`` expressions as per-vertex values.

The expressions (:mod:`growcli.expr`, grammar in docs/recipes.md, "field") see **material**
variables, those of the initial mesh, so a painted pattern moves with the surface instead of
sliding over it as it deforms. With ``q = p − center`` for a material position ``p``, ``a`` the unit
``axis``, ``e1`` = :func:`growcli.growth.tangent_frames` of ``a`` (``+x`` for ``a = +z``) and
``e2 = a × e1``:

======== ===================================================================================
``x y z`` the material position ``p`` (not shifted by ``center``)
``h``     ``q·a``, the height along the axis
``r``     ``|q − h a|``, the distance to the axis (the line through ``center``)
``rho``   ``|q|``, the distance to ``center``
``theta`` the azimuth around the axis from ``e1`` towards ``e2``, radians in ``[0, 2π)``
``phi``   the polar angle from ``+a``, radians in ``[0, π]``
``u v``   the mesh's UV coordinates (its ``uv`` field; an error at setup if it has none)
``d``     the geodesic (heat method) distance on the initial mesh from the ``source`` selector
``t``     the time, at the middle of the step
======== ===================================================================================

Setup (:func:`setup`, on the initial mesh) stores what the run needs as carried surface fields,
interpolated by remeshing like the region mask: an expression without ``t`` is evaluated once into
``field:<tool>:<value>``; for an expression with ``t`` the material variables it uses are stored
(``material:xyz`` positions, ``field:<tool>:d`` distances; ``uv`` is the mesh's own) and it is
evaluated every step by :func:`values`. A time-dependent expression is also tried at setup at every
step's midpoint (at most :data:`CHECK_TIMES` of them, evenly spaced, and at most about a million
vertex × time samples: fewer times on a large mesh), so that its errors are found before the run.

Expressions are evaluated only where the tool's region mask is > 0. There ``d1``, ``d2`` and
``pace`` must be > 0 (an error naming the tool's field path, the vertex and its material position),
``intensity`` is clipped to [0, 1]; outside it the stored values are neutral (``1`` for those three,
``0`` for the others). ``noise`` is seeded by the recipe's ``seed`` and the tool's name.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from .. import expr
from ..schema import sections, tool_parts
from ..fields import UV, distance_field, value_field
from ..growth import tangent_frames
from ..selectors import selector_point

__all__ = ["CHECK_TIMES", "MATERIAL", "material_variables", "setup", "values"]

MATERIAL = "material:xyz"  # (n, 3) initial positions, carried
CHECK_TIMES = 1000  # step midpoints a time-dependent expression is tried at, at setup
_POSITIONAL = frozenset({"x", "y", "z", "h", "r", "rho", "theta", "phi"})
_POSITIVE = ("d1", "d2", "pace")
_BUDGET = 1 << 20  # vertex × time samples of the setup check, evaluated at once


@functools.lru_cache(maxsize=64)
def _noise(seed: int, tool: str) -> expr.NoiseTable:
    return expr.noise_table(seed, tool)


def material_variables(P: np.ndarray, center, axis, names) -> dict[str, np.ndarray]:
    """The positional variables among ``names`` at material positions ``P : (n, 3)`` (module notes)."""
    P = np.asarray(P, dtype=np.float64)
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    e1 = tangent_frames(a[None])[0]
    e2 = np.cross(a, e1)
    q = P - np.asarray(center, dtype=np.float64)
    h = q @ a
    rho = np.linalg.norm(q, axis=1)
    out = {"x": P[:, 0], "y": P[:, 1], "z": P[:, 2], "h": h, "rho": rho,
           "r": np.linalg.norm(q - h[:, None] * a, axis=1),
           "theta": np.mod(np.arctan2(q @ e2, q @ e1), 2 * np.pi),
           "phi": np.arccos(np.clip(h / np.where(rho > 0, rho, 1.0), -1.0, 1.0))}
    return {k: v for k, v in out.items() if k in names}


def _env(names, P, spec: tool_parts.Procedural, fields: dict, tool: str, idx: np.ndarray) -> dict[str, np.ndarray]:
    env = material_variables(P[idx], spec.center, spec.axis, names) if names & _POSITIONAL else {}
    if names & {"u", "v"}:
        uv = np.asarray(fields[UV], dtype=np.float64)[idx]
        env["u"], env["v"] = uv[:, 0], uv[:, 1]
    if "d" in names:
        env["d"] = np.asarray(fields[distance_field(tool)], dtype=np.float64)[idx]
    return env


def _point(P, i: int) -> str:
    return "" if P is None else f" (material x, y, z = {', '.join(f'{c:.4g}' for c in P[i])})"


def _at(t) -> str:
    return "" if t is None else f" at t = {t:g}"


def _evaluate(ex: expr.Expr, env: dict, n: int, noise, where: str, rows: np.ndarray, P, t=None) -> np.ndarray:
    try:
        return expr.evaluate(ex, env, n, noise)
    except expr.ExprError as e:
        if e.row is None:
            raise ValueError(f"{where}: {e.oneline()}{_at(t)}") from None
        i = int(rows[e.row])
        raise ValueError(f"{where}: {e.oneline()}, at vertex {i}{_point(P, i)}{_at(t)}") from None


def _checked(value: str, vals: np.ndarray, where: str, rows: np.ndarray, P, t=None) -> np.ndarray:
    if value in _POSITIVE:
        bad = np.flatnonzero(vals <= 0)
        if len(bad):
            i = int(rows[bad[0]])
            raise ValueError(f"{where}: {value} is {vals[bad[0]]:g} at vertex {i}{_point(P, i)}{_at(t)} "
                             "(expected > 0 in the tool's region)")
    elif value == "intensity":
        vals = np.clip(vals, 0.0, 1.0)
    return vals


def _neutral(value: str) -> float:
    return 1.0 if value in _POSITIVE else 0.0


def _check_times(time: sections.Time, n: int) -> np.ndarray:
    """Step midpoints to try an expression at, for ``n`` vertices: every one, or evenly spaced ones
    (the first and the last among them) within :data:`CHECK_TIMES` and :data:`_BUDGET`."""
    mid = (np.arange(time.n_steps) + 0.5) * time.step
    k = min(CHECK_TIMES, max(2, _BUDGET // max(n, 1)))
    if len(mid) > k:
        mid = mid[np.linspace(0, len(mid) - 1, k).round().astype(np.int64)]
    return mid


def setup(body: Any, recipe: Any, V: np.ndarray, F: np.ndarray, fields: dict, mask: np.ndarray,
          where: str) -> dict[str, np.ndarray]:
    """The carried fields a surface tool's ``field`` needs, computed on the initial mesh (module notes).

    Parameters
    ----------
    body : the surface tool (``body.field`` is not None)
    recipe : its recipe (``seed`` for the noise, ``time`` for the check of time-dependent expressions)
    V : (n, 3) float64, F : (m, 3) int64
        The initial mesh.
    fields : the surface's fields so far (``uv`` if the mesh has UVs)
    mask : (n,) float64
        The tool's region mask.
    where : the tool's recipe path (``tools.0.surface``), prefixed to errors

    Raises
    ------
    ValueError
        ``u``/``v`` on a mesh without UVs, a source that does not fit the mesh, an evaluation error
        or a value out of its domain in the region, with the field path.
    """
    spec = body.field
    where = f"{where}.field"
    parsed = {k: expr.parse(text) for k, text in spec.expressions().items()}
    used = frozenset().union(*(ex.names for ex in parsed.values()))
    n = len(V)
    out: dict[str, np.ndarray] = {}
    if used & {"u", "v"} and UV not in fields:
        k = next(k for k, ex in parsed.items() if ex.names & {"u", "v"})
        raise ValueError(f"{where}.{k}: u and v are the mesh's UV coordinates, and the mesh has none (an "
                         "icosphere has none, nor a mesh file without them: use x, y, z, r, theta, phi… instead)")
    if "d" in used:
        f, b = selector_point(spec.source, V, F, f"{where}.source")
        from ..geodesic import HeatSolver

        out[distance_field(body.name)] = HeatSolver(V, F).distance(np.array([f]), b[None])[0]
    if any("t" in ex.names and ex.names & _POSITIONAL for ex in parsed.values()):
        out[MATERIAL] = np.array(V, dtype=np.float64)
    have = {**fields, **out}
    noise = _noise(recipe.seed, body.name)
    rows = np.flatnonzero(mask > 0)
    for k, ex in parsed.items():
        path = f"{where}.{k}"
        env = _env(ex.names, V, spec, have, body.name, rows)
        if "t" not in ex.names:
            vals = _checked(k, _evaluate(ex, env, len(rows), noise, path, rows, V), path, rows, V)
            full = np.full(n, _neutral(k))
            full[rows] = vals
            out[value_field(body.name, k)] = full
            continue
        if len(rows) == 0:
            continue
        # tried at the step midpoints, flattened into vertex × time samples
        times = _check_times(recipe.time, len(rows))
        per = max(1, _BUDGET // max(len(rows), 1))
        for s in range(0, len(times), per):
            ts = times[s:s + per]
            big = {name: np.tile(a, len(ts)) for name, a in env.items()}
            big["t"] = np.repeat(ts, len(rows))
            big_rows = np.tile(rows, len(ts))
            try:
                vals = expr.evaluate(ex, big, len(big_rows), noise)
            except expr.ExprError as e:
                if e.row is None:  # a part that depends on no variable
                    raise ValueError(f"{path}: {e.oneline()}") from None
                i, t = int(big_rows[e.row]), float(big["t"][e.row])
                raise ValueError(f"{path}: {e.oneline()}, at vertex {i}{_point(V, i)}{_at(t)}") from None
            bad = np.flatnonzero(vals <= 0) if k in _POSITIVE else []
            if len(bad):
                _checked(k, vals[bad[:1]], path, big_rows[bad[:1]], V, float(big["t"][bad[0]]))
    return out


def values(body: Any, seed: int, fields: dict, mask: np.ndarray, t: float, where: str) -> dict[str, np.ndarray]:
    """Per-vertex values ``{value: (n,) float64}`` of every expression of ``body.field`` at time ``t``:
    stored ones read back, time-dependent ones evaluated on the carried material variables where
    ``mask > 0`` (neutral elsewhere).

    Raises
    ------
    ValueError
        An evaluation error or a value out of its domain, with the field path: possible only at
        vertices that remeshing created or at times the setup's check skipped (on a large mesh).
    """
    spec = body.field
    out = {}
    rows = None
    for k, text in spec.expressions().items():
        stored = fields.get(value_field(body.name, k))
        if stored is not None:
            out[k] = np.asarray(stored, dtype=np.float64)
            continue
        ex = expr.parse(text)
        P = fields.get(MATERIAL)
        if rows is None:
            rows = np.flatnonzero(np.asarray(mask) > 0)
        if len(rows) == 0:  # an empty region: nothing to evaluate (as at setup)
            out[k] = np.full(len(mask), _neutral(k))
            continue
        env = _env(ex.names, P, spec, fields, body.name, rows)
        env["t"] = float(t)
        path = f"{where}.field.{k}"
        vals = _checked(k, _evaluate(ex, env, len(rows), _noise(seed, body.name), path, rows, P, t), path, rows, P, t)
        full = np.full(len(mask), _neutral(k))
        full[rows] = vals
        out[k] = full
    return out
