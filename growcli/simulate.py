"""The growth step: grow the reference state, solve for the shape, relax, remesh.

:func:`step` is the engine's one entry point; the recipe time loop calls it once per time step with
the growth field its tools produce.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import growth
from .mechanics import bending, shell
from .mechanics.objective import Material, Objective
from .mechanics.solver import SolverOptions, SolveReport, solve
from .fields import BIRTH, LEAF, attach_field
from .mesh import edge_lengths, vertex_normals
from .surface import Surface


@dataclass(frozen=True)
class RemeshOptions:
    """Remeshing settings: keep current edge lengths within ``[collapse, split] · target``."""

    target: float
    split_ratio: float = 4.0 / 3.0
    collapse_ratio: float = 0.6  # below split_ratio / 2: see growcli.recipe.Remesh
    every: int = 1
    deadline: float | None = None  # time.perf_counter() past which remeshing stops (limits.max_seconds)
    max_vertices: int | None = None  # vertices past which remeshing stops (limits.max_vertices)

    def __post_init__(self):
        if not self.target > 0:
            raise ValueError("remesh target edge length must be > 0")
        if not 0 < self.collapse_ratio < 1 < self.split_ratio:
            raise ValueError("remesh needs 0 < collapse_ratio < 1 < split_ratio")


@dataclass(frozen=True)
class ContactOptions:
    """Self-contact repulsion: distance ``d0`` (length) and stiffness relative to ``Y t / h``."""

    distance: float
    stiffness: float = 10.0
    rings: int = 3


@dataclass(frozen=True)
class EngineConfig:
    """Everything the engine needs besides the state and the growth field.

    Attributes
    ----------
    material : Material
    solver : SolverOptions
    plasticity : (float, float) or None
        ``(threshold a, rate k)`` of the rest-length relaxation.
    curvature_plasticity : float
        Rate of the rest-curvature relaxation ``H̄ ← (1−k) H̄ + k H``.
    remesh : RemeshOptions or None
    perturbation : float
        Symmetry-breaking normal noise per step, relative to the mean rest edge length.
    contact : ContactOptions or None
    colliders : tuple of growcli.mechanics.colliders.Collider
    count_intersections : bool
        Report intersecting triangle pairs after each solve (costs a spatial hash pass).
    """

    material: Material = field(default_factory=Material)
    solver: SolverOptions = field(default_factory=SolverOptions)
    plasticity: tuple[float, float] | None = None
    curvature_plasticity: float = 0.0
    remesh: RemeshOptions | None = None
    perturbation: float = 1e-6
    contact: ContactOptions | None = None
    colliders: tuple = ()
    count_intersections: bool = False


@dataclass(frozen=True)
class StepReport:
    """What one growth step did."""

    solve: SolveReport
    remesh: dict
    intersections: int | None
    seconds: float

    def as_dict(self) -> dict:
        return {"solve": self.solve.as_dict(), "remesh": self.remesh, "intersections": self.intersections,
                "seconds": self.seconds}


def build_objective(surf: Surface, cfg: EngineConfig, stiffness: np.ndarray | None = None) -> Objective:
    """The energy of ``surf``'s current reference state under ``cfg``; ``stiffness : (n,)``
    multiplies ``young`` per vertex (None: 1 everywhere)."""
    contact = None
    if cfg.contact is not None:
        from .mechanics.contact import SelfContact

        m = cfg.material
        k = cfg.contact.stiffness * m.young * m.thickness / float(surf.rest_len.mean())
        links = None
        if LEAF in surf.fields:  # blades are welded to their stem at their base rows
            from .tools.leaves import weld_links

            links = weld_links(surf.V, surf.fields[LEAF], surf.fields.get(attach_field("pin")))
        contact = SelfContact(surf.F, len(surf.V), cfg.contact.distance, k, rings=cfg.contact.rings, links=links)
    face_stiff = None if stiffness is None else stiffness[surf.F].mean(axis=1)
    return Objective(surf.topo, surf.rest_len, surf.rest_H, cfg.material, attachments=surf.attachments(),
                     colliders=tuple(cfg.colliders), contact=contact, face_stiffness=face_stiff,
                     vertex_stiffness=stiffness, rest_b=surf.rest_b)


def relax(surf: Surface, cfg: EngineConfig, rng: np.random.Generator | None = None,
          stiffness: np.ndarray | None = None) -> tuple[Surface, SolveReport]:
    """Solve for the equilibrium shape of ``surf``'s reference state (no growth, no remeshing)."""
    obj = build_objective(surf, cfg, stiffness)
    V, report = solve(obj, surf.V, cfg.solver, rng)
    if cfg.colliders:
        from .mechanics.colliders import project_out

        V = project_out(V, cfg.colliders)
    return surf.with_(V=V), report


