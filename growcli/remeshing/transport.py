"""How the rest state is carried through a remesh's operations (:mod:`growcli.remeshing.remesh`): the
rest lengths a split and a flip give their new edges, and the rest second fundamental forms of the
faces they make, all from the rest triangles laid flat (never from the current shape).
"""

from __future__ import annotations

import numpy as np

from ..mechanics.membrane import rest_layout
from ..mechanics.shell import form_tensor, form_values

# A Stewart median of a rest triangle that breaks the triangle inequality can vanish or go imaginary;
# keep it at this fraction of the triangle's longest rest edge.
MIN_MEDIAN_REL = 1e-3
# An unfolded rest quad must be convex by this margin (fraction of the old diagonal), so that the
# two new rest triangles tile the same rest area and neither is flat.
REST_CONVEX_MARGIN = 1e-3

def apex_2d(base: np.ndarray, l0: np.ndarray, l1: np.ndarray, sign: float) -> tuple[np.ndarray, np.ndarray]:
    """Apex of a triangle laid flat on base ``(0,0)-(base,0)`` with sides ``l0`` (from the origin) and ``l1``.

    ``sign`` picks the half-plane. Returns ``(x, y)``, each ``(t,)``; an apex that the lengths cannot
    reach (triangle inequality broken) is put on the base line.
    """
    x = (l0**2 - l1**2 + base**2) / (2.0 * base)
    y = sign * np.sqrt(np.maximum(l0**2 - x**2, 0.0))
    return x, y


def stewart_median(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Median to side ``c`` of the triangle with sides ``a, b, c`` (Stewart's theorem).

    ``m² = (2a² + 2b² − c²) / 4``, clamped to at least ``MIN_MEDIAN_REL`` times the longest side so that a
    rest triangle broken by growth still yields a positive rest length.

    Parameters
    ----------
    a, b, c : (t,) float64

    Returns
    -------
    (t,) float64
    """
    m2 = (2.0 * a**2 + 2.0 * b**2 - c**2) / 4.0
    floor = MIN_MEDIAN_REL * np.maximum(np.maximum(a, b), c)
    return np.maximum(np.sqrt(np.maximum(m2, 0.0)), floor)


def unfolded_diagonal(
    l_ab: np.ndarray, l_a0: np.ndarray, l_b0: np.ndarray, l_a1: np.ndarray, l_b1: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Other diagonal of two triangles ``(a, b, c0)`` and ``(b, a, c1)`` unfolded into the plane.

    Parameters
    ----------
    l_ab : (t,) float64
        Shared edge.
    l_a0, l_b0 : (t,) float64
        Sides ``|a c0|``, ``|b c0|``.
    l_a1, l_b1 : (t,) float64
        Sides ``|a c1|``, ``|b c1|``.

    Returns
    -------
    length : (t,) float64
        ``|c0 c1|`` in the flat layout.
    convex : (t,) bool
        The flat quad is strictly convex (``c0 c1`` crosses ``a b`` inside it, with the margin
        ``REST_CONVEX_MARGIN``), so the flipped triangles tile the same area.
    """
    x0, y0 = apex_2d(l_ab, l_a0, l_b0, 1.0)
    x1, y1 = apex_2d(l_ab, l_a1, l_b1, -1.0)
    length = np.hypot(x1 - x0, y1 - y0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = y0 / (y0 - y1)
        x_cross = x0 + t * (x1 - x0)
    margin = REST_CONVEX_MARGIN * l_ab
    convex = (y0 > margin) & (-y1 > margin) & (x_cross > margin) & (x_cross < l_ab - margin)
    return length, convex



def split_rest_form(L: np.ndarray, q: np.ndarray, i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rest forms of the two halves of faces split on the edge opposite corner ``i : (t,)``.

    Each parent (rest lengths ``L : (t, 3)`` and form ``q : (t, 3)`` per corner) is laid flat; the
    halves ``(c, u, p)`` and ``(c, p, w)`` (``c`` corner ``i``, ``p`` the edge's midpoint) are
    sub-triangles of that layout, so their forms are the parent's, exactly (polarisation).
    """
    P = rest_layout(L)[0]
    B = form_tensor(P, q)
    r = np.arange(len(i))
    Pc, Pu, Pw = P[r, i], P[r, (i + 1) % 3], P[r, (i + 2) % 3]
    mid = 0.5 * (Pu + Pw)
    return form_values(np.stack([Pc, Pu, mid], axis=1), B), form_values(np.stack([Pc, mid, Pw], axis=1), B)


def flip_rest_form(F, rest_b, a, b, c0, c1, f0, f1, l_ab, l_a0, l_b0, l_a1, l_b1):
    """The rest forms of flipped pairs: the faces ``f0 = (a, b, c0)``, ``f1 = (b, a, c1)`` unfolded
    into one frame (as the new diagonal's rest length is), their forms' area-weighted mean on the new
    faces ``(a, c1, c0)`` and ``(b, c0, c1)``. Exact where the two agree (a smooth rest form)."""
    t = len(a)
    pos = np.zeros((t, 4, 2))  # a, b, c0, c1
    pos[:, 1, 0] = l_ab
    pos[:, 2] = np.stack(apex_2d(l_ab, l_a0, l_b0, 1.0), axis=1)
    pos[:, 3] = np.stack(apex_2d(l_ab, l_a1, l_b1, -1.0), axis=1)
    ids = np.stack([a, b, c0, c1], axis=1)
    r = np.arange(t)[:, None]

    def layout(faces):  # corner positions in the faces' own corner order
        return pos[r, np.argmax(faces[:, :, None] == ids[:, None, :], axis=2)]

    P0, P1 = layout(F[f0]), layout(F[f1])
    A0 = 0.5 * l_ab * np.abs(pos[:, 2, 1])
    A1 = 0.5 * l_ab * np.abs(pos[:, 3, 1])
    w0 = (A0 / np.maximum(A0 + A1, 1e-300))[:, None, None]
    B = w0 * form_tensor(P0, rest_b[f0]) + (1.0 - w0) * form_tensor(P1, rest_b[f1])
    return (form_values(layout(np.stack([a, c1, c0], axis=1)), B),
            form_values(layout(np.stack([b, c0, c1], axis=1)), B))
