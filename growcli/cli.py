"""The ``growcli`` command line: parses, loads recipes and dispatches; no simulation here.

Exit codes (docs/model.md §3, growcli/exitcodes.py): 0 done; 1 a run that failed, or an internal
error; 2 a bad recipe or bad usage; 3 a batch where some variants failed; 4 an operating-system
fault (disk full, read-only, permission).
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
from collections.abc import Sequence

from growcli import __version__
from growcli.exitcodes import Exit
from growcli.signals import SIGNALS, Signals

# The recipe package (pydantic), the engine and the writers are imported inside the commands: until
# main() has installed its signal handler a SIGTERM would kill the process instead of ending it with
# exit 143, so that window is kept to the interpreter's own start-up.

MAX_FRAME = 999_999  # beyond this a frame spec is surely a typo (and would be a huge list)

_FRAME_ITEM = re.compile(r"(\d+)(?:-(\d+)(?:x(\d+))?)?")


def parse_frames_spec(spec: str) -> tuple[int, ...]:
    """Frame numbers (1-based) selected by a spec such as ``5``, ``1-100x2`` or ``1,3,9-12``.

    ``A-B`` is inclusive, ``A-BxS`` takes every S-th frame from A. Returns the sorted, unique
    numbers; raises ValueError with a message for anything else.
    """
    if not spec.strip():
        raise ValueError("empty frame spec (expected e.g. 5, 1-100x2 or 1,3,9-12)")
    frames: set[int] = set()
    for item in spec.split(","):
        m = _FRAME_ITEM.fullmatch(item.strip())
        if not m:
            raise ValueError(
                f"{item.strip()!r} is not a frame, range or stepped range (expected e.g. 5, 1-100 or 1-100x2)"
            )
        a = int(m[1])
        b = int(m[2]) if m[2] else a
        step = int(m[3]) if m[3] else 1
        if a < 1:
            raise ValueError(f"{item.strip()!r}: frames are numbered from 1")
        if b < a:
            raise ValueError(f"{item.strip()!r}: the range ends before it starts")
        if step < 1:
            raise ValueError(f"{item.strip()!r}: the step must be at least 1")
        if b > MAX_FRAME:
            raise ValueError(f"{item.strip()!r}: frame numbers go up to {MAX_FRAME}")
        frames.update(range(a, b + 1, step))
    return tuple(sorted(frames))


class _Parser(argparse.ArgumentParser):
    """Usage errors raise instead of exiting, so ``main`` returns the code."""

    def error(self, message: str):
        raise _UsageError(self, message)


class _UsageError(Exception):
    def __init__(self, parser: argparse.ArgumentParser, message: str):
        self.parser, self.message = parser, message


def build_parser() -> argparse.ArgumentParser:
    from growcli.output.meshfile import IMAGE_FORMATS  # here: importing the CLI stays free of numpy

    p = _Parser(prog="growcli", description="Grow shapes from YAML recipes (Combaz & Neyret 2006).")
    p.add_argument("--version", action="version", version=f"growcli {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    def overrides(q: argparse.ArgumentParser) -> None:
        q.add_argument(
            "--set", dest="overrides", action="append", default=[], metavar="KEY.PATH=VALUE",
            help="override a recipe field (repeatable), e.g. --set mesh.edge=0.05 --set output.formats=[ply,obj]",
        )

    v = sub.add_parser("validate", help="check recipes without running them")
    v.add_argument("recipes", nargs="+", metavar="RECIPE")
    overrides(v)

    sub.add_parser("tools", help="list every growth tool with its fields and defaults (from the schema)")

    r = sub.add_parser("run", help="grow a recipe")
    r.add_argument("recipe", metavar="RECIPE")
    r.add_argument(
        "-o", "--output", default="outputs", metavar="DIR", help="results go to DIR/<name>/ (default: outputs)"
    )
    r.add_argument("--seed", type=int, default=None, metavar="N", help="replace the recipe's seed")
    overrides(r)
    r.add_argument("--frames", default=None, metavar="SPEC", help="write only these frames, e.g. 1-100x2 or 1,3,9-12")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.add_argument(
        "--log-format", choices=("text", "json"), default="text", help="progress as text or one JSON event per line"
    )
    r.add_argument("--resume", action="store_true", help="continue a killed run from its last checkpoint")
    r.add_argument("--strict", action="store_true",
                   help="exit 1 when the run ends with warnings (solves on the iteration cap, self-intersections)")
    r.add_argument(
        "--explain", action="store_true", help="print the rules' derivation (time, tool, rule, action, result) on stdout"
    )

    d = sub.add_parser("render", help="preview pictures of existing meshes or run folders")
    d.add_argument("targets", nargs="+", metavar="MESH_OR_DIR", help="mesh files, or run folders (with manifest.json)")
    d.add_argument(
        "-o", "--output", default=None, metavar="OUT",
        help="folder for the pictures, or the picture's file name when there is one (default: next to each mesh)",
    )
    d.add_argument("--format", choices=IMAGE_FORMATS, default=None, help="png (8-bit sRGB, default) or exr (half, linear)")
    d.add_argument("--size", type=int, default=512, metavar="PIXELS", help="width and height (default: 512)")
    d.add_argument("--frames", action="store_true", help="for a run folder, also render every frame's mesh")
    d.add_argument("--attribute", default=None, metavar="NAME", help="colour by this per-vertex attribute (PLY, GLB)")
    d.add_argument("--views", default=None, metavar="LIST",
                   help="front, side, top, three_quarter and/or turntable[:N], comma-separated: one view's picture, "
                        "or a labelled sheet NAME.views.png of several")

    b = sub.add_parser("batch", help="grow many variants of a recipe (seeds x its sweep: section)")
    b.add_argument("recipe", metavar="RECIPE")
    b.add_argument("--variants", type=int, default=1, metavar="N", help="seeds per sweep point (default: 1)")
    b.add_argument(
        "-o", "--output", default="outputs", metavar="DIR", help="variants go to DIR/<name>/v0000/ ... (default: outputs)"
    )
    b.add_argument("-j", "--workers", type=int, default=1, metavar="K", help="worker processes (default: 1)")
    b.add_argument("--seed", type=int, default=None, metavar="S", help="batch seed (default: the recipe's seed)")
    overrides(b)
    b.add_argument("--dry-run", action="store_true", help="print the plan (seeds, parameters, folders); run nothing")
    b.add_argument("--max-variants", type=int, default=100_000, metavar="N",
                   help="refuse a plan of more than N variants (default: 100000)")
    b.add_argument("--only", default=None, metavar="SPEC", help="run only these variants, e.g. 17 or 0-9 or 1,3,5")
    b.add_argument(
        "--shard", default=None, metavar="I/N",
        help="run variants k with k %% N == I (default from SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT)",
    )
    b.add_argument(
        "--scheduler", default="local", metavar="WHERE",
        help="local (process pool, default), dask-local (a LocalCluster on 127.0.0.1) or dask://HOST:PORT",
    )
    b.add_argument("--no-contact-sheet", action="store_true", help="do not write contact_sheet.png")
    b.add_argument(
        "--usd", action="store_true",
        help="also write <name>.usda: a variant set over the variants' time-sampled meshes (needs growcli[usd])",
    )
    b.add_argument("--quiet", action="store_true", help="no progress output")
    b.add_argument(
        "--log-format", choices=("text", "json"), default="text",
        help="progress on stderr as text or one JSON event per line; stdout: the files written (one JSON object)",
    )
    return p


def _print_diagnostics(err) -> None:
    for d in err.diagnostics:
        print(d, file=sys.stderr)


def _validate(args: argparse.Namespace) -> int:
    from growcli.recipe import RecipeError, load_recipe, setup_diagnostic
    from growcli.exitcodes import SetupError
    from growcli.scene import check_setup

    bad = False
    for path in args.recipes:
        try:
            recipe = load_recipe(path, args.overrides)
        except RecipeError as e:
            _print_diagnostics(e)
            bad = True
            continue
        try:  # what `growcli run` checks before its first step too: the scene the recipe sets up
            check_setup(recipe)
        except SetupError as e:
            print(setup_diagnostic(recipe, str(e)), file=sys.stderr)
            bad = True
        else:
            print(f"OK {path}")
    return Exit.USAGE if bad else Exit.OK


def _run(args: argparse.Namespace) -> int:
    frames = None
    if args.frames is not None:
        try:
            frames = parse_frames_spec(args.frames)
        except ValueError as e:
            print(f"growcli run: --frames {args.frames}: {e}", file=sys.stderr)
            return Exit.USAGE
    from growcli.signals import StopRequests

    with StopRequests():  # a run stops at its safe points only, from here (growcli/run.py)
        return _run_recipe(args, frames)


def _run_recipe(args: argparse.Namespace, frames: tuple[int, ...] | None) -> int:
    from growcli.options import RunOptions
    from growcli.recipe import RecipeError, load_recipe

    try:
        recipe = load_recipe(args.recipe, args.overrides, seed=args.seed)
    except RecipeError as e:
        _print_diagnostics(e)
        return Exit.USAGE
    if frames is not None:
        n = len(recipe.time.frame_steps())
        if frames[-1] > n:
            past = f"frame {frames[-1]} is past the last frame (the recipe makes {n})"
            print(f"growcli run: --frames {args.frames}: {past}", file=sys.stderr)
            return Exit.USAGE
    from growcli.run import run_recipe

    options = RunOptions(output=args.output, frames=frames, quiet=args.quiet,
                         log_format=args.log_format, resume=args.resume, explain=args.explain,
                         strict=args.strict)
    # Contract: run_recipe(recipe, options) returns the exit code (0 done, 1 failed).
    code = run_recipe(recipe, options)
    if not isinstance(code, int):
        raise TypeError(f"run_recipe returned {code!r}, expected an exit code")
    return code


def _batch(args: argparse.Namespace) -> int:
    from growcli.batch.command import batch_command

    return batch_command(args)


def _tools(args: argparse.Namespace) -> int:
    from growcli.recipe import describe_tools

    print(describe_tools(), end="")
    return Exit.OK


def _render(args: argparse.Namespace) -> int:
    from growcli.output.preview import render_command

    return render_command(args)


COMMANDS = {"validate": _validate, "tools": _tools, "run": _run, "render": _render, "batch": _batch}


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (``argv`` None: ``sys.argv``); returns the exit code.

    One signal handler serves the whole command (growcli/signals.py), installed first: a signal
    during start-up ends the command with 130 / 143 before it writes anything. Called as the
    process's own entry (``argv`` None) the handler stays to the end of the process, so a signal
    after the work completed cannot kill it on its way out; called with ``argv`` (in-process) it is
    restored on return and a signal it took is handed on to the handler restored, so the caller
    is interrupted too (``KeyboardInterrupt`` from here under Python's default SIGINT handler).
    """
    lifetime = Signals(deferred=True).__enter__()
    try:
        code = _main(argv, lifetime)
        lifetime.complete(code)  # decided: a signal from now on is noted, never raised
        return code
    finally:
        if argv is not None:
            lifetime.restore()
        else:  # exiting: ignored, not reset to the default action that would kill the process on its way out
            for s in SIGNALS:
                signal.signal(s, signal.SIG_IGN)


