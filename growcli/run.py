"""`growcli run`: a recipe through the time loop, into a run folder.

Per step (:func:`_advance`): growth field from the tools -> :func:`growcli.simulate.step` (grow,
solve, plasticity, remesh) -> events -> rules (:mod:`growcli.rules`); then the budgets, and at a
frame its files (:mod:`growcli.frames`) and a checkpoint of the full state (:mod:`growcli.checkpoint`),
so ``--resume`` continues a killed run and ends byte-identical to an uninterrupted one. The scene a
fresh run starts from is :mod:`growcli.scene`'s.

The run holds the folder locked for its life, and its manifest lists every file it writes; a fresh
run into a folder that holds an earlier run first moves that run's files to ``DIR/<name>.previous/``
(replacing an older one there) and refuses to start when either folder holds anything else
(growcli/output/runfolder.py). With ``output.final_only`` no frame is written, and the checkpoint is
removed at success.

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
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from . import recipe as rc
from .checkpoint import CHECKPOINT, RunState, Totals, resumable, resume, save_state
from .exitcodes import Exit, RunFailed, SetupError, os_error_exit, system_fault
from .frames import check_capped, check_intersections, write_final, write_frame
from .mesh import OverBudget
from .options import RunOptions
from .output import runfolder
from .output import state as io
from .output import atomic
from .scene import engine_config, new_scene, ring_budget_problem
from .signals import Interrupted, Signals, StopRequests, exit_code, interrupt_behind
from .simulate import EngineConfig, step
from .streams import Streams
from .surface import Surface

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


def run_into(recipe: rc.Recipe, args: RunOptions, out_dir: Path, progress: Progress, *,
             written: list[Path] | None = None, signals: Signals | None = None) -> int:
    """The run itself, into ``out_dir`` (``growcli batch`` gives each variant its own folder),
    which it holds locked for its life (growcli/output/runfolder.py).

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


@dataclass
class _Run:
    """What stays fixed through one run's steps."""

    recipe: rc.Recipe
    args: RunOptions
    out_dir: Path
    progress: Progress
    written: list[Path]  # the paths this process wrote
    signals: Signals | None
    manifest: io.Manifest
    rules: Any  # growcli.rules.RuleEngine, or None for a recipe without rules


def _run_owned(recipe: rc.Recipe, args: RunOptions, out_dir: Path, progress: Progress, written: list[Path],
               signals: Signals | None) -> int:
    cfg = engine_config(recipe)
    manifest_path = out_dir / "manifest.json"
    if args.resume and resumable(recipe, out_dir, manifest_path):
        st, manifest = resume(recipe, out_dir, manifest_path)
        progress.event("resume", step=st.step, of=recipe.time.n_steps)
    else:
        surf, tools = new_scene(recipe, cfg)
        st = RunState(surf=surf, tools=tools, rng=Streams(recipe.seed))
        runfolder.set_aside(out_dir, recipe.name)
        manifest = io.Manifest(manifest_path, name=recipe.name, recipe_path=recipe.source,
                               recipe_sha256=recipe.sha256, seed=recipe.seed, parameters=recipe.resolved(),
                               versions=io.versions(), command=["growcli", *sys.argv[1:]])
    rules = None
    if recipe.rules is not None:
        from .rules import RuleEngine

        rules = RuleEngine(recipe)
    run = _Run(recipe, args, out_dir, progress, written, signals, manifest, rules)
    with atomic.before_writes(manifest.claim):
        return _run_steps(run, cfg, st)


def _run_steps(run: _Run, cfg: EngineConfig, st: RunState) -> int:
    """The time loop from the step after ``st.step``: a checkpoint at every frame (and where a signal
    stops it), then the final outputs and the manifest's verdict."""
    recipe, signals, manifest, t = run.recipe, run.signals, run.manifest, run.recipe.time
    frame_steps = t.frame_steps()
    wanted = set(run.args.frames) if run.args.frames else set(range(1, len(frame_steps) + 1))
    if recipe.output.final_only:  # the final asset only (the checkpoints are still kept until success)
        wanted = set()
    t_start = time.perf_counter()
    cfg = _with_budgets(cfg, t_start + recipe.limits.max_seconds, recipe.limits.max_vertices)
    k = st.step
    try:
        if signals is not None:
            signals.check()  # a signal during setup: the folder now says interrupted, resumable
        for k in range(st.step + 1, t.n_steps + 1):
            t1 = k * t.step
            rep = _advance(run, cfg, st, k)
            _check_budgets(st.surf, rep, recipe.limits, time.perf_counter() - t_start, cfg, k, t.n_steps, t1)
            st.step = k
            if k in frame_steps:
                index = frame_steps.index(k) + 1
                run.written += write_frame(recipe, run.out_dir, st.surf, st.tools, index, t1, st.since, manifest,
                                           index in wanted, run.progress)
                check_intersections(recipe, st.surf, index, t1, st.warnings, run.progress)
                check_capped(recipe, st.since, f"frame {index} (t={t1:g})", st.warnings, run.progress)
                st.since = Totals()
                save_state(run.out_dir, st)
            elif signals is not None and signals.pending is not None:
                save_state(run.out_dir, st)
            if signals is not None and signals.pending is not None:  # the last step too: its state is saved
                raise Interrupted(signals.pending)
        code, final = _finish(run, st)
    except KeyboardInterrupt as e:  # the checkpoint on disk is this step's, or the last frame's
        what = signal.Signals(getattr(e, "signum", signal.SIGINT)).name
        manifest.interrupt(f"{what} at step {k} of {t.n_steps}; resume with --resume")
        raise
    except RunFailed as e:
        _explain(run.args, st.rules)
        manifest.fail(str(e), extra={"events": st.events, **({"derivation": st.rules} if run.rules else {})})
        run.progress.event("failed", reason=str(e))
        print(f"growcli run: {recipe.name} failed: {e}", file=sys.stderr)
        return Exit.FAILED
    except Exception as e:  # a bug or the system's fault: the manifest must not claim the run goes on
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
    _explain(run.args, st.rules)
    run.progress.event("done", final=str(final), frames=str(run.out_dir / "frames"),
                       manifest=str(manifest.path))
    if code == Exit.FAILED:
        print(f"growcli run: {recipe.name}: --strict: the run ended with {len(st.warnings)} warning"
              f"{'s' * (len(st.warnings) != 1)}", file=sys.stderr)
    return code


