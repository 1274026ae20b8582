"""A weight load (gravity): a body force on every vertex, proportional to its rest area.

``E_g = −Σ_v w Ā_v g · (x_v − x̃_v)``: ``w`` is the weight per unit rest area (force / area, the
areal density of the sheet times the gravitational acceleration), ``g`` the unit direction it pulls
in, ``Ā_v`` the vertex's rest area (a third of its rest triangles'). Growth adds matter: the rest
areas grow with the reference state, and the weight with them. The force on a vertex,
``w Ā_v g``, does not depend on the shape, so the term is linear in the positions: an exact
potential, with no sub-steps.

``x̃`` is the shape a solve starts from (frozen by ``Objective.linearise``): a linear potential's
zero is arbitrary, and taking it there keeps the total energy's size, which the solver's energy stop
rule and its line search's round-off test are relative to, independent of where the scene sits.

A body under weight alone has no equilibrium (it falls): something has to hold it, a pin, a
collider it rests on, a plane or line constraint across ``g``, a foundation; the recipe validator
refuses a recipe where nothing does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .term import EnergyTerm, block_of

__all__ = ["Gravity", "GravityTerm", "gravity_energy", "vertex_weights", "unheld_part", "line_blocks"]


@dataclass(frozen=True)
class Gravity:
    """A uniform weight load.

    Attributes
    ----------
    weight : float
        ``w > 0``, force per unit rest area.
    direction : (3,) tuple of float
        The direction it pulls in (normalised on use).
    """

    # metadata["recipe"]: the recipe's type of the field (growcli/schema/blocks.py), which the
    # schema of ``material.gravity`` is built from
    weight: float = field(metadata={"recipe": "PositivePressure"})
    direction: tuple[float, float, float] = field(default=(0.0, 0.0, -1.0), metadata={"recipe": "Direction"})

    def __post_init__(self):
        if not (math.isfinite(self.weight) and self.weight > 0):
            raise ValueError(f"gravity weight must be a finite number > 0, got {self.weight!r}")
        d = np.asarray(self.direction, dtype=np.float64)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
            raise ValueError(f"gravity direction must be a finite non-zero 3-vector, got {self.direction!r}")

    @property
    def unit(self) -> np.ndarray:
        """``(3,) float64`` the unit direction ``g``."""
        d = np.asarray(self.direction, dtype=np.float64)
        return d / np.linalg.norm(d)


def gravity_energy(V: np.ndarray, X0: np.ndarray, force: np.ndarray,
                   G: np.ndarray | None = None) -> tuple[float, np.ndarray | None]:
    """``−Σ_v force_v · (V_v − X0_v)``, adding its gradient ``−force`` into ``G`` when given.

    Parameters
    ----------
    V : (n, 3) float64
    X0 : (n, 3) float64
        The positions the potential is measured from (module notes).
    force : (n, 3) float64
        ``w Ā_v g`` per vertex (:func:`vertex_weights`).
    G : (n, 3) float64 or None

    Returns
    -------
    E : float
    G : the same ``G``, the gradient added (None when not given)
    """
    if G is not None:
        G -= force
    return -float(np.vdot(force, V - X0)), G


def vertex_weights(area: np.ndarray, gravity: Gravity) -> np.ndarray:
    """``(n, 3) float64`` the weight ``w Ā_v g`` of each vertex, from its rest area ``area : (n,)``."""
    return (gravity.weight * np.asarray(area, dtype=np.float64))[:, None] * gravity.unit[None, :]


def unheld_part(direction, blocked) -> np.ndarray:
    """``(3,) float64`` the part of the unit weight direction that no holder blocks.

    A rigid translation ``u`` of the whole body leaves every elastic term unchanged; the weight does
    work ``w A g·u`` along it, so the body has no equilibrium when some translation the holders allow
    has ``g·u ≠ 0``. Each holder blocks some directions of translation: a pin all three, a plane
    constraint or a foundation its normal, a line constraint the two directions across it. The
    allowed translations are the complement of their span; the weight's projection there is returned
    (zero: held).

    Parameters
    ----------
    direction : (3,) array_like
        ``g`` (normalised here).
    blocked : sequence of (3,) array_like
        Every blocked direction (any lengths but zero).
    """
    g = np.asarray(direction, dtype=np.float64)
    g = g / np.linalg.norm(g)
    B = np.array([np.asarray(b, dtype=np.float64) / np.linalg.norm(b) for b in blocked]).reshape(-1, 3)
    if not len(B):
        return g
    U, s, _ = np.linalg.svd(B.T, full_matrices=False)
    span = U[:, s > 1e-9 * s.max()]  # an orthonormal basis of the blocked directions
    return g - span @ (span.T @ g)


def line_blocks(direction) -> list[np.ndarray]:
    """The two unit directions across a line constraint's ``direction : (3,)`` (it blocks them)."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    a = np.cross(d, np.eye(3)[int(np.argmin(np.abs(d)))])
    a /= np.linalg.norm(a)
    return [a, np.cross(d, a)]


class GravityTerm(EnergyTerm):
    """The weight, measured from the shape the sub-step starts from (recipe block ``material.gravity``).

    Its :meth:`linearise` only moves the linear potential's zero (module notes): the force does not
    follow the shape, so it asks for no sub-steps."""

    name, load = "gravity", True
    block = ("gravity", Gravity)

    def __init__(self, g: Gravity, area: np.ndarray):
        self.force = vertex_weights(area, g)
        self.X0 = np.zeros_like(self.force)  # the world origin until the first linearise

    @classmethod
    def build(cls, obj):
        g = block_of(obj, cls)
        return None if g is None else cls(g, obj.vertex_area)

    def linearise(self, V):
        self.X0 = V.copy()

    def energy(self, V, G):
        return gravity_energy(V, self.X0, self.force, G)[0]

    def sums_to_zero(self, obj):
        return False
