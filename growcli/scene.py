"""A recipe as the engine's scene: the initial surface, the engine settings, colliders and
constraints, and the live tools, checked against the mesh before the first step.

Everything here raises :class:`growcli.exitcodes.SetupError` (exit 2) for a recipe that validated
but does not fit its mesh.
"""

from __future__ import annotations

import numpy as np

from . import recipe as rc
from .exitcodes import SetupError
from .fields import ATTACH_DIR, ATTACH_KINDS, ORIGIN, UV, attach_field
from .mechanics import colliders as col
from .mechanics.solver import SolverOptions
from .mesh import MeshError
from .simulate import Adaptive, ContactOptions, EngineConfig, RemeshOptions
from .surface import Surface


def new_scene(recipe: rc.Recipe, cfg: EngineConfig):
    """The surface and live tools (:class:`growcli.tools.ToolSet`) a fresh run starts from. Every
    refusal here is a :class:`SetupError`; ``growcli validate`` runs this too (:func:`check_setup`),
    so it refuses whatever ``growcli run`` would refuse before its first step."""
    from .tools.toolset import ToolSet

    surf = initial_surface(recipe)
    try:
        tools, surf = ToolSet.from_recipe(recipe, surf)
    except (ValueError, NotImplementedError) as e:
        raise SetupError(str(e)) from e
    surf = apply_constraints(recipe, surf)
    check_colliders_clear(cfg.colliders, surf.V)
    problem = ring_budget_problem(len(surf.V), cfg, recipe.limits)  # a mesh file's size is known only now
    if problem is not None:
        raise SetupError(f"contact.rings: {problem}")
    return surf, tools


def check_setup(recipe: rc.Recipe) -> None:
    """Refuse (:class:`SetupError`) what :func:`new_scene` refuses, writing nothing: ``growcli validate``."""
    new_scene(recipe, engine_config(recipe))


def initial_surface(recipe: rc.Recipe) -> Surface:
    """The recipe's initial mesh at rest."""
    from .primitives import load_mesh, make_primitive, primitive_uv

    m = recipe.mesh
    try:
        if isinstance(m, rc.FileMesh):
            V, F, uv = load_mesh(m.file, uv=True)
        else:
            params = m.model_dump(exclude={"shape"})
            V, F = make_primitive(m.shape, **params)
            uv = primitive_uv(m.shape, V, **params)
    except (MeshError, ValueError, FileNotFoundError) as e:
        raise SetupError(f"mesh: {e}") from e
    extent = float(np.max(np.abs(V))) if len(V) else 0.0
    if not extent <= rc.SCENE_EXTENT:  # a file's coordinates, held to the recipe's range of positions
        raise SetupError(f"mesh.file: coordinates up to {extent:g} in size, beyond the scene extent of "
                         f"{rc.SCENE_EXTENT:g} model units (docs/recipes.md, \"Ranges\"; scale the mesh)")
    surf = Surface.from_mesh(V, F)
    fields = dict(surf.fields)
    if not isinstance(m, rc.FileMesh):
        fields[ORIGIN] = surf.V.copy()  # where the output UVs come from (growcli/output/uvs.py)
    if uv is not None:  # `projection: uv` reads them on the initial mesh; a file's are also written
        fields[UV] = uv
    return surf.with_(fields=fields)


def engine_config(recipe: rc.Recipe) -> EngineConfig:
    """The engine settings a recipe asks for."""
    m, s, r = recipe.material, recipe.solver, recipe.remesh
    material = m.engine()
    solver = SolverOptions(method=s.method, tol=s.tolerance, force_tol=s.force_tolerance,
                           max_iterations=s.max_iterations, substeps=s.substeps)
    a = r.adaptive
    ad = None if a is None else Adaptive(min_edge=a.min_edge, turning=float(np.radians(a.turning)), grading=a.grading,
                                         growth_rate=a.growth_rate, until_buckled=a.until_buckled)
    remesh = (RemeshOptions(target=r.edge, split_ratio=r.split_ratio, collapse_ratio=r.collapse_ratio, every=r.every,
                            adaptive=ad) if r.enabled else None)
    c = recipe.contact
    contact = ContactOptions(distance=c.distance, stiffness=c.stiffness, rings=c.rings) if c.enabled else None
    plast = None if m.plasticity is None else (m.plasticity.threshold, m.plasticity.rate)
    return EngineConfig(material=material, solver=solver, plasticity=plast, curvature_plasticity=m.curvature_plasticity,
                        remesh=remesh, perturbation=s.perturbation, contact=contact,
                        colliders=tuple(build_collider(c) for c in recipe.colliders))


