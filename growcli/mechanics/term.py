"""The interface every energy term implements, and what the solver may ask of it.

A term is one class (:class:`EnergyTerm`) in the module of its energy, listed once in
:data:`growcli.mechanics.registry.TERMS`. It declares

- ``name`` and ``load`` (a load is summed apart, into ``Objective.terms()['loads']``);
- ``block``: its recipe block, ``(key, dataclass)``: the recipe's ``material.<key>`` is built from the
  dataclass's fields, defaults and ``metadata["recipe"]`` type names (growcli/schema/sections.py), and
  the engine receives the dataclass in ``Material.blocks[key]``;
- ``build(obj)``: the term for one rest state, or None when the surface has none of it;
- ``follows_shape``: its :meth:`linearise` freezes something that follows the shape, so the solver
  re-linearises it over sub-steps;
- :meth:`sums_to_zero`: whether its forces sum to zero (if not, and no pin holds the body, the
  solver keeps its first trial step from carrying the body away);
- :meth:`edge_stiffness`: its share of the preconditioner's constant edge stiffnesses;
- :meth:`pair_laplacian`: its constant Hessian over vertex pairs that are not mesh edges (ties),
  added whole to the preconditioner.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

# ``obj`` below is the growcli.mechanics.objective.Objective being built (not imported: it imports
# the terms)
Objective = Any


class EnergyTerm(ABC):
    """One term of the energy. ``load`` terms are summed apart, into ``Objective.terms()['loads']``:
    the elastic terms' sum plus the loads' sum is the order the total is rounded in."""

    name: ClassVar[str] = ""
    load: ClassVar[bool] = False
    #: ``(key, dataclass)``: the recipe block ``material.<key>`` (None: the term has none)
    block: ClassVar[tuple[str, type] | None] = None
    #: :meth:`linearise` freezes a shape-dependent part: the solver re-linearises over sub-steps
    follows_shape: ClassVar[bool] = False

    @classmethod
    @abstractmethod
    def build(cls, obj: Objective) -> EnergyTerm | None:
        """The term of ``obj``'s rest state (its material, topology, attachments), or None."""

    @abstractmethod
    def energy(self, V: np.ndarray, G: np.ndarray | None) -> float:
        """The term's energy at ``V : (n, 3)``; adds its gradient into ``G : (n, 3)`` when given
        (load terms are always given one)."""

    def linearise(self, V: np.ndarray) -> None:  # most terms do not follow the shape: nothing to do
        """Freeze what depends on the shape at ``V``, the start of a solver sub-step."""

    def sums_to_zero(self, obj: Objective) -> bool:
        """Whether the term's forces on ``obj``'s vertices sum to zero at every shape (internal
        forces do; a weight, a bed or a collider's push do not)."""
        return True

    def edge_stiffness(self, obj: Objective) -> np.ndarray | None:
        """``(k,)`` what the term adds to the preconditioner's edge weights (None: nothing)."""
        return None

    def pair_laplacian(self, obj: Objective) -> Any:
        """``(n, n)`` sparse, the term's constant Hessian per axis over vertex pairs that are not
        mesh edges, which the preconditioner adds whole (None: nothing)."""
        return None


def block_of(obj: Objective, term: type[EnergyTerm]):
    """The recipe block ``term`` reads from ``obj.material`` (None when the recipe has none)."""
    return None if term.block is None else obj.material.blocks.get(term.block[0])
