"""The energy terms, in the order they are summed.

One line per term (growcli/mechanics/term.py): elastic terms first, then loads; the order is kept
because the solver's line search sees the total's rounding. The recipe's ``material`` blocks are
built from the terms that declare one (growcli/schema/sections.py).
"""

from __future__ import annotations

from .bending import BendingTerm
from .colliders import CollidersTerm
from .contact import ContactTerm
from .foundation import FoundationTerm
from .gravity import GravityTerm
from .membrane import MembraneTerm
from .pressure import FollowerTerm, VolumeTerm
from .term import EnergyTerm
from .ties import TieTerm

TERMS: list[type[EnergyTerm]] = [
    MembraneTerm,
    BendingTerm,
    TieTerm,
    FollowerTerm,
    VolumeTerm,
    CollidersTerm,
    FoundationTerm,
    GravityTerm,
    ContactTerm,
]


def blocks() -> dict[str, type]:
    """``{key: dataclass}`` of the terms' recipe blocks (``material.<key>``), in registry order."""
    return dict(t.block for t in TERMS if t.block is not None)