def step(surf: Surface, logM: np.ndarray, dt: float, cfg: EngineConfig, rng: np.random.Generator,
         step_index: int = 0, time_end: float | None = None,
         stiffness: np.ndarray | None = None, dK: np.ndarray | None = None) -> tuple[Surface, StepReport]:
    """One growth step: grow -> perturb -> solve -> plasticity -> remesh.

    Parameters
    ----------
    surf : Surface
    logM : (n, 3, 3) float64
        Growth field (see :mod:`growcli.growth`), per unit time.
    dt : float
    cfg : EngineConfig
    rng : numpy.random.Generator
        The run's generator (symmetry breaking); same seed, same result.
    step_index : int
        Remeshing runs on steps where ``step_index % remesh.every == 0``.
    time_end : float, optional
        Recipe time at the end of the step (default ``(step_index + 1) * dt``): the birth time
        (field ``birth``) of the vertices this step's remeshing creates.
    stiffness : (n,) float64, optional
        Multiplier of ``young`` per vertex for this step's solve (rigid, stiffer regions).
    dK : (n, 3, 3) float64, optional
        Rate of the rest second fundamental form (the tools' ``bend``, :func:`growcli.growth.grow_rest_form`),
        per unit time; the rest mean curvature takes its half tangent trace. None: 0.

    Returns
    -------
    Surface, StepReport
    """
    t0 = time.perf_counter()
    topo = surf.topo
    dH = None if dK is None else growth.mean_bend_rate(dK, vertex_normals(surf.V, surf.F))
    rest_len, rest_H = growth.grow(surf.V, surf.F, topo.E, surf.rest_len, surf.rest_H, logM, dt, dH)
    rest_b = growth.grow_rest_form(surf.V, topo, surf.rest_form(), surf.rest_len, rest_len, logM, dt, dK)
    V = surf.V
    if cfg.perturbation > 0:
        V = growth.perturb(V, vertex_normals(V, surf.F), cfg.perturbation * float(rest_len.mean()), rng)
        locked = surf.locked()
        V[locked] = surf.V[locked]
    grown = surf.with_(V=V, rest_len=rest_len, rest_H=rest_H, rest_b=rest_b, fields=dict(surf.fields))
    grown, report = relax(grown, cfg, rng, stiffness)
    if cfg.plasticity is not None:
        a, k = cfg.plasticity
        grown.rest_len = growth.plasticity(grown.rest_len, edge_lengths(grown.V, topo.E), a, k)
    if cfg.curvature_plasticity:
        H = bending.mean_curvature(grown.V, topo, grown.rest_len)
        grown.rest_H = growth.curvature_plasticity(grown.rest_H, H, cfg.curvature_plasticity)
        grown.rest_b = growth.curvature_plasticity(grown.rest_b, shell.second_form(grown.V, topo),
                                                   cfg.curvature_plasticity)
    remesh_stats: dict = {}
    if cfg.remesh is not None and step_index % cfg.remesh.every == 0:
        born_at = (step_index + 1) * dt if time_end is None else time_end
        grown, remesh_stats = remesh_surface(grown, cfg.remesh, born_at)
    inter = None
    if cfg.count_intersections:
        from .mechanics.contact import count_intersections

        inter = int(count_intersections(grown.V, grown.F))
    return grown, StepReport(solve=report, remesh=remesh_stats, intersections=inter,
                             seconds=time.perf_counter() - t0)


def remesh_surface(surf: Surface, opts: RemeshOptions, time: float | None = None) -> tuple[Surface, dict]:
    """Remesh ``surf`` to ``opts.target``, carrying its reference state, fields and anchors.

    Fields are interpolated (a collapse's merged vertex gets the mean ``birth``), except that the
    vertices a split creates are born at ``time`` (field ``birth``, when given and present)."""
    from .remesh import remesh

    res = remesh(surf.V, surf.F, surf.rest_len, surf.rest_H, opts.target, fields=surf.fields,
                 anchor_face=surf.anchor_face, anchor_bary=surf.anchor_bary, locked=surf.locked(),
                 split_ratio=opts.split_ratio, collapse_ratio=opts.collapse_ratio, deadline=opts.deadline,
                 max_vertices=opts.max_vertices, rest_b=surf.rest_form())
    fields = res.fields
    if time is not None and BIRTH in fields and res.born.any():
        fields[BIRTH] = np.where(res.born, float(time), fields[BIRTH])
    out = Surface(V=res.V, F=res.F, rest_len=res.rest_len, rest_H=res.rest_H, rest_b=res.rest_b, fields=fields,
                  anchor_face=res.anchor_face, anchor_bary=res.anchor_bary)
    return out, res.stats
