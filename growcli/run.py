"""`growcli run`: a recipe through the time loop, into a run folder.

Per step: growth field from the tools -> :func:`growcli.simulate.step` (grow, solve, plasticity,
remesh) -> events -> rules (:mod:`growcli.rules`) -> frames. Every frame writes its mesh (when
``--frames`` selects it), a manifest entry and a checkpoint of the full state, so ``--resume``
continues a killed run and ends byte-identical to an uninterrupted one.

Layout of ``DIR/<name>/``: ``manifest.json``, ``<name>.<fmt>`` (final mesh per format),
``<name>_LOD1.<fmt>`` (``output.lod_names``), ``<name>.png`` (preview), ``frames/<name>.0001.<fmt>``
... (every format), ``checkpoint.npz`` (``output.final_only``: no frames, and the checkpoint removed
at success). Every written mesh is moved to its ``output.pivot`` (:mod:`growcli.pivot`). The run holds
the folder locked for its life, and its manifest lists every file it writes; a fresh run into a folder
that holds an earlier run first moves that run's files to ``DIR/<name>.previous/`` (replacing an older
one there) and refuses to start when either folder holds anything else (growcli/runfolder.py).

SIGINT and SIGTERM (what render-farm schedulers send on pre-emption) are noted during setup and
stop the run at the end of the step under way: the state is checkpointed there, the manifest says
``interrupted``, and the exit code is 130 or 143; ``--resume`` continues byte-identical. During the
final writes a signal stops them after the file under way (the checkpoint covers them); once they
are on disk the run has completed and a signal no longer changes that. A second signal stops at once (the last frame's
checkpoint stays). stdout gets the paths written, one per line, or one JSON object with
``--log-format json``; progress and messages go to stderr.
"""

from __future__ import annotations

import json
import math
import signal
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from .output import state as io
from .output import runfolder
from . import recipe as rc
from .exitcodes import Exit
from .fields import ATTACH_DIR, ATTACH_KINDS, BIRTH, ORIGIN, UV, attach_field
from .mechanics import colliders as col
from .mechanics.foundation import Foundation
from .mechanics.gravity import Gravity
from .mechanics.objective import Material
from .mechanics.solver import SolverOptions
from .mesh import MeshError, OverBudget, edge_lengths
from .options import RunOptions
from .output.pivot import pivot_offset
from .signals import Interrupted, Signals, StopRequests, exit_code, interrupt_behind
from .simulate import ContactOptions, EngineConfig, RemeshOptions, step
from .surface import Surface

CHECKPOINT = runfolder.CHECKPOINT


class RunFailed(Exception):
    """A run that cannot go on (diverged, over a budget): exit 1 with the reason."""


class SetupError(Exception):
    """A recipe that validated but does not fit its mesh (exit 2)."""


# What a numerical failure inside the engine raises (a singular or indefinite factorisation, which
# growcli/cholesky.py names as numpy does; an eigen-solve that does not converge, an overflow): the run
# diverged, it is not a bug of growcli. Everything else (ValueError, TypeError, ...) stays an internal
# error, so a broken precondition is never dressed up as advice about the time step.
_NUMERICAL = (ArithmeticError, np.linalg.LinAlgError)


def _diverged(k: int, n: int, t1: float, e: BaseException) -> BaseException:
    """The named failure for a numerical error of step ``k`` (or the interrupt behind it)."""
    ki = interrupt_behind(e)
    if ki is not None:  # an interrupt that landed inside a compiled kernel
        return ki
    what = f"{type(e).__name__}: {e}" if str(e) else type(e).__name__
    return RunFailed(f"diverged at step {k} of {n} (t={t1:g}): {what}; the mesh or its rest state degenerated "
                     "(try a smaller time.step or gentler growth)")


# ------------------------------------------------------------------------------------------------
# Recipe -> engine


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
        fields[ORIGIN] = surf.V.copy()  # where the output UVs come from (growcli/uvs.py)
    if uv is not None:  # `projection: uv` reads them on the initial mesh; a file's are also written
        fields[UV] = uv
    return surf.with_(fields=fields)


