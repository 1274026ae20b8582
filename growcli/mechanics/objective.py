"""The total energy of a surface against its reference state, as the solver sees it.

``E = E_membrane + E_bending + E_pressure (+ colliders + self-contact)``, with attachments applied
as projections of the gradient. Each term is a :class:`growcli.mechanics.term.EnergyTerm` listed in
:data:`growcli.mechanics.registry.TERMS`; :attr:`Objective.energy_terms` holds those a surface
has, and the solver asks the terms, through :attr:`Objective.follows_shape`,
:attr:`Objective.sums_to_zero` and :meth:`Objective.edge_stiffness`, what it needs to know. Everything
that depends only on the rest state is prepared once in the constructor; :meth:`Objective.linearise`
refreshes what follows the shape between sub-steps (the follower load, the contact candidate pairs).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..mesh import Topology, rest_triangle_areas, scatter_faces
from . import bending, membrane, pressure, registry, shell
from .colliders import default_stiffness
from .constraints import Attachments
from .pressure import FollowerTerm
from .term import EnergyTerm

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
    compression_pressure : float
        Extra follower pressure per unit in-plane compression (steers the fold side).
    blocks : mapping of str to dataclass
        The terms' recipe blocks by key (:func:`.registry.blocks`): ``foundation``
        (:class:`.foundation.Foundation`), ``gravity`` (:class:`.gravity.Gravity`), ...
    """

    young: float = 1.0
    poisson: float = 0.3
    thickness: float = 0.02
    bending: str = "shell"
    pressure: float = 0.0
    pressure_mode: str = "follower"
    compression_pressure: float = 0.0
    blocks: Mapping[str, Any] = field(default_factory=dict)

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
        known = registry.blocks()
        for key, value in self.blocks.items():
            if key not in known or not isinstance(value, known[key]):
                raise ValueError(f"material block {key!r} must be one of the terms' blocks: "
                                 + ", ".join(f"{k} ({c.__name__})" for k, c in known.items()))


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
    pressure_weight : (n,) float64, optional
        Follower pressure multiplier per vertex (None: 1; 0 on leaf blades, :func:`.pressure.follower_load`).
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
    pressure_weight: np.ndarray | None = None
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
        #: ``(n,)`` a third of each vertex's rest triangles' area (the body loads' weights)
        self.vertex_area = scatter_faces(t.F, face_area / 3.0, t.n_vertices)
        built = (term.build(self) for term in registry.TERMS)
        #: the terms of this surface's energy, in the order they are summed
        self.energy_terms: list[EnergyTerm] = [x for x in built if x is not None]

    @property
    def follower(self) -> pressure.FollowerLoad | None:
        """The follower load of the last :meth:`linearise` (None before it, or without one)."""
        term = next((x for x in self.energy_terms if isinstance(x, FollowerTerm)), None)
        return None if term is None else term.follower

    @property
    def follows_shape(self) -> bool:
        """Whether a term re-linearises what follows the shape: the solver then takes sub-steps."""
        return any(term.follows_shape for term in self.energy_terms)

    @property
    def sums_to_zero(self) -> bool:
        """Whether every term's forces sum to zero (otherwise something must hold the body)."""
        return all(term.sums_to_zero(self) for term in self.energy_terms)

    def edge_stiffness(self) -> np.ndarray:
        """``(k,)`` the terms' constant edge stiffnesses at rest (the preconditioner's Laplacian)."""
        w = np.zeros(len(self.topo.E))
        for term in self.energy_terms:
            extra = term.edge_stiffness(self)
            if extra is not None:
                w = w + extra
        return w

    @property
    def free_sheet(self) -> bool:
        """An open mesh that nothing holds: no attachment, no collider (its follower load is balanced)."""
        return (not self.topo.is_closed and not len(self.attachments.vertices) and not self.colliders
                and "foundation" not in self.material.blocks)

    @property
    def uses_follower(self) -> bool:
        m = self.material
        return m.pressure_mode == "follower" and (m.pressure != 0.0 or m.compression_pressure != 0.0)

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
