"""Kernels and activation curves of the growth tools: falloff with distance, intensity over time.

Time. Intensity curves are **integrated** over the interval, not sampled: a weight scales the log
metric, so the exact growth over ``[t, t + dt]`` of a fixed tensor is ``exp(∫ I(τ) dτ · logM)``, and
the field returned is ``logM`` times the mean of ``I`` over the interval (times the fraction of it
inside a vertex's ``[t0, t0 + 1/pace)`` window). A window that opens or closes inside a step is
therefore honoured exactly. The spot frame's twist is the one thing sampled, at the midpoint.

Kernels, of ``x = d / radius`` with ``d`` the distance to the tool (all 0 for ``x > 1``):

========== ===================================== ==========================================
kernel     ``w(x)`` for ``0 <= x <= 1``           effective radius ``r_eff = ∫₀^∞ w / w(0)``
========== ===================================== ==========================================
constant   ``1``                                  ``radius``
linear     ``1 − x``                              ``radius / 2``
smooth     ``1 − 3x² + 2x³`` (C¹, flat at both)   ``radius / 2``
gaussian   ``(g(x) − g(1)) / (1 − g(1))``,        ``≈ 0.410 · radius``
           ``g(x) = exp(−x²/2σ²)``, ``σ = r/3``
========== ===================================== ==========================================

The gaussian is shifted by its value at 3σ (1.1 %) so that it, too, reaches 0 at the radius.
"""

from __future__ import annotations

import math

import numpy as np

from ..schema import tool_parts as rc
from ..schema.blocks import KERNELS  # the recipe's list, defined once

_G1 = math.exp(-4.5)  # the gaussian at 3σ


def kernel_weight(kind: str, x: np.ndarray) -> np.ndarray:
    """Falloff ``w(x)`` of normalised distance ``x = d / radius`` (see the module table).

    Parameters
    ----------
    kind : {"gaussian", "smooth", "linear", "constant"}
    x : (n,) float64
        ``>= 0``; ``inf`` (unreachable) gives 0.

    Returns
    -------
    w : (n,) float64 in [0, 1], 1 at ``x = 0``, 0 for ``x > 1``.
    """
    x = np.asarray(x, dtype=np.float64)
    inside = x <= 1.0
    xc = np.where(inside, x, 1.0)
    if kind == "constant":
        w = np.ones_like(xc)
    elif kind == "linear":
        w = 1.0 - xc
    elif kind == "smooth":
        w = 1.0 - 3.0 * xc**2 + 2.0 * xc**3
    elif kind == "gaussian":
        w = (np.exp(-4.5 * xc**2) - _G1) / (1.0 - _G1)
    else:
        raise ValueError(f"unknown kernel {kind!r} (expected one of {', '.join(KERNELS)})")
    return np.where(inside, w, 0.0)


def effective_radius(kind: str, radius: float) -> float:
    """``r_eff = ∫₀^∞ w(d) dd / w(0)`` of a kernel of the given radius (the normalisation's length)."""
    if kind == "constant":
        return float(radius)
    if kind in ("linear", "smooth"):
        return 0.5 * radius
    if kind == "gaussian":
        integral = math.sqrt(math.pi / 4.5) / 2.0 * math.erf(math.sqrt(4.5))
        return radius * (integral - _G1) / (1.0 - _G1)
    raise ValueError(f"unknown kernel {kind!r} (expected one of {', '.join(KERNELS)})")


def activation_integral(act: rc.Window | rc.Keys, t: np.ndarray) -> np.ndarray:
    """``A(t) = ∫₀ᵗ I(τ) dτ`` of an activation curve, exactly.

    ``Window``: ``I = 1`` on ``[start, start + duration)``. ``Keys``: constant before the first and
    after the last key; between keys ``v_k + (v_{k+1} − v_k) g(s)``, ``s`` the fraction of the
    interval, ``g(s) = s`` (linear), ``3s² − 2s³`` (smooth) or ``0`` (step: hold the previous key).

    Parameters
    ----------
    act : recipe.Window or recipe.Keys
    t : float or (n,) float64 (may be ``inf`` for a window with an end)

    Returns
    -------
    A : same shape as ``t``
    """
    t = np.asarray(t, dtype=np.float64)
    if isinstance(act, rc.Window):
        end = np.inf if act.duration is None else act.duration
        with np.errstate(invalid="ignore"):
            return np.clip(t - act.start, 0.0, end)
    if not isinstance(act, rc.Keys):
        raise TypeError(f"{type(act).__name__} is not an activation (expected recipe.Window or recipe.Keys)")
    kt = np.array([k[0] for k in act.keys], dtype=np.float64)
    kv = np.array([k[1] for k in act.keys], dtype=np.float64)
    mean_g, G = {
        "linear": (0.5, lambda s: 0.5 * s * s),
        "smooth": (0.5, lambda s: s**3 - 0.5 * s**4),
        "step": (0.0, lambda s: 0.0 * s),
    }[act.interpolation]
    h = np.diff(kt)
    dv = np.diff(kv)
    C = np.concatenate([[kv[0] * kt[0]], kv[0] * kt[0] + np.cumsum(h * (kv[:-1] + dv * mean_g))])
    k = np.clip(np.searchsorted(kt, t, side="right") - 1, 0, max(len(kt) - 2, 0))
    before = t < kt[0]
    after = t >= kt[-1]
    out = np.zeros_like(t)
    if len(kt) > 1:
        s = np.clip((t - kt[k]) / h[k], 0.0, 1.0)
        out = C[k] + h[k] * (kv[k] * s + dv[k] * G(s))
    with np.errstate(invalid="ignore"):
        out = np.where(before, kv[0] * t, out)
        out = np.where(after, C[-1] + kv[-1] * (t - kt[-1]), out)
    return out


def mean_intensity(act: rc.Window | rc.Keys, t: float, dt: float, start=-np.inf, end=np.inf) -> np.ndarray:
    """Mean of ``I`` over ``[t, t + dt]``, counting only the part inside ``[start, end)``.

    Parameters
    ----------
    act : recipe.Window or recipe.Keys
    t, dt : float
        The interval; ``dt > 0``.
    start, end : float or (n,) float64
        A per-vertex growth window (``t0`` and ``t0 + 1/pace``).

    Returns
    -------
    float or (n,) float64
    """
    if not dt > 0:
        raise ValueError(f"the interval must have dt > 0, got {dt}")
    lo = np.maximum(t, start)
    hi = np.minimum(t + dt, end)
    ok = hi > lo
    lo_, hi_ = np.where(ok, lo, t), np.where(ok, hi, t)
    return np.where(ok, np.maximum(activation_integral(act, hi_) - activation_integral(act, lo_), 0.0) / dt, 0.0)
