"""The total energy of a surface against its reference state, as the solver sees it.

``E = E_membrane + E_bending + E_pressure (+ colliders + self-contact)``, with attachments applied
as projections of the gradient. Each term is an :class:`EnergyTerm` (a name, its energy adding its
gradient, an optional :meth:`EnergyTerm.linearise`); :attr:`Objective.energy_terms` lists those a
surface needs. Everything that depends only on the rest state is prepared once in the constructor;
:meth:`Objective.linearise` refreshes what follows the shape between sub-steps (the follower load,
the contact candidate pairs).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from ..mesh import Topology, rest_triangle_areas, scatter_faces
from . import bending, membrane, pressure, shell
from .colliders import collider_energy, default_stiffness
from .foundation import Foundation, foundation_energy, stiffness_for_wavelength
from .gravity import Gravity, gravity_energy, vertex_weights
from .constraints import Attachments

PRESSURE_MODES = ("follower", "volume")
#: bending forms: the shell on fundamental forms (:mod:`.shell`, the default) and the dihedral-angle
#: forms of :mod:`.bending`
BENDING_FORMS = ("shell",) + bending.FORMS


@dataclass(frozen=True)
class Material:
    """Sheet material and loads.

    Attributes
    ----------
    young : float
        Young's modulus (energy / length³; with unit lengths any consistent unit works).
    poisson : float
        Poisson ratio in [0, 0.5).
    thickness : float
        Shell thickness (length); membrane stiffness ∝ t, bending ∝ t³.
    bending : str
        ``"shell"`` (default), ``"hinge"`` or ``"mean_curvature"`` (:data:`BENDING_FORMS`).
    pressure : float
        Global pressure (force / area), along the normals.
    pressure_mode : str
        ``"follower"`` (per-vertex normal load re-linearised per sub-step) or ``"volume"``
        (``−p·Volume``, closed meshes only).
    compression_gain : float
        Extra follower pressure per unit in-plane compression (steers the fold side).
    foundation : Foundation or None
        An elastic foundation whose stiffness selects the wrinkle wavelength (:mod:`.foundation`).
    gravity : Gravity or None
        A weight load per unit rest area (:mod:`.gravity`).
    """

    young: float = 1.0
    poisson: float = 0.3
    thickness: float = 0.02
    bending: str = "shell"
    pressure: float = 0.0
    pressure_mode: str = "follower"
    compression_gain: float = 0.0
    foundation: Foundation | None = None
    gravity: Gravity | None = None

    @property
    def rigidity(self) -> float:
        """The plate bending rigidity ``D = Y t³ / (12 (1 − ν²))``."""
        return bending.bending_stiffness(self.young, self.poisson, self.thickness)

    def __post_init__(self):
        if not self.young > 0:
            raise ValueError("young must be > 0")
        if not 0.0 <= self.poisson < 0.5:
            raise ValueError("poisson must be in [0, 0.5)")
        if not self.thickness > 0:
            raise ValueError("thickness must be > 0")
        if self.bending not in BENDING_FORMS:
            raise ValueError(f"bending must be one of {', '.join(BENDING_FORMS)}")
        if self.pressure_mode not in PRESSURE_MODES:
            raise ValueError(f"pressure_mode must be one of {', '.join(PRESSURE_MODES)}")


class EnergyTerm(ABC):
    """One term of the energy. ``load`` terms are summed apart, into ``Objective.terms()['loads']``:
    the elastic terms' sum plus the loads' sum is the order the total is rounded in."""

    name: str = ""
    load: bool = False

    @abstractmethod
    def energy(self, V: np.ndarray, G: np.ndarray | None) -> float:
        """The term's energy at ``V : (n, 3)``; adds its gradient into ``G : (n, 3)`` when given
        (load terms are always given one)."""

    def linearise(self, V: np.ndarray) -> None:  # most terms do not follow the shape: nothing to do
        """Freeze what follows the shape at ``V``, the start of a solver sub-step."""


class _Membrane(EnergyTerm):
    name = "membrane"

    def __init__(self, params: membrane.MembraneParams):
        self.params = params

    def energy(self, V, G):
        return membrane.energy(V, self.params, G)[0]


class _Bending(EnergyTerm):
    name = "bending"

    def __init__(self, params: bending.BendingParams | shell.ShellParams):
        self.params = params
        self._energy = shell.energy if isinstance(params, shell.ShellParams) else bending.energy

    def energy(self, V, G):
        return self._energy(V, self.params, G)[0]


class _Follower(EnergyTerm):
    """The follower pressure, re-linearised per sub-step (:func:`pressure.follower_load`)."""

    name, load = "follower", True

    def __init__(self, obj: Objective):
        self.obj = obj
        self.follower: pressure.FollowerLoad | None = None

    def linearise(self, V):
        o, m = self.obj, self.obj.material
        self.follower = pressure.follower_load(V, o.topo.F, m.pressure, m.compression_gain, o.topo.E, o.rest_len,
                                               balanced=o.free_sheet)

    def energy(self, V, G):
        return 0.0 if self.follower is None else pressure.follower_energy(V, self.follower, G)[0]


class _Volume(EnergyTerm):
    name, load = "volume", True

    def __init__(self, F: np.ndarray, p: float):
        self.F, self.p = F, p

    def energy(self, V, G):
        return pressure.volume_energy(V, self.F, self.p, G)[0]


class _Colliders(EnergyTerm):
    name, load = "colliders", True

    def __init__(self, colliders: tuple, stiffness: float):
        self.colliders, self.stiffness = colliders, stiffness

    def energy(self, V, G):
        Ec, Gc = collider_energy(V, self.colliders, self.stiffness)
        G += Gc
        return Ec


class _Foundation(EnergyTerm):
    """The elastic foundation (:mod:`.foundation`), weighted by the rest vertex areas."""

    name = "foundation"

    def __init__(self, f: Foundation, rigidity: float, area: np.ndarray):
        self.point = np.asarray(f.point, dtype=np.float64)
        n = np.asarray(f.normal, dtype=np.float64)
        self.normal = n / np.linalg.norm(n)
        self.k = stiffness_for_wavelength(rigidity, f.wavelength)
        self.area = area

    def energy(self, V, G):
        return foundation_energy(V, self.point, self.normal, self.area, self.k, G)[0]


class _Gravity(EnergyTerm):
    """The weight (:mod:`.gravity`), measured from the shape the sub-step starts from."""

    name, load = "gravity", True

    def __init__(self, g: Gravity, area: np.ndarray):
        self.force = vertex_weights(area, g)
        self.X0 = np.zeros_like(self.force)  # the world origin until the first linearise

    def linearise(self, V):
        self.X0 = V.copy()

    def energy(self, V, G):
        return gravity_energy(V, self.X0, self.force, G)[0]


class _Contact(EnergyTerm):
    name, load = "contact", True

    def __init__(self, contact):
        self.contact = contact

    def linearise(self, V):
        self.contact.update(V)

    def energy(self, V, G):
        Ec, Gc = self.contact.energy(V)
        G += Gc
        return Ec


@dataclass
class Objective:
    """Energy and gradient of one rest state, for the quasi-static solver.

    Parameters
    ----------
    topo : Topology
    rest_len : (k,) float64
    rest_H : (n,) float64
        Rest mean curvature per vertex (the ``hinge`` and ``mean_curvature`` forms).
    material : Material
    attachments : Attachments, optional
    colliders : sequence, optional
        Collider objects of :mod:`growcli.mechanics.colliders`.
    collider_stiffness : float, optional
        Penalty stiffness; defaults to :func:`.colliders.default_stiffness`.
    contact : growcli.mechanics.contact.SelfContact, optional
    face_stiffness : (m,) float64, optional
        Membrane stiffness multiplier per face (rigid regions).
    vertex_stiffness : (n,) float64, optional
        Bending stiffness multiplier per vertex.
    rest_b : (m, 3) float64, optional
        Rest second fundamental form per face (the ``shell`` form, :mod:`.shell`); None: the
        isotropic ``b̄ = H̄ ā`` of ``rest_H`` (each face the mean of its vertices').
    """

    topo: Topology
    rest_len: np.ndarray
    rest_H: np.ndarray
    material: Material
    attachments: Attachments = field(default_factory=Attachments.empty)
    colliders: tuple = ()
    collider_stiffness: float | None = None
    contact: object | None = None
    face_stiffness: np.ndarray | None = None
    vertex_stiffness: np.ndarray | None = None
    rest_b: np.ndarray | None = None

    def __post_init__(self):
        m = self.material
        t = self.topo
        if m.pressure_mode == "volume" and m.pressure and not t.is_closed:
            raise ValueError("volume pressure needs a closed mesh; use pressure_mode: follower")
        self.membrane = membrane.prepare(t.F, t.FE, self.rest_len, m.young, m.poisson, m.thickness,
                                         self.face_stiffness)
        self.bending: bending.BendingParams | shell.ShellParams
        if m.bending == "shell":
            rest_b = self.rest_b
            if rest_b is None:
                rest_b = shell.isotropic_rest_b(t, self.rest_len, self.rest_H)
            self.bending = shell.prepare(t, self.rest_len, rest_b, m.young, m.poisson, m.thickness,
                                         self.vertex_stiffness)
        else:
            self.bending = bending.prepare(t, self.rest_len, self.rest_H, m.young, m.poisson, m.thickness,
                                           m.bending, self.vertex_stiffness)
        face_area = rest_triangle_areas(self.rest_len, t.FE)
        area = float(face_area.sum())
        h = float(self.rest_len.mean()) if len(self.rest_len) else 1.0
        #: mean rest edge length
        self.edge_scale = h
        #: force of a unit strain on one edge; the force tolerance is relative to it
        self.force_scale = m.young * m.thickness * h
        #: energy of a 1e-7 strain over the whole sheet: below it, energy changes are noise
        self.energy_floor = 1e-14 * m.young * m.thickness * area
        if self.collider_stiffness is None:
            self.collider_stiffness = default_stiffness(m.young, m.thickness)
        self._follower = _Follower(self) if self.uses_follower else None
        vertex_area = scatter_faces(t.F, face_area / 3.0, t.n_vertices)
        terms: list[EnergyTerm | None] = [
            _Membrane(self.membrane),
            _Bending(self.bending),
            self._follower,
            _Volume(t.F, m.pressure) if m.pressure_mode == "volume" and m.pressure else None,
            _Colliders(self.colliders, self.collider_stiffness) if self.colliders else None,
            None if m.foundation is None else _Foundation(m.foundation, m.rigidity, vertex_area),
            None if m.gravity is None else _Gravity(m.gravity, vertex_area),
            _Contact(self.contact) if self.contact is not None else None,
        ]
        #: the terms of this surface's energy, in the order they are summed
        self.energy_terms: list[EnergyTerm] = [x for x in terms if x is not None]

    @property
    def follower(self) -> pressure.FollowerLoad | None:
        """The follower load of the last :meth:`linearise` (None before it, or without one)."""
        return None if self._follower is None else self._follower.follower

    @property
    def free_sheet(self) -> bool:
        """An open mesh that nothing holds: no attachment, no collider (its follower load is balanced)."""
        return (not self.topo.is_closed and not len(self.attachments.vertices) and not self.colliders
                and self.material.foundation is None)

    @property
    def uses_follower(self) -> bool:
        m = self.material
        return m.pressure_mode == "follower" and (m.pressure != 0.0 or m.compression_gain != 0.0)

    def linearise(self, V: np.ndarray) -> None:
        """Freeze the shape-following parts at ``V : (n, 3)``, the start of a sub-step."""
        for term in self.energy_terms:
            term.linearise(V)

    def __call__(self, V: np.ndarray) -> tuple[float, np.ndarray]:
        """Total energy and its projected gradient ``(n, 3)`` at ``V``."""
        G = np.zeros_like(V)
        E = None
        for term in self.energy_terms:
            if not term.load:
                e = term.energy(V, G)
                E = e if E is None else E + e
        E += self._loads(V, G)
        self.attachments.project(G)
        return E, G

    def _loads(self, V: np.ndarray, G: np.ndarray) -> float:
        E = 0.0
        for term in self.energy_terms:
            if term.load:
                E += term.energy(V, G)
        return E

    def terms(self, V: np.ndarray) -> dict[str, float]:
        """Energy of each term by name (``membrane``, ``bending``, ``foundation``, ``follower``,
        ``volume``, ``colliders``, ``gravity``, ``contact``: those this surface has) at ``V``, and of the load terms together
        (``loads``), for reports and frame attributes."""
        out = {term.name: term.energy(V, None) for term in self.energy_terms if not term.load}
        loads = {term.name: term.energy(V, np.zeros_like(V)) for term in self.energy_terms if term.load}
        return {**out, **loads, "loads": sum(loads.values(), 0.0)}
