"""An elastic (Winkler) foundation under a sheet: the term that sets the fold wavelength.

A sheet resting on a soft bed feels, per unit area, a spring ``k`` that pulls it back to the bed's
plane: ``E_f = ½ k Σ_v Ā_v d_v²``, ``d_v = (x_v − p)·n`` the signed height above the plane through
``p`` with unit normal ``n``, ``Ā_v`` the vertex's rest area (a third of its rest triangles'), frozen
per rest state so the term is quadratic in the positions.

**Wavelength.** A plate of bending rigidity ``D = Y t³ / (12 (1 − ν²))`` on that foundation under an
in-plane compressive force ``N`` per unit width obeys ``D w'''' + N w'' + k w = 0``; a wrinkle
``w = sin(q x)`` needs ``N(q) = D q² + k / q²``, least at ``q⁴ = k / D``. Growth raises the
compression until it reaches that least ``N = 2 √(D k)``, and the sheet wrinkles there, with wavelength
``λ = 2π (D / k)^¼``. The recipe gives ``λ`` (``material.foundation.wavelength``); the engine sets
``k = D (2π / λ)⁴`` (:func:`stiffness_for_wavelength`), so a thinner or softer sheet keeps the user's
wavelength. Past the onset the wrinkles deepen at nearly that wavelength until the compression is a
large fraction of it (the wrinkle-to-fold transition of a sheet on a soft bed, about 20 %).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .term import EnergyTerm, block_of

__all__ = ["Foundation", "FoundationTerm", "stiffness_for_wavelength", "foundation_energy"]


@dataclass(frozen=True)
class Foundation:
    """A foundation plane and the wrinkle wavelength it is to select.

    Attributes
    ----------
    wavelength : float
        ``λ > 0``, in lengths.
    point : (3,) tuple of float
        A point of the bed's plane.
    normal : (3,) tuple of float
        The plane's normal (normalised on use).
    """

    # metadata["recipe"]: the recipe's type of the field (growcli/schema/blocks.py), which the
    # schema of ``material.foundation`` is built from
    wavelength: float = field(metadata={"recipe": "Length"})
    point: tuple = field(default=(0.0, 0.0, 0.0), metadata={"recipe": "Vec3"})
    normal: tuple = field(default=(0.0, 0.0, 1.0), metadata={"recipe": "Direction"})

    def __post_init__(self):
        if not (math.isfinite(self.wavelength) and self.wavelength > 0):
            raise ValueError(f"foundation wavelength must be a finite number > 0, got {self.wavelength!r}")
        if not np.linalg.norm(self.normal) > 0:
            raise ValueError("foundation normal must not be zero")


def stiffness_for_wavelength(rigidity: float, wavelength: float) -> float:
    """``k = D (2π / λ)⁴``: the foundation stiffness per unit area whose wrinkles have wavelength ``λ``
    on a plate of bending rigidity ``D`` (module notes)."""
    return rigidity * (2.0 * math.pi / wavelength) ** 4


def foundation_energy(V: np.ndarray, point: np.ndarray, normal: np.ndarray, area: np.ndarray, k: float,
                      G: np.ndarray | None = None) -> tuple[float, np.ndarray | None]:
    """``½ k Σ_v area_v ((V_v − point)·n)²``, adding its gradient into ``G`` when given.

    Parameters
    ----------
    V : (n, 3) float64
    point : (3,) float64
    normal : (3,) float64
        Unit normal of the plane.
    area : (n,) float64
        Rest vertex areas.
    k : float
        Stiffness per unit area.
    G : (n, 3) float64 or None

    Returns
    -------
    E : float
    G : the same ``G``, the gradient added (None when not given)
    """
    d = (V - point) @ normal
    if G is not None:
        G += (k * area * d)[:, None] * normal[None, :]
    return float(0.5 * k * np.dot(area, d * d)), G


class FoundationTerm(EnergyTerm):
    """The elastic foundation, weighted by the rest vertex areas (recipe block ``material.foundation``)."""

    name = "foundation"
    block = ("foundation", Foundation)

    def __init__(self, f: Foundation, rigidity: float, area: np.ndarray):
        self.point = np.asarray(f.point, dtype=np.float64)
        n = np.asarray(f.normal, dtype=np.float64)
        self.normal = n / np.linalg.norm(n)
        self.k = stiffness_for_wavelength(rigidity, f.wavelength)
        self.area = area

    @classmethod
    def build(cls, obj):
        f = block_of(obj, cls)
        return None if f is None else cls(f, obj.material.rigidity, obj.vertex_area)

    def energy(self, V, G):
        return foundation_energy(V, self.point, self.normal, self.area, self.k, G)[0]

    def sums_to_zero(self, obj):
        return False