def engine_config(recipe: rc.Recipe) -> EngineConfig:
    """The engine settings a recipe asks for."""
    m, s, r = recipe.material, recipe.solver, recipe.remesh
    material = Material(young=m.young, poisson=m.poisson, thickness=m.thickness, bending=m.bending,
                        pressure=m.pressure, pressure_mode=m.pressure_mode, compression_gain=m.compression_pressure,
                        foundation=None if m.foundation is None else Foundation(
                            m.foundation.wavelength, tuple(m.foundation.point), tuple(m.foundation.normal)),
                        gravity=None if m.gravity is None else Gravity(m.gravity.weight, tuple(m.gravity.direction)))
    solver = SolverOptions(method=s.method, tol=s.tolerance, force_tol=s.force_tolerance,
                           max_iterations=s.max_iterations, substeps=s.substeps)
    remesh = (RemeshOptions(target=r.edge, split_ratio=r.split_ratio, collapse_ratio=r.collapse_ratio, every=r.every)
              if r.enabled else None)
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


def vertex_attributes(surf: Surface, tools, names, time_: float) -> dict[str, np.ndarray]:
    """Per-vertex output attributes: growth rate, strain, age (``time_`` less the vertex's birth
    time: 0 for a vertex a split made at ``time_``), rest/current length ratio."""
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
    return out


# ------------------------------------------------------------------------------------------------
# Checkpoints


def _checkpoint_arrays(surf: Surface) -> dict[str, np.ndarray]:
    arrays = {"V": surf.V, "F": surf.F, "rest_len": surf.rest_len, "rest_H": surf.rest_H,
              "rest_b": surf.rest_form(), "anchor_face": surf.anchor_face, "anchor_bary": surf.anchor_bary}
    for k, v in surf.fields.items():
        arrays["field." + k.replace(":", "..")] = np.asarray(v)
    return arrays


def _surface_from_checkpoint(arrays: dict[str, np.ndarray]) -> Surface:
    fields = {k[len("field."):].replace("..", ":"): v for k, v in arrays.items() if k.startswith("field.")}
    # a checkpoint written before the rest form existed: None, its isotropic b̄ = H̄ ā
    return Surface(V=arrays["V"], F=arrays["F"], rest_len=arrays["rest_len"], rest_H=arrays["rest_H"],
                   rest_b=arrays.get("rest_b"), fields=fields, anchor_face=arrays["anchor_face"],
                   anchor_bary=arrays["anchor_bary"])


# ------------------------------------------------------------------------------------------------
# Progress