def build_collider(c) -> col.Collider:
    """A recipe collider entry as an engine collider."""
    if isinstance(c, rc.PlaneCollider):
        return col.Plane(point=c.plane.point, normal=c.plane.normal)
    if isinstance(c, rc.SphereCollider):
        return col.Sphere(center=c.sphere.center, radius=c.sphere.radius)
    if isinstance(c, rc.BoxCollider):
        return col.Box(center=c.box.center, half_extents=0.5 * np.asarray(c.box.size, dtype=float))
    return col.Capsule(a=c.capsule.a, b=c.capsule.b, radius=c.capsule.radius)


def check_colliders_clear(colliders, V: np.ndarray) -> None:
    """Refuse a start inside a collider: the cheapest way out of the penalty is often to carry the
    whole free sheet away from the solid, not to push it to the nearest surface."""
    for i, c in enumerate(colliders):
        d, _ = c.signed_distance(V)
        inside = np.flatnonzero(d < 0)
        if len(inside):
            v = int(inside[0])
            kind = type(c).__name__.lower()
            raise SetupError(f"colliders.{i}.{kind}: {len(inside)} vertices of the initial mesh start inside it "
                             f"(first: vertex {v} at {np.round(V[v], 4).tolist()}); move the collider or the mesh")


def apply_constraints(recipe: rc.Recipe, surf: Surface) -> Surface:
    """Mark attached vertices in the ``attach_*`` fields (remeshing carries them)."""
    from .selectors import region_mask, selector_point

    n = len(surf.V)
    fields = dict(surf.fields)
    for i, entry in enumerate(recipe.constraints):
        kind = next(k for k in ATTACH_KINDS if getattr(entry, k, None) is not None)
        body = getattr(entry, kind)
        where = f"constraints.{i}.{kind}.select"
        try:
            if isinstance(body.select, (rc.PointSel, rc.ApexSel, rc.VertexSel)):
                f, b = selector_point(body.select, surf.V, surf.F, where)
                mask = np.zeros(n, dtype=bool)
                mask[surf.F[f, int(np.argmax(b))]] = True  # the corner nearest the point
            else:
                # a soft mask region selects where it is at least one half
                mask = region_mask(body.select, surf.V, surf.F, where, surf.fields.get(UV)) >= 0.5
        except ValueError as e:
            raise SetupError(str(e)) from e
        if not mask.any():
            raise SetupError(f"{where}: selects no vertex")
        name = attach_field(kind)
        fields[name] = fields.get(name, np.zeros(n, dtype=bool)) | mask
        if kind != "pin":
            d = np.asarray(body.normal if kind == "plane" else body.direction, dtype=float)
            dirs = fields.get(ATTACH_DIR, np.zeros((n, 3)))
            dirs[mask] = d / np.linalg.norm(d)
            fields[ATTACH_DIR] = dirs
    return surf.with_(fields=fields)


def ring_budget_problem(n: int, cfg: EngineConfig, limits) -> str | None:
    """Self-contact rebuilds its neighbour table on every step's mesh: what is wrong with one over
    budget, before it is built (the initial primitive mesh was checked at validation), else None."""
    if cfg.contact is None:
        return None
    e = rc.ring_entries(n, cfg.contact.rings)
    if e > limits.max_ring_entries:
        return (f"contact budget exceeded: {cfg.contact.rings} rings on {n:,} vertices take about {e:,} "
                f"neighbour entries to build > limits.max_ring_entries = {limits.max_ring_entries:,}")
    return None
