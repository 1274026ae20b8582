"""A throwaway energy term, as a new term is added: this one module and one registry line.

``BodyForce`` is a constant force per unit rest area (``E = −Σ_v Ā_v f · (x_v − x̃_v)``, measured
from the shape the sub-step starts from, like the weight), read from the recipe block
``material.body_force: {force: [fx, fy, fz]}``. Its forces do not sum to zero, and it says so: the
solver then limits its first trial step on an unpinned body (growcli/mechanics/solver.py), as it
does for the weight. :func:`register` is the registry line; run as a script, this module is
``growcli`` with the term registered (``python tests/body_force.py run recipe.yaml -o out``), and
with ``GROWCLI_KILL_AFTER_CHECKPOINT=1`` it stops right after the first checkpoint, as a killed
process would (exit 130).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field

import numpy as np

from growcli.mechanics import registry
from growcli.mechanics.term import EnergyTerm, block_of


@dataclass(frozen=True)
class BodyForce:
    """A constant body force per unit rest area (``force``, a 3-vector)."""

    force: tuple = field(metadata={"recipe": "Vec3"})


class BodyForceTerm(EnergyTerm):
    name, load = "body_force", True
    block = ("body_force", BodyForce)

    def __init__(self, force: np.ndarray):
        self.force = force
        self.X0 = np.zeros_like(force)

    @classmethod
    def build(cls, obj):
        b = block_of(obj, cls)
        return None if b is None else cls(obj.vertex_area[:, None] * np.asarray(b.force, dtype=np.float64))

    def linearise(self, V):
        self.X0 = V.copy()

    def energy(self, V, G):
        if G is not None:
            G -= self.force
        return -float(np.vdot(self.force, V - self.X0))

    def sums_to_zero(self, obj):
        return False


def register() -> None:
    """The registry line (growcli/mechanics/registry.py ``TERMS``), before the recipe is imported."""
    if BodyForceTerm not in registry.TERMS:
        registry.TERMS.insert(registry.TERMS.index(registry.GravityTerm) + 1, BodyForceTerm)


if __name__ == "__main__":
    register()
    from growcli.output import state as io
    from growcli.cli import main

    if os.environ.get("GROWCLI_KILL_AFTER_CHECKPOINT"):
        real = io.save_checkpoint

        def killed_after_first_checkpoint(*a, **k):
            real(*a, **k)
            raise KeyboardInterrupt

        io.save_checkpoint = killed_after_first_checkpoint
    sys.exit(main(sys.argv[1:]))