def _advance(run: _Run, cfg: EngineConfig, st: RunState, k: int):
    """Step ``k``: the tools' growth field, the engine's step (grow, solve, relax, remesh), then the
    events and rules at its end, all into ``st``; returns the step's report."""
    t = run.recipe.time
    t0, t1 = (k - 1) * t.step, k * t.step
    try:
        logM, dK = st.tools.growth_field(st.surf, t0, t.step)
    except _NUMERICAL as e:  # before ValueError: LinAlgError is one
        raise _diverged(k, t.n_steps, t1, e) from e
    except ValueError as e:  # a painted value gone bad mid-run (a field at a remeshed vertex)
        raise RunFailed(str(e)) from e
    try:
        # the stability test on the steps that end a frame (and flat shapes): where it finds
        # nothing it cost 0.25 of the demo's solve time run on every step (docs/engine.md)
        st.surf, rep = step(st.surf, logM, t.step, cfg, st.rng, k - 1, time_end=t1,
                            stiffness=st.tools.stiffness(st.surf), dK=dK, ties=st.tools.ties,
                            test=k in t.frame_steps() or k == t.n_steps)
        records = st.tools.apply_events(st.surf, t0, t1, st.rng("events"))
    except _NUMERICAL as e:
        raise _diverged(k, t.n_steps, t1, e) from e
    except OverBudget as e:
        raise RunFailed(f"{e}, at step {k} of {t.n_steps} (t={t1:g})") from None
    for record in records:
        st.events.append(record)
        run.progress.event("event", **record)
    if run.rules is not None:
        fired = len(st.rules)
        try:
            _apply_rules(run.rules, st.tools, st.surf, t1, st.rules)
        except _NUMERICAL as e:
            raise _diverged(k, t.n_steps, t1, e) from e
        for record in st.rules[fired:]:
            run.progress.event("rule", **record)
    st.since.add(rep)
    run.progress.event("step", step=k, time=t1, vertices=len(st.surf.V), energy=rep.solve.energy,
                       iterations=rep.solve.iterations, stop=rep.solve.stop, seconds=rep.seconds)
    return rep


def _finish(run: _Run, st: RunState) -> tuple[int, Path]:
    """The final meshes, LODs and preview, and the manifest's ``done``; returns the exit code and the
    first final mesh."""
    recipe, signals, t = run.recipe, run.signals, run.recipe.time
    # the final writes are the run's largest, the likeliest to meet a full disk; a signal stops them
    # after the file under way (the checkpoint covers them: --resume writes them again), never inside
    # a library's code
    safe_point = (lambda: None) if signals is None else signals.check
    check_capped(recipe, st.since, f"the steps after the last frame (t={t.n_steps * t.step:g})", st.warnings,
                 run.progress)
    final, extra = write_final(recipe, run.out_dir, st.surf, st.tools, t.n_steps * t.step, safe_point)
    run.written += [*extra["outputs"], *extra.get("lods", []), *([extra["preview"]] if "preview" in extra else [])]
    rules_extra = {} if run.rules is None else {"derivation": st.rules, "tips": sum(s.enabled for s in st.tools.spots)}
    code = Exit.FAILED if st.warnings and run.args.strict else Exit.OK
    safe_point()
    if signals is not None:  # every output is on disk: the manifest's `done` is not cut off, nor undone
        signals.complete(code)
    run.manifest.finish(final, extra={**extra, "events": st.events, **rules_extra}, warnings=st.warnings)
    if recipe.output.final_only:  # nothing is left to resume: the folder holds the asset only
        (run.out_dir / CHECKPOINT).unlink(missing_ok=True)
    return code, final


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
    problem = ring_budget_problem(len(surf.V), cfg, limits)
    if problem is not None:
        raise RunFailed(problem)
    if elapsed > limits.max_seconds:
        raise RunFailed(f"time budget exceeded: {elapsed:.0f} s > limits.max_seconds = {limits.max_seconds:g}")


