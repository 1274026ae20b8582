"""The growth step: grow the reference state, solve for the shape, relax, remesh.

:func:`step` is the engine's one entry point; the recipe time loop calls it once per time step with
the growth field its tools produce.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from . import growth
from .mechanics import bending, shell
from .mechanics.objective import Material, Objective
from .mechanics.solver import SolverOptions, SolveReport, solve
from .mechanics.ties import TIE_STIFFNESS, Tied
from .fields import BIRTH, EDGE_SCALE, LEAF, THICKNESS
from .mesh import edge_lengths, vertex_normals
from .streams import Streams
from .surface import Surface


@dataclass(frozen=True)
class Adaptive:
    """Sizing field settings (:func:`growcli.remeshing.sizing.sizing_field`): ``target`` is the flat, still size."""

    min_edge: float
    turning: float = float(np.radians(15.0))  # radians
    grading: float = 1.5
    growth_rate: float | None = None
    until_buckled: bool = False  # growth term only where still flat (sizing.flatness)


@dataclass(frozen=True)
class RemeshOptions:
    """Remeshing settings: keep current edge lengths within ``[collapse, split] · target``."""

    target: float
    split_ratio: float = 4.0 / 3.0
    collapse_ratio: float = 0.6  # below split_ratio / 2: see growcli.recipe.Remesh
    every: int = 1
    deadline: float | None = None  # time.perf_counter() past which remeshing stops (limits.max_seconds)
    max_vertices: int | None = None  # vertices past which remeshing stops (limits.max_vertices)
    adaptive: Adaptive | None = None  # None: every edge near ``target``

    def __post_init__(self):
        if not self.target > 0:
            raise ValueError("remesh target edge length must be > 0")
        if self.adaptive is not None and not 0 < self.adaptive.min_edge <= self.target:
            raise ValueError("adaptive remeshing needs 0 < min_edge <= target")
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
    max_cuts : int
        How many times a failed step is redone with its growth halved again (see :func:`step`).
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
    max_cuts: int = 2


@dataclass(frozen=True)
class StepReport:
    """What one growth step did."""

    solve: SolveReport
    remesh: dict
    intersections: int | None
    seconds: float
    substeps: int = 1  # growth sub-steps the kept attempt was solved in
    cuts: int = 0  # attempts redone after a failed one, the k-th with its growth in 2**k sub-steps
    crossed: int = 0  # intersecting triangle pairs the kept attempt's solves added (contact on; else 0)

    def as_dict(self) -> dict:
        return {"solve": self.solve.as_dict(), "remesh": self.remesh, "intersections": self.intersections,
                "seconds": self.seconds, "substeps": self.substeps, "cuts": self.cuts, "crossed": self.crossed}


#: What ties pairs of vertices together: called on the surface about to be solved, it returns
#: ``(k, 2) int64`` vertex pairs ``(a, b)``, or None for none (the caller's scene owns the pairs:
#: :meth:`growcli.tools.ToolSet.ties` ties a blade's base row to its stem). In the solve ``a`` keeps
#: its offset from ``b`` (a tie energy, :mod:`growcli.mechanics.ties`) and self-contact leaves the pair alone.
Ties = Callable[[Surface], "np.ndarray | None"]


def build_objective(surf: Surface, cfg: EngineConfig, stiffness: np.ndarray | None = None,
                    ties: Ties | None = None) -> Objective:
    """The energy of ``surf``'s current reference state under ``cfg``; ``stiffness : (n,)``
    multiplies ``young`` per vertex (None: 1 everywhere), and a ``thickness`` field the material's
    thickness (membrane ``∝ t``, bending ``∝ t³``); ``ties`` gives the vertex pairs tied in
    the solve at their current offsets, which self-contact exempts (:data:`Ties`)."""
    m = cfg.material
    links = None if ties is None else ties(surf)
    tied = None if links is None or not len(links) else Tied.at(surf.V, links, TIE_STIFFNESS * m.young * m.thickness)
    contact = None
    if cfg.contact is not None:
        from .mechanics.contact import SelfContact

        k = cfg.contact.stiffness * m.young * m.thickness / float(surf.rest_len.mean())
        contact = SelfContact(surf.F, len(surf.V), cfg.contact.distance, k, rings=cfg.contact.rings, links=links)
    bend_stiff = stiffness
    if (tau := surf.fields.get(THICKNESS)) is not None:  # thinner parts (leaf blades): Y t and Y t³ scale
        tau = np.asarray(tau, dtype=np.float64)
        base = np.ones(len(surf.V)) if stiffness is None else stiffness
        stiffness, bend_stiff = base * tau, base * tau**3
    face_stiff = None if stiffness is None else stiffness[surf.F].mean(axis=1)
    # a blade is a lamina with the outside on both sides: the stem's pressure does not push it
    lid = surf.fields.get(LEAF)
    weight = None if lid is None or not (np.rint(lid) > 0).any() else (np.rint(lid) == 0).astype(np.float64)
    return Objective(surf.topo, surf.rest_len, surf.rest_H, cfg.material, attachments=surf.attachments(),
                     colliders=tuple(cfg.colliders), contact=contact, face_stiffness=face_stiff,
                     vertex_stiffness=bend_stiff, rest_b=surf.rest_b, pressure_weight=weight, tied=tied)


def relax(surf: Surface, cfg: EngineConfig, rng: Streams | None = None,
          stiffness: np.ndarray | None = None, ties: Ties | None = None,
          test: bool = True) -> tuple[Surface, SolveReport]:
    """Solve for the equilibrium shape of ``surf``'s reference state (no growth, no remeshing); the
    stability test (``test``, :func:`growcli.mechanics.solver.solve`) draws from ``rng("stability")``
    (None: the solver's default stream)."""
    obj = build_objective(surf, cfg, stiffness, ties)
    V, report = solve(obj, surf.V, cfg.solver, None if rng is None else rng("stability"), test)
    if cfg.colliders:
        from .mechanics.colliders import project_out

        V = project_out(V, cfg.colliders)
    return surf.with_(V=V), report


def step(surf: Surface, logM: np.ndarray, dt: float, cfg: EngineConfig, rng: Streams,
         step_index: int = 0, time_end: float | None = None,
         stiffness: np.ndarray | None = None, dK: np.ndarray | None = None,
         ties: Ties | None = None, test: bool = True) -> tuple[Surface, StepReport]:
    """One growth step: (grow -> perturb -> solve) per growth sub-step -> plasticity -> remesh.

    An attempt fails when a solve ends on the iteration cap or stalls (:data:`UNSETTLED`) or, with
    contact on, when a solve leaves
    more intersecting triangle pairs than the step started with (folds that passed through each
    other: contact's penalty is finite, and a large step can carry a fold through it).
    The step is first solved whole. If it fails, the step is redone from
    the state before it (shape, reference state and the streams' state) with its growth split
    into ``2ᵏ`` sub-steps of ``dt / 2ᵏ``, ``k = 1 … cfg.max_cuts``, until an attempt does not fail,
    which is kept. An attempt is abandoned at its first failed solve, and the cutting
    stops when that is the attempt's first sub-step (a step half as large fails too: the step's size
    is not what stops the solve, as on a buckled rim that needs thousands of iterations whatever
    the growth); then the whole step's result is kept, and reported capped, stalled or ``crossed``. Each sub-step
    grows by the same rates (``logM``, ``dK``: the tools' mean rates over the whole step, as the
    caller computed them) over its share of ``dt``, measured on the step's start shape as the whole
    step is, so the step's growth is applied once in total: the same reference state as the uncut
    step's, except that an edge whose two tips grow at different rates takes the mean of their
    expansions per sub-step, which is not multiplicative in dt (0.6 % at a spot's border in
    tests/test_solver.py; a finer integration of the same growth).
    Plasticity and remeshing run once, after the last sub-step.

    Parameters
    ----------
    surf : Surface
    logM : (n, 3, 3) float64
        Growth field (see :mod:`growcli.growth`), per unit time.
    dt : float
    cfg : EngineConfig
    rng : growcli.streams.Streams
        The run's streams: ``perturbation`` (symmetry breaking) and ``stability`` (the solver's
        saddle test); same seed, same result.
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
    ties : Ties, optional
        The vertex pairs self-contact exempts, asked of each solved surface (None: none).
    test : bool
        Test the solved shapes' stability (and leave saddles); flat shapes are tested whatever it
        says (:func:`growcli.mechanics.solver.solve`). The run sets it on the steps that end a frame.

    Returns
    -------
    Surface, StepReport
    """
    t0 = time.perf_counter()
    topo = surf.topo
    start = rng.state()
    before = None
    if cfg.contact is not None:
        from .mechanics.contact import count_intersections

        before = count_intersections(surf.V, surf.F)
    grown, reports, crossed = _grow_and_solve(surf, logM, dt, 1, cfg, rng, stiffness, dK, ties, before, test)
    spent = list(reports)
    cuts = 0
    if _failed(reports, crossed) and cfg.max_cuts:
        after_whole = rng.state()
        for cuts in range(1, cfg.max_cuts + 1):
            rng.restore(start)
            trial, tried, crossing = _grow_and_solve(surf, logM, dt, 2**cuts, cfg, rng, stiffness, dK, ties, before,
                                                     test, until_failed=True)
            spent += tried
            if not _failed(tried, crossing):
                grown, reports, crossed = trial, tried, crossing
                break
            if len(tried) == 1:
                break  # a step half as large fails too: its size is not what stops the solve
        if _failed(reports, crossed):  # no cut succeeded: keep the whole step, reported failed
            rng.restore(after_whole)
    report = _combined(reports, spent)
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
        grown, remesh_stats = remesh_surface(grown, cfg.remesh, born_at, logM)
    inter = None
    if cfg.count_intersections:
        from .mechanics.contact import count_intersections

        inter = int(count_intersections(grown.V, grown.F))
    return grown, StepReport(solve=report, remesh=remesh_stats, intersections=inter,
                             seconds=time.perf_counter() - t0, substeps=len(reports), cuts=cuts, crossed=crossed)


#: Solver stops that are not an equilibrium: the iteration cap, and a line search that found no
#: lower energy while the forces were above the tolerance.
UNSETTLED = ("max_iterations", "stalled")


def _failed(reports: list[SolveReport], crossed: int) -> bool:
    return crossed > 0 or reports[-1].stop in UNSETTLED


def _grow_and_solve(surf: Surface, logM, dt: float, parts: int, cfg: EngineConfig, rng, stiffness,
                    dK, ties, before: int | None, test: bool,
                    until_failed: bool = False) -> tuple[Surface, list[SolveReport], int]:
    """``surf`` grown over ``dt`` in ``parts`` equal sub-steps, each perturbed and solved, and the
    intersecting triangle pairs its solves added to the ``before`` the step started with (None: not
    counted, 0); with ``until_failed``, abandoned after the first sub-step that caps or adds some."""
    grown = surf
    reports = []
    crossed = 0
    locked = surf.locked()
    # measured on the step's start shape, on which the tools made ``logM`` and ``dK`` (their frames)
    dH = None if dK is None else growth.mean_bend_rate(dK, vertex_normals(surf.V, surf.F))
    for _ in range(parts):
        rest_len, rest_H = growth.grow(surf.V, surf.F, surf.topo.E, grown.rest_len, grown.rest_H, logM,
                                       dt / parts, dH)
        rest_b = growth.grow_rest_form(surf.V, surf.topo, grown.rest_form(), grown.rest_len, rest_len, logM,
                                       dt / parts, dK)
        V = grown.V
        if cfg.perturbation > 0:
            V = growth.perturb(V, vertex_normals(V, grown.F), cfg.perturbation * float(rest_len.mean()),
                                rng("perturbation"))
            V[locked] = grown.V[locked]
        grown = grown.with_(V=V, rest_len=rest_len, rest_H=rest_H, rest_b=rest_b, fields=dict(grown.fields))
        grown, rep = relax(grown, cfg, rng, stiffness, ties, test)
        reports.append(rep)
        if before is not None:
            from .mechanics.contact import count_intersections

            crossed = max(0, count_intersections(grown.V, grown.F) - before)
        if until_failed and _failed(reports, crossed):
            break
    return grown, reports, crossed


def _combined(kept: list[SolveReport], spent: list[SolveReport]) -> SolveReport:
    """One report for a step: the work of every attempt (``spent``); the escapes of the kept attempt
    and the state of its last solve, and its stop rule, except that a capped (else a stalled)
    sub-step makes the step capped (stalled)."""
    last = kept[-1]
    stop = next((u for u in UNSETTLED if any(r.stop == u for r in kept)), last.stop)
    return replace(last, stop=stop, iterations=sum(r.iterations for r in spent),
                   evaluations=sum(r.evaluations for r in spent), escapes=sum(r.escapes for r in kept),
                   seconds=sum(r.seconds for r in spent), energy_seconds=sum(r.energy_seconds for r in spent),
                   probe_seconds=sum(r.probe_seconds for r in spent))


def remesh_surface(surf: Surface, opts: RemeshOptions, time: float | None = None,
                   logM: np.ndarray | None = None) -> tuple[Surface, dict]:
    """Remesh ``surf`` to ``opts.target`` (or its sizing field), carrying its reference state, fields and anchors.

    Fields are interpolated (a collapse's merged vertex gets the mean ``birth``), except that the
    vertices a split creates are born at ``time`` (field ``birth``, when given and present).
    ``logM : (n, 3, 3)``, the step's growth rate, feeds the sizing field's growth term."""
    from .remeshing import sizing
    from .remeshing.remesh import remesh

    target: float | np.ndarray = opts.target
    if (ad := opts.adaptive) is not None:
        shape = sizing.vertex_curvature(surf.V, surf.topo)
        # the rest form, not rest_H: under `shell` the rest curvature lives in rest_b (b̄ = H̄ ā otherwise)
        kappa = np.maximum(shape, sizing.rest_curvature(surf.topo, surf.rest_len, surf.rest_form()))
        rate = None if logM is None or ad.growth_rate is None else sizing.growth_rate(logM)
        flat = sizing.flatness(shape, edge=opts.target, turning=ad.turning) if ad.until_buckled else None
        target = sizing.sizing_field(kappa, rate, surf.topo.E, edge=opts.target, min_edge=ad.min_edge,
                                     turning=ad.turning, grading=ad.grading, growth_rate=ad.growth_rate, flat=flat)
    if (scale := surf.fields.get(EDGE_SCALE)) is not None:  # parts meshed finer (a blade's triangle budget)
        target = target * np.asarray(scale, dtype=np.float64)
    res = remesh(surf.V, surf.F, surf.rest_len, surf.rest_H, target, fields=surf.fields,
                 anchor_face=surf.anchor_face, anchor_bary=surf.anchor_bary, locked=surf.locked(),
                 split_ratio=opts.split_ratio, collapse_ratio=opts.collapse_ratio, deadline=opts.deadline,
                 max_vertices=opts.max_vertices, rest_b=surf.rest_form())
    fields = res.fields
    if time is not None and BIRTH in fields and res.born.any():
        fields[BIRTH] = np.where(res.born, float(time), fields[BIRTH])
    out = Surface(V=res.V, F=res.F, rest_len=res.rest_len, rest_H=res.rest_H, rest_b=res.rest_b, fields=fields,
                  anchor_face=res.anchor_face, anchor_bary=res.anchor_bary)
    return out, res.stats