def _main(argv: Sequence[str] | None, lifetime: Signals) -> int:
    from growcli.signals import exit_code, interrupt_behind

    command = "growcli"
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except _UsageError as e:
            e.parser.print_usage(sys.stderr)
            print(f"{e.parser.prog}: error: {e.message}", file=sys.stderr)
            return Exit.USAGE
        except SystemExit as e:  # --help and --version
            return e.code if isinstance(e.code, int) else Exit.OK
        command = f"growcli {args.command}"
        lifetime.start()  # a signal noted during start-up stops the command here, before it writes
        return COMMANDS[args.command](args)
    except KeyboardInterrupt as e:
        if lifetime.completed is not None:  # the work completed before the signal
            return lifetime.completed
        print("growcli: interrupted", file=sys.stderr)
        return exit_code(e)
    except Exception as e:  # the last line of defence: a message, not a traceback
        from growcli.exitcodes import os_error_exit, system_fault

        ki = interrupt_behind(e)
        if isinstance(e, OSError) and ki is None:  # a path that is wrong (2) or the system refusing (4), said so
            print(f"{command}: {system_fault(e)}", file=sys.stderr)
            return os_error_exit(e)
        if ki is not None:  # an interrupt that landed inside a compiled kernel
            print("growcli: interrupted", file=sys.stderr)
            return exit_code(ki)
        if os.environ.get("GROWCLI_DEBUG"):
            raise
        what = f"{type(e).__name__}: {e}"
        print(f"growcli: internal error: {what} (set GROWCLI_DEBUG=1 for the traceback)", file=sys.stderr)
        return Exit.FAILED


if __name__ == "__main__":
    sys.exit(main())
