"""What a run writes and reports: each frame's meshes and manifest entry, the final meshes, LODs and
preview, and the warnings a frame carries (not an equilibrium, a self-intersecting mesh).

Layout of ``DIR/<name>/``: ``manifest.json``, ``<name>.<fmt>`` (final mesh per format),
``<name>_LOD1.<fmt>`` (``output.lod_names``), ``<name>.png`` (preview), ``frames/<name>.0001.<fmt>``
... (every format). Every written mesh is moved to its ``output.pivot`` (:mod:`growcli.output.pivot`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from . import recipe as rc
from .checkpoint import Totals
from .exitcodes import RunFailed
from .fields import BIRTH, BRANCH, LEAF, OUTPUT_ATTRIBUTES
from .mesh import edge_lengths
from .output import meshfile
from .output.pivot import pivot_offset
from .parts import vertex_parts
from .tools.petals import petal_ids
from .surface import Surface


def vertex_attributes(surf: Surface, tools, names, time_: float) -> dict[str, np.ndarray]:
    """Per-vertex output attributes: growth rate, strain, age (``time_`` less the vertex's birth
    time: 0 for a vertex a split made at ``time_``), rest/current length ratio, part code,
    blade number (:mod:`growcli.parts`) and branch order."""
    out = {}
    if not names:
        return out
    topo = surf.topo
    n = len(surf.V)
    L = edge_lengths(surf.V, topo.E)
    deg = np.bincount(topo.E.ravel(), minlength=n).astype(float)

    def vmean(x):
        return (np.bincount(topo.E[:, 0], x, n) + np.bincount(topo.E[:, 1], x, n)) / np.maximum(deg, 1)

    for name in names:
        if name == "growth":
            out[name] = tools.fields(surf)["growth"]
        elif name == "strain":
            out[name] = vmean(L / surf.rest_len - 1.0)
        elif name == "age":
            out[name] = time_ - surf.fields.get(BIRTH, np.zeros(n))
        elif name == "rest_ratio":
            out[name] = vmean(surf.rest_len / L)
        elif name == "part":
            out[name] = vertex_parts(surf.fields, n, petal_ids(tools))
        elif name == "leaf_id":
            out[name] = np.rint(surf.fields.get(LEAF, np.zeros(n)))
        elif name == "branch":
            out[name] = np.asarray(surf.fields.get(BRANCH, np.zeros(n)), dtype=np.float64)
        else:
            raise ValueError(f"output attribute {name!r} is not one of {', '.join(OUTPUT_ATTRIBUTES)}")
    return out


def file_info(recipe: rc.Recipe, time_: float) -> meshfile.FileInfo:
    """Units and provenance written into every mesh file of a run."""
    from . import __version__

    return meshfile.FileInfo(meters_per_unit=recipe.output.meters_per_unit,
                       provenance={"name": recipe.name, "recipe_sha256": recipe.sha256, "seed": int(recipe.seed),
                                   "growcli": __version__, "time": round(float(time_), 12)})


def surface_uv(recipe: rc.Recipe, surf: Surface) -> np.ndarray | None:
    """The UVs written for ``surf`` (:func:`growcli.output.uvs.output_uv`)."""
    from .output.uvs import output_uv

    m = recipe.mesh
    if isinstance(m, rc.FileMesh):
        return output_uv(None, {}, surf.fields)
    return output_uv(m.shape, m.model_dump(exclude={"shape"}), surf.fields)


def write_frame(recipe, out_dir: Path, surf: Surface, tools, index: int, time_: float, since: Totals, manifest,
                write: bool, progress) -> list[Path]:
    """Frame ``index``'s entry in the manifest (with the solver totals ``since`` the last frame) and,
    when ``write``, its meshes (and preview with ``output.preview.every_frame``); returns the paths."""
    if not write:
        return []
    attrs = vertex_attributes(surf, tools, recipe.output.attributes, time_)
    uv, info = surface_uv(recipe, surf), file_info(recipe, time_)
    paths = [meshfile.frame_path(out_dir, recipe.name, index, fmt) for fmt in recipe.output.formats]
    V = surf.V + pivot_offset(surf.V, recipe.output.pivot)
    for path in paths:
        meshfile.write_mesh(path, V, surf.F, attrs, uv=uv, info=info)
    path = paths[0]
    extra = {"files": paths} if len(paths) > 1 else {}
    pv = recipe.output.preview
    if pv.enabled and pv.every_frame:
        from .output.preview import blade_faces, render, write_image

        picture = path.with_suffix("." + pv.format)
        write_image(picture, render(surf.V, surf.F, size=pv.size, sheets=blade_faces(surf.fields, surf.F)))
        paths.append(picture)
    from .mechanics.contact import count_intersections
    from .remeshing.remesh import mesh_quality

    q = mesh_quality(surf.V, surf.F)
    manifest.add_frame(index=index, time=time_, path=path, vertices=len(surf.V), faces=len(surf.F),
                       energy=since.energy, iterations=since.iterations, stop=since.stop, seconds=since.seconds,
                       capped_steps=since.capped, cut_steps=since.cut_steps, crossed_steps=since.crossed_steps,
                       escapes=since.escapes,
                       lowest_curvature=since.lowest_curvature, intersections=count_intersections(surf.V, surf.F),
                       min_angle_deg=q["min_angle_deg"], max_valence=q["max_valence"], **extra)
    progress.event("frame", index=index, time=round(time_, 9), vertices=len(surf.V), path=str(path))
    return paths


def write_final(recipe, out_dir, surf, tools, time_: float, safe_point=lambda: None) -> tuple[Path, dict]:
    """The final meshes, LODs and preview; ``safe_point()`` after each (where a signal stops them)."""
    out = recipe.output
    for j, ratio in enumerate(out.lod):  # before any final file: a failed run leaves no final mesh
        problem = meshfile.lod_problem(ratio, len(surf.F))
        if problem:
            raise RunFailed(f"output.lod.{j}: on the final mesh: {problem}")
    attrs = vertex_attributes(surf, tools, out.attributes, time_)
    uv, info = surface_uv(recipe, surf), file_info(recipe, time_)
    V = surf.V + pivot_offset(surf.V, out.pivot)  # the LODs share the final mesh's offset
    paths = []
    for fmt in out.formats:
        p = out_dir / f"{recipe.name}.{fmt}"
        meshfile.write_mesh(p, V, surf.F, attrs, uv=uv, info=info)
        paths.append(p)
        safe_point()
    extra = {"outputs": paths, "vertices": len(surf.V), "faces": len(surf.F)}
    if out.lod:
        extra["lods"] = meshfile.write_lods(out_dir, recipe.name, V, surf.F, out.lod, out.formats, attrs, uv=uv,
                                      info=info, naming=out.lod_names)
        safe_point()
    if out.preview.enabled:
        from .output.preview import blade_faces, render, write_image

        pv = out_dir / f"{recipe.name}.{out.preview.format}"
        picture = render(surf.V, surf.F, size=out.preview.size, sheets=blade_faces(surf.fields, surf.F))
        safe_point()  # a signal during the render stops the run here
        write_image(pv, picture)
        extra["preview"] = pv
    return paths[0], extra


def check_capped(recipe, since: Totals, what: str, warnings: list[str], progress) -> None:
    """Steps whose solve ended on the iteration cap, or stalled (no step lowered the energy while
    the forces were above the tolerance: a solve that cannot move ends where it started), are not
    equilibria, and steps whose folds passed through each other are not assets: a warning per frame,
    on stderr and in the manifest (status ``done_with_warnings``), never plain success."""
    if since.capped:
        cap = recipe.solver.max_iterations
        text = f"{what}: {since.capped} step{'s' * (since.capped != 1)} ended on the iteration cap " \
               f"(solver.max_iterations = {cap}): not an equilibrium"
        warnings.append(text)
        print(f"growcli run: warning: {recipe.name}: {text}", file=sys.stderr, flush=True)
        progress.event("warning", capped_steps=since.capped, where=what)
    if since.stalled:
        text = f"{what}: {since.stalled} step{'s' * (since.stalled != 1)} stalled (no step lowered the energy " \
               "before the solver's tolerances were met): not an equilibrium"
        warnings.append(text)
        print(f"growcli run: warning: {recipe.name}: {text}", file=sys.stderr, flush=True)
        progress.event("warning", stalled_steps=since.stalled, where=what)
    if since.crossed_steps:
        n = since.crossed_steps
        text = f"{what}: {n} step{'s' * (n != 1)} passed folds through each other (more intersecting triangle " \
               "pairs after the solve than before it) and no cut step avoided it"
        warnings.append(text)
        print(f"growcli run: warning: {recipe.name}: {text}", file=sys.stderr, flush=True)
        progress.event("warning", crossed_steps=n, where=what)


def check_intersections(recipe, surf: Surface, index: int, time_: float, warnings: list[str], progress) -> None:
    """A frame whose mesh self-intersects is not an asset: a warning on stderr and in the manifest
    (``limits.intersections: warn``), a failure (``fail``), or nothing (``allow``)."""
    policy = recipe.limits.intersections
    if policy == "allow":
        return
    from .mechanics.contact import count_intersections

    n = int(count_intersections(surf.V, surf.F))
    if n == 0:
        return
    what = f"frame {index} (t={time_:g}): the mesh self-intersects ({n} pairs of triangles)"
    if policy == "fail":
        raise RunFailed(f"{what}; limits.intersections = fail")
    # repeated per frame in the manifest, once per frame on stderr (even with --quiet)
    warnings.append(what)
    print(f"growcli run: warning: {recipe.name}: {what}", file=sys.stderr, flush=True)
    progress.event("warning", frame=index, time=round(time_, 9), intersections=n)