class Progress:
    """Progress on stderr: a bar on a terminal, a line per frame otherwise, JSON events, or nothing."""

    def __init__(self, total: int, quiet: bool, fmt: str):
        self.quiet, self.fmt = quiet, fmt
        self.bar = None
        if not quiet and fmt == "text" and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="step", file=sys.stderr, dynamic_ncols=True)

    def event(self, kind: str, **data) -> None:
        if self.quiet:
            return
        if self.fmt == "json":
            print(json.dumps({"event": kind, **data}, sort_keys=True, default=float), file=sys.stderr, flush=True)
        elif kind == "step" and self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(t=f"{data['time']:.3g}", verts=data["vertices"], it=data["iterations"])
        elif kind in ("frame", "done", "failed", "resume", "event"):
            line = " ".join(f"{k}={v}" for k, v in data.items())
            if self.bar is not None:
                self.bar.write(f"{kind}: {line}")
            else:
                print(f"{kind}: {line}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# ------------------------------------------------------------------------------------------------
# The run


@dataclass
class _Totals:
    """Solver totals since the last frame (kept in the checkpoint: a run may stop between frames)."""

    iterations: int = 0
    seconds: float = 0.0
    stop: str = ""
    energy: float = float("nan")
    capped: int = 0  # steps whose solve ended on the iteration cap: not equilibria
    stalled: int = 0  # steps whose line search found no lower energy before the tolerances: not equilibria either
    escapes: int = 0  # saddles the solves left (growcli/mechanics/stability.py)
    lowest_curvature: float | None = None  # the last step's stability test (None: none ran)
    cut_steps: int = 0  # steps redone with their growth split after a capped solve (growcli/simulate.py)

    def as_json(self) -> dict:
        d = asdict(self)
        d["energy"] = d["energy"] if math.isfinite(d["energy"]) else None
        return d

    @classmethod
    def from_json(cls, d: dict | None) -> _Totals:
        if not d:
            return cls()
        return cls(iterations=int(d["iterations"]), seconds=float(d["seconds"]), stop=str(d["stop"]),
                   energy=float("nan") if d["energy"] is None else float(d["energy"]), capped=int(d.get("capped", 0)),
                   stalled=int(d.get("stalled", 0)), escapes=int(d.get("escapes", 0)),
                   lowest_curvature=d.get("lowest_curvature"), cut_steps=int(d.get("cut_steps", 0)))


def run_recipe(recipe: rc.Recipe, args: RunOptions) -> int:
    """Run ``recipe`` as ``growcli run`` asks (``args``: output, frames, quiet, log_format, resume).

    Returns the exit code: 0 done, 1 failed (reason in the manifest and on stderr), 2 a recipe that
    does not fit its mesh or a resume that cannot be done, 130 / 143 stopped by SIGINT / SIGTERM.
    """
    out_dir = Path(args.output) / recipe.name
    progress = Progress(recipe.time.n_steps, args.quiet, args.log_format)
    written: list[Path] = []
    code = Exit.USAGE
    try:
        with StopRequests() as signals:
            signals.check()  # one noted while the recipe was read and the engine imported: nothing written yet
            code = run_into(recipe, args, out_dir, progress, written=written, signals=signals)
    except SetupError as e:
        print(f"growcli run: {recipe.source}: {e}", file=sys.stderr)
        return Exit.USAGE
    except OSError as e:  # a wrong path (2) or the system refusing (4): said so, errno and path named
        from .exitcodes import os_error_exit, system_fault

        if interrupt_behind(e) is not None:
            raise
        print(f"growcli run: {recipe.name}: {system_fault(e)}", file=sys.stderr)
        code = os_error_exit(e)
    except KeyboardInterrupt as e:
        code = exit_code(e)
        print(f"growcli run: {recipe.name} interrupted by {signal.Signals(code - 128).name}; continue with --resume",
              file=sys.stderr)
    finally:
        progress.close()
    _print_written(args, out_dir, written, code)
    return code


def _print_written(args: RunOptions, out_dir: Path, written: list[Path], code: int) -> None:
    """The files this process wrote, on stdout (``--explain`` puts the derivation there instead)."""
    if args.explain:
        return
    manifest = out_dir / "manifest.json"
    paths = [str(p) for p in dict.fromkeys([*written, manifest] if manifest.is_file() else written)]
    if args.log_format == "json":
        status = json.loads(manifest.read_text(encoding="utf-8"))["status"] if manifest.is_file() else None
        print(json.dumps({"exit_code": code, "manifest": str(manifest), "status": status, "written": paths},
                         sort_keys=True))
    else:
        for p in paths:
            print(p)
    sys.stdout.flush()


def _save_state(out_dir: Path, surf: Surface, k: int, rng, tools, derivation, rule_log, since, warnings) -> None:
    io.save_checkpoint(out_dir / CHECKPOINT, _checkpoint_arrays(surf),
                       {"step": k, "rng": rng.bit_generator.state, "tools": tools.state(), "events": derivation,
                        "derivation": rule_log, "since": since.as_json(), "warnings": warnings})


def run_into(recipe: rc.Recipe, args: RunOptions, out_dir: Path, progress: Progress, *,
             written: list[Path] | None = None, signals: Signals | None = None) -> int:
    """The run itself, into ``out_dir`` (``growcli batch`` gives each variant its own folder),
    which it holds locked for its life (growcli/runfolder.py).

    Returns 0 done or 1 failed; raises :class:`SetupError` for a recipe that does not fit its mesh,
    a folder in use or holding files no earlier run wrote, or a resume that cannot be done, and
    :class:`Interrupted` (a ``KeyboardInterrupt``) after marking the manifest ``interrupted`` when
    ``signals`` got a signal or the user pressed Ctrl-C. ``written`` collects the paths of the
    files written.
    """
    written = [] if written is None else written
    try:
        with runfolder.FolderLock(out_dir):
            return _run_owned(recipe, args, out_dir, progress, written, signals)
    except runfolder.FolderRefused as e:  # a folder in use, or holding what no earlier run wrote
        raise SetupError(str(e)) from None


def _run_owned(recipe: rc.Recipe, args: RunOptions, out_dir: Path, progress: Progress, written: list[Path],
               signals: Signals | None) -> int:
    from .tools import ToolSet

    cfg = engine_config(recipe)
    t = recipe.time
    frame_steps = t.frame_steps()
    wanted = set(args.frames) if args.frames else set(range(1, len(frame_steps) + 1))
    if recipe.output.final_only:  # the final asset only (the checkpoints are still kept until success)
        wanted = set()
    manifest_path = out_dir / "manifest.json"
    if args.resume and _resumable(recipe, out_dir, manifest_path):
        surf, tools, rng, start, manifest, derivation, rule_log, since, warnings = _resume(
            recipe, out_dir, manifest_path)
        progress.event("resume", step=start, of=t.n_steps)
    else:
        surf = initial_surface(recipe)
        try:
            tools, surf = ToolSet.from_recipe(recipe, surf)
        except (ValueError, NotImplementedError) as e:
            raise SetupError(str(e)) from e
        surf = apply_constraints(recipe, surf)
        check_colliders_clear(cfg.colliders, surf.V)
        try:  # a mesh file's size is known only now
            _check_ring_budget(len(surf.V), cfg, recipe.limits)
        except RunFailed as e:
            raise SetupError(f"contact.rings: {e}") from None
        rng = np.random.default_rng(recipe.seed)
        start = 0
        since = _Totals()
        derivation = []
        rule_log = []  # the rules' derivation (growcli/rules.py), kept in the checkpoint for --resume
        warnings: list[str] = []  # frames that self-intersect (kept in the checkpoint too)
        runfolder.set_aside(out_dir, recipe.name)
        manifest = io.Manifest(manifest_path, name=recipe.name, recipe_path=recipe.source,
                               recipe_sha256=recipe.sha256, seed=recipe.seed, parameters=recipe.resolved(),
                               versions=io.versions(), command=["growcli", *sys.argv[1:]])
    with io.before_writes(manifest.claim):
        return _run_steps(recipe, args, out_dir, progress, written, signals, cfg, manifest, surf, tools, rng, start,
                          since, derivation, rule_log, warnings, wanted)


def _run_steps(recipe, args, out_dir, progress, written, signals, cfg, manifest, surf, tools, rng, start, since,
               derivation, rule_log, warnings, wanted) -> int:
    t = recipe.time
    frame_steps = t.frame_steps()
    manifest_path = manifest.path
    limits = recipe.limits
    engine = None
    if recipe.rules is not None:
        from .rules import RuleEngine

        engine = RuleEngine(recipe)
    t_start = time.perf_counter()
    cfg = _with_budgets(cfg, t_start + limits.max_seconds, limits.max_vertices)
    k = start
    try:
        if signals is not None:
            signals.check()  # a signal during setup: the folder now says interrupted, resumable
        for k in range(start + 1, t.n_steps + 1):
            t0, t1 = (k - 1) * t.step, k * t.step
            try:
                logM, dK = tools.growth_field(surf, t0, t.step)
            except _NUMERICAL as e:  # before ValueError: LinAlgError is one
                raise _diverged(k, t.n_steps, t1, e) from e
            except ValueError as e:  # a painted value gone bad mid-run (a field at a remeshed vertex)
                raise RunFailed(str(e)) from e
            try:
                surf, rep = step(surf, logM, t.step, cfg, rng, k - 1, time_end=t1, stiffness=tools.stiffness(surf),
                                 dK=dK)
                records = tools.apply_events(surf, t0, t1, rng)
            except _NUMERICAL as e:
                raise _diverged(k, t.n_steps, t1, e) from e
            except OverBudget as e:
                raise RunFailed(f"{e}, at step {k} of {t.n_steps} (t={t1:g})") from None
            for record in records:
                derivation.append(record)
                progress.event("event", **record)
            if engine is not None:
                fired = len(rule_log)
                try:
                    _apply_rules(engine, tools, surf, t1, rule_log)
                except _NUMERICAL as e:
                    raise _diverged(k, t.n_steps, t1, e) from e
                for record in rule_log[fired:]:
                    progress.event("rule", **record)
            since.iterations += rep.solve.iterations
            since.seconds += rep.seconds
            since.stop, since.energy = rep.solve.stop, rep.solve.energy
            since.capped += rep.solve.stop == "max_iterations"
            since.stalled += rep.solve.stop == "stalled"
            since.escapes, since.lowest_curvature = since.escapes + rep.solve.escapes, rep.solve.lowest_curvature
            since.cut_steps += rep.cuts > 0
            progress.event("step", step=k, time=t1, vertices=len(surf.V), energy=rep.solve.energy,
                           iterations=rep.solve.iterations, stop=rep.solve.stop, seconds=rep.seconds)
            _check_budgets(surf, rep, limits, time.perf_counter() - t_start, cfg, k, t.n_steps, t1)
            if k in frame_steps:
                index = frame_steps.index(k) + 1
                written += _write_frame(recipe, out_dir, surf, tools, index, t1, since, manifest, index in wanted,
                                        progress)
                _check_intersections(recipe, surf, index, t1, warnings, progress)
                _check_capped(recipe, since, f"frame {index} (t={t1:g})", warnings, progress)
                since = _Totals()
                _save_state(out_dir, surf, k, rng, tools, derivation, rule_log, since, warnings)
            elif signals is not None and signals.pending is not None:
                _save_state(out_dir, surf, k, rng, tools, derivation, rule_log, since, warnings)
            if signals is not None and signals.pending is not None:  # the last step too: its state is saved
                raise Interrupted(signals.pending)
        # inside the try: the final writes are the run's largest, the likeliest to meet a full disk; a
        # signal stops them after the file under way (the checkpoint covers them: --resume writes them
        # again), never inside a library's code
        safe_point = (lambda: None) if signals is None else signals.check
        _check_capped(recipe, since, f"the steps after the last frame (t={t.n_steps * t.step:g})", warnings, progress)
        final, extra = _write_outputs(recipe, out_dir, surf, tools, t.n_steps * t.step, safe_point)
        written += [*extra["outputs"], *extra.get("lods", []), *([extra["preview"]] if "preview" in extra else [])]
        rules_extra = {} if engine is None else {"derivation": rule_log, "tips": sum(s.enabled for s in tools.spots)}
        code = Exit.FAILED if warnings and args.strict else Exit.OK
        safe_point()
        if signals is not None:  # every output is on disk: the manifest's `done` is not cut off, nor undone
            signals.complete(code)
        manifest.finish(final, extra={**extra, "events": derivation, **rules_extra}, warnings=warnings)
        if recipe.output.final_only:  # nothing is left to resume: the folder holds the asset only
            (out_dir / CHECKPOINT).unlink(missing_ok=True)
    except KeyboardInterrupt as e:  # the checkpoint on disk is this step's, or the last frame's
        what = signal.Signals(getattr(e, "signum", signal.SIGINT)).name
        manifest.interrupt(f"{what} at step {k} of {t.n_steps}; resume with --resume")
        raise
    except RunFailed as e:
        _explain(args, rule_log)
        manifest.fail(str(e), extra={"events": derivation, **({"derivation": rule_log} if engine else {})})
        progress.event("failed", reason=str(e))
        print(f"growcli run: {recipe.name} failed: {e}", file=sys.stderr)
        return Exit.FAILED
    except Exception as e:  # a bug or the system's fault: the manifest must not claim the run goes on
        from .exitcodes import system_fault

        if isinstance(e, OSError) and interrupt_behind(e) is None:  # a full disk, a folder gone: said so, not a bug
            try:
                manifest.fail(f"at step {k}: {system_fault(e)}")
            except OSError:
                pass  # the manifest cannot be written either (the same full disk)
            raise
        ki = interrupt_behind(e)
        if ki is not None:  # an interrupt that landed inside a compiled kernel
            what = signal.Signals(getattr(ki, "signum", signal.SIGINT)).name
            manifest.interrupt(f"{what} at step {k} of {t.n_steps}; resume with --resume")
            raise ki from e
        manifest.fail(f"internal error at step {k}: {type(e).__name__}: {e}")
        raise
    _explain(args, rule_log)
    progress.event("done", final=str(final), frames=str(out_dir / "frames"), manifest=str(manifest_path))
    if code == Exit.FAILED:
        print(f"growcli run: {recipe.name}: --strict: the run ended with {len(warnings)} warning"
              f"{'s' * (len(warnings) != 1)}", file=sys.stderr)
    return code


def _check_capped(recipe, since: _Totals, what: str, warnings: list[str], progress) -> None:
    """Steps whose solve ended on the iteration cap, or stalled (no step lowered the energy while
    the forces were above the tolerance: a solve that cannot move ends where it started), are not
    equilibria: a warning per frame, on stderr and in the manifest (status ``done_with_warnings``),
    never plain success."""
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


def _check_intersections(recipe, surf: Surface, index: int, time_: float, warnings: list[str], progress) -> None:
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


def manifest_matches(manifest: dict, recipe: rc.Recipe) -> bool:
    """Whether a run folder's manifest (as a dict) was written for this recipe file and these
    resolved parameters: the condition to resume it (``--resume``, and ``growcli batch``)."""
    return (manifest.get("recipe_sha256") == recipe.sha256
            and manifest.get("parameters") == json.loads(json.dumps(recipe.resolved())))


def _resumable(recipe: rc.Recipe, out_dir: Path, manifest_path: Path) -> bool:
    """Whether ``--resume`` continues a checkpoint; False when there is none to continue (no run
    started, or one stopped before its first checkpoint, whose own files are then removed): the
    run starts afresh, as the uninterrupted one did. Raises :class:`SetupError` for a folder that
    holds a run this one cannot continue."""
    if not manifest_path.is_file():
        return False
    if (out_dir / CHECKPOINT).is_file():
        return True
    try:
        data = json.loads(manifest_path.read_text(encoding="utf-8"))
    except ValueError:
        return True  # _resume says what is wrong
    if not isinstance(data, dict) or not manifest_matches(data, recipe) or data.get("status") in io.FINISHED:
        return True  # _resume says what is wrong
    runfolder.remove_owned(out_dir, runfolder.check_run_folder(out_dir, recipe.name))
    return False


def _resume(recipe: rc.Recipe, out_dir: Path, manifest_path: Path):
    from .tools import ToolSet

    try:
        manifest = io.Manifest.load(manifest_path)
        data = manifest.as_dict()
        if data["status"] in io.FINISHED:  # before the checkpoint: output.final_only removes it at the end
            raise SetupError(f"--resume: {out_dir} is already complete")
        arrays, meta = io.load_checkpoint(out_dir / CHECKPOINT)
    except (FileNotFoundError, ValueError) as e:
        raise SetupError(f"--resume: {e}") from e
    if not manifest_matches(data, recipe):
        raise SetupError("--resume: the recipe or its overrides changed since the run started")
    io.remove_temps(out_dir)  # the killed write's, so the folder ends as an uninterrupted run's
    surf = _surface_from_checkpoint(arrays)
    tools = ToolSet.restore(recipe, meta["tools"])
    rng = np.random.default_rng()
    rng.bit_generator.state = meta["rng"]
    manifest.resume()
    since = _Totals.from_json(meta.get("since"))
    return (surf, tools, rng, int(meta["step"]), manifest, list(meta["events"]), list(meta.get("derivation", [])),
            since, list(meta.get("warnings", [])))


def _apply_rules(engine, tools, surf: Surface, t: float, log: list[dict]) -> None:
    """Append one step's rule firings to ``log``; a rule that cannot go on (a budget with
    ``on_limit: stop``) fails the run, after the firings before it in the step are logged."""
    from .rules import RuleFailed

    try:
        log += engine.apply(tools, surf, t)
    except RuleFailed as e:
        log += getattr(e, "records", [])
        raise RunFailed(str(e)) from e


def _explain(args: RunOptions, rule_log: list[dict]) -> None:
    """``--explain``: the derivation, one firing per line, on stdout."""
    if not args.explain:
        return
    from .rules import format_record

    for rec in rule_log:
        print(format_record(rec))
    sys.stdout.flush()


def _with_budgets(cfg: EngineConfig, deadline: float, max_vertices: int) -> EngineConfig:
    """``cfg`` with the run's budgets passed down into the solver and remeshing loops."""
    remesh = None if cfg.remesh is None else replace(cfg.remesh, deadline=deadline, max_vertices=max_vertices)
    return replace(cfg, solver=replace(cfg.solver, deadline=deadline), remesh=remesh)


def _check_budgets(surf: Surface, rep, limits, elapsed: float, cfg: EngineConfig, k: int, n: int, t1: float) -> None:
    if not np.isfinite(surf.V).all() or not math.isfinite(rep.solve.energy):
        raise RunFailed(f"diverged at step {k} of {n} (t={t1:g}): non-finite positions or energy")
    m = cfg.material
    area_scale = float(np.sum(surf.rest_len**2))  # ~ 2.3x the rest area: a size scale, not exact
    if abs(rep.solve.energy) > 1e6 * m.young * m.thickness * area_scale:
        raise RunFailed(f"energy blow-up ({rep.solve.energy:.3g}): strains far beyond any material")
    if len(surf.V) > limits.max_vertices:
        raise RunFailed(f"vertex budget exceeded: {len(surf.V)} > limits.max_vertices = {limits.max_vertices}")
    _check_ring_budget(len(surf.V), cfg, limits)
    if elapsed > limits.max_seconds:
        raise RunFailed(f"time budget exceeded: {elapsed:.0f} s > limits.max_seconds = {limits.max_seconds:g}")


def _check_ring_budget(n: int, cfg: EngineConfig, limits) -> None:
    """Self-contact rebuilds its neighbour table on every step's mesh: refuse one over budget
    before it is built (the initial primitive mesh was checked at validation)."""
    if cfg.contact is None:
        return
    e = rc.ring_entries(n, cfg.contact.rings)
    if e > limits.max_ring_entries:
        raise RunFailed(f"contact budget exceeded: {cfg.contact.rings} rings on {n:,} vertices take about {e:,} "
                        f"neighbour entries to build > limits.max_ring_entries = {limits.max_ring_entries:,}")


def file_info(recipe: rc.Recipe, time_: float) -> io.FileInfo:
    """Units and provenance written into every mesh file of a run."""
    from . import __version__

    return io.FileInfo(meters_per_unit=recipe.output.meters_per_unit,
                       provenance={"name": recipe.name, "recipe_sha256": recipe.sha256, "seed": int(recipe.seed),
                                   "growcli": __version__, "time": round(float(time_), 12)})


def surface_uv(recipe: rc.Recipe, surf: Surface) -> np.ndarray | None:
    """The UVs written for ``surf`` (:func:`growcli.uvs.output_uv`)."""
    from .output.uvs import output_uv

    m = recipe.mesh
    if isinstance(m, rc.FileMesh):
        return output_uv(None, {}, surf.fields)
    return output_uv(m.shape, m.model_dump(exclude={"shape"}), surf.fields)


def _write_frame(recipe, out_dir, surf, tools, index, time_, since, manifest, write, progress) -> list[Path]:
    if not write:
        return []
    attrs = vertex_attributes(surf, tools, recipe.output.attributes, time_)
    uv, info = surface_uv(recipe, surf), file_info(recipe, time_)
    paths = [io.frame_path(out_dir, recipe.name, index, fmt) for fmt in recipe.output.formats]
    V = surf.V + pivot_offset(surf.V, recipe.output.pivot)
    for path in paths:
        io.write_mesh(path, V, surf.F, attrs, uv=uv, info=info)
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
                       capped_steps=since.capped, cut_steps=since.cut_steps, escapes=since.escapes,
                       lowest_curvature=since.lowest_curvature, intersections=count_intersections(surf.V, surf.F),
                       min_angle_deg=q["min_angle_deg"], max_valence=q["max_valence"], **extra)
    progress.event("frame", index=index, time=round(time_, 9), vertices=len(surf.V), path=str(path))
    return paths


def _write_outputs(recipe, out_dir, surf, tools, time_: float, safe_point=lambda: None) -> tuple[Path, dict]:
    """The final meshes, LODs and preview; ``safe_point()`` after each (where a signal stops them)."""
    out = recipe.output
    for j, ratio in enumerate(out.lod):  # before any final file: a failed run leaves no final mesh
        problem = io.lod_problem(ratio, len(surf.F))
        if problem:
            raise RunFailed(f"output.lod.{j}: on the final mesh: {problem}")
    attrs = vertex_attributes(surf, tools, out.attributes, time_)
    uv, info = surface_uv(recipe, surf), file_info(recipe, time_)
    V = surf.V + pivot_offset(surf.V, out.pivot)  # the LODs share the final mesh's offset
    paths = []
    for fmt in out.formats:
        p = out_dir / f"{recipe.name}.{fmt}"
        io.write_mesh(p, V, surf.F, attrs, uv=uv, info=info)
        paths.append(p)
        safe_point()
    extra = {"outputs": paths, "vertices": len(surf.V), "faces": len(surf.F)}
    if out.lod:
        extra["lods"] = io.write_lods(out_dir, recipe.name, V, surf.F, out.lod, out.formats, attrs, uv=uv,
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
