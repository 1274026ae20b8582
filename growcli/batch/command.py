"""The ``growcli batch`` command (growcli/batch/__init__.py): checks its options, makes the plan,
runs what the batch folder does not hold yet, and rebuilds the summary, sheet and stage."""

from __future__ import annotations

import json
import re
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path

from .. import recipe as rc
from ..exitcodes import Exit
from ..output import atomic
from ..output import runfolder
from .plan import BatchUsageError, Plan, Recipes, Variant, make_plan, parameter_differences, variant_command
from .records import (
    CONTACT_SHEET,
    RECORDS,
    SUMMARY,
    append_record,
    batch_lock,
    contact_sheet,
    file_records,
    read_records,
    summarise,
    variant_state,
)
from .workers import Result, Task, run_dask, run_local


def _print_plan(plan: Plan, recipes: Mapping[int, rc.Recipe], records: dict[int, dict]) -> None:
    """The plan, a line per variant as its state is found (a long plan streams)."""
    base = plan.family.base.resolved()
    print(f"batch {plan.name}: {len(plan.variants)} variants ({plan.points} sweep point{'s' * (plan.points != 1)}"
          f" x {plan.replicas} seed{'s' * (plan.replicas != 1)}), {len(plan.selected)} selected")
    print(f"recipe {plan.recipe_path} sha256 {plan.sha256}, batch seed {plan.batch_seed}")
    print(f"output {plan.root}/", flush=True)
    texts: dict[int, str] = {}  # per sweep point: parameter_differences leaves the seed out
    for k in plan.selected:
        v = plan.variants[k]
        if v.point not in texts:
            diffs = parameter_differences(base, plan.recipe(v).resolved())
            texts[v.point] = " ".join(f"{p}={json.dumps(x)}" for p, x in diffs.items()) or "(base parameters)"
        state = variant_state(plan, v, recipes, records)[0]
        print(f"  {v.folder}  seed {v.seed:<19d}  {state:<7s}  {plan.root / v.folder}/  {texts[v.point]}")


def batch_command(args, worker_hook: Callable[[Task], None] | None = None) -> int:
    """``growcli batch``: ``args`` as parsed by growcli.cli.

    ``worker_hook(task)``, a module-level function (it travels to the workers by reference), is
    called in the worker before each attempt: how the tests inject faults (a killed worker, a slow
    checkpoint). The CLI never passes one.
    """
    try:
        return _batch(args, worker_hook)
    except BatchUsageError as e:
        print(f"growcli batch: {e}", file=sys.stderr)
        return Exit.USAGE
    except rc.RecipeError as e:
        for d in e.diagnostics:
            print(d, file=sys.stderr)
        return Exit.USAGE


def _batch(args, worker_hook: Callable[[Task], None] | None = None) -> int:
    if args.variants < 1:
        raise BatchUsageError(f"--variants {args.variants}: expected at least 1")
    if args.workers < 1:
        raise BatchUsageError(f"--workers {args.workers}: expected at least 1")
    if args.seed is not None and not 0 <= args.seed < 2**63:
        raise BatchUsageError(f"--seed {args.seed}: expected 0 <= seed < 2^63")
    scheduler = args.scheduler
    if scheduler not in ("local", "dask-local") and not re.fullmatch(r"dask://[^\s/:]+:\d+", scheduler):
        raise BatchUsageError(f"--scheduler {scheduler}: expected local, dask-local or dask://HOST:PORT")
    if args.usd:
        try:
            from ..output import usd

            usd.pxr_modules()
        except ImportError as e:
            raise BatchUsageError(f"--usd: {e}") from None
    family = rc.load_family(args.recipe, args.overrides)
    total = len(family.points) * args.variants
    if total > args.max_variants:
        raise BatchUsageError(f"--variants {args.variants} x {len(family.points)} sweep point"
                              f"{'s' * (len(family.points) != 1)} = {total:,} variants, over --max-variants "
                              f"{args.max_variants:,} (raise it to run a plan this large)")
    plan = make_plan(family, replicas=args.variants, batch_seed=args.seed, output=args.output, only=args.only,
                     shard=args.shard)
    # Every sweep point must validate before anything runs; the variants of one point differ only in
    # their seed, so the others' recipes are built when they are needed.
    for v in plan.variants[: plan.points]:
        plan.recipe(v)
    recipes = Recipes(plan)
    records_path = plan.root / RECORDS
    records = read_records(records_path)
    if args.dry_run:
        _print_plan(plan, recipes, records)
        return Exit.OK
    states = {k: variant_state(plan, plan.variants[k], recipes, records) for k in plan.selected}
    started = time.time()
    log_json = getattr(args, "log_format", "text") == "json"

    def say(msg: str, **data) -> None:
        """Progress on stderr: the message, or one JSON event per line with ``--log-format json``."""
        if args.quiet:
            return
        line = json.dumps({"event": "batch", "message": msg, **data}, sort_keys=True) if log_json else msg
        print(line, file=sys.stderr, flush=True)

    def record(v: Variant, result: Result, attempts: int, adopted: bool = False) -> None:
        r = recipes[v.index]
        rec = {"index": v.index, "folder": v.folder, "seed": v.seed, "point": v.point,
               "sweep": dict(plan.family.points[v.point].values), "status": result.status,
               "reason": result.reason, "attempts": attempts, "resumed": result.resumed,
               "adopted": adopted, "seconds": result.seconds, "files": result.files,
               "recipe_sha256": plan.sha256, "command": variant_command(plan, v, args.overrides),
               "overrides": list(r.overrides), "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        append_record(records_path, rec)
        records[v.index] = rec
        if rec["status"] == "done":
            say(f"{v.folder} done ({rec['seconds']:.1f} s{', resumed' if rec['resumed'] else ''})",
                folder=v.folder, status="done", seconds=rec["seconds"], resumed=rec["resumed"])
        else:
            say(f"{v.folder} failed: {rec['reason']}", folder=v.folder, status="failed", reason=rec["reason"])

    tasks: list[Task] = []
    for k in plan.selected:
        v = plan.variants[k]
        state, detail = states[k]
        folder = plan.root / v.folder
        if state == "done":
            say(f"{v.folder} already done (verified), skipped", folder=v.folder, status="done", skipped=True)
            continue
        if state == "adopt":
            record(v, Result(v.index, "done", files=file_records(folder)), 0, adopted=True)
            continue
        if state == "corrupt":  # its run's own files go to vNNNN.previous/ (growcli/output/runfolder.py)
            try:
                with runfolder.FolderLock(folder, "growcli batch (setting a changed variant aside)"):
                    runfolder.set_aside(folder, recipes[k].name)
            except runfolder.FolderRefused as e:
                record(v, Result(v.index, "failed", str(e)), 0)
                continue
            say(f"{v.folder}: {detail}; the old run is kept as {v.folder}.previous, redoing")
        r = recipes[k]
        if r.source is not None:  # workers may run elsewhere (a Dask cluster): absolute paths
            r._source = Path(r.source).resolve()
        tasks.append(Task(k, str(folder.resolve()), r, worker_hook))
    plan.root.mkdir(parents=True, exist_ok=True)
    by_index = {v.index: v for v in plan.variants}
    if tasks:
        say(f"growcli batch: {len(tasks)} variant{'s' * (len(tasks) != 1)} to run on {scheduler}"
            f" ({args.workers} worker{'s' * (args.workers != 1)})")
        def report(result: Result, attempts: int) -> None:
            record(by_index[result.index], result, attempts)

        if scheduler == "local":
            run_local(tasks, args.workers, report)
        else:
            run_dask(tasks, args.workers, scheduler, report)
    # Shards of one batch may finish at once: what they write for the whole batch is rebuilt from
    # the journal (every shard's records) under one lock, so the last writer's view is complete.
    with batch_lock(plan.root):
        records = read_records(records_path)
        summary = summarise(plan, records, started, len(tasks), args.workers, scheduler)
        atomic.atomic_write_json(plan.root / SUMMARY, summary)
        if not args.no_contact_sheet:
            contact_sheet(plan, plan.root / CONTACT_SHEET)
        if args.usd:
            from ..output import usd

            finished = [(v.folder, v.seed, dict(plan.family.points[v.point].values)) for v in plan.variants
                        if records.get(v.index, {}).get("status") == "done" and records[v.index].get("seed") == v.seed]
            if finished:
                usd.export_batch(plan.root, finished, plan.family.base.output.meters_per_unit)
    failed = [f for f in summary["failed"] if f["index"] in set(plan.selected)]
    done = sum(1 for k in plan.selected if records.get(k, {}).get("status") == "done")
    say(f"growcli batch: {done} of {len(plan.selected)} selected variants done, {len(failed)} failed"
        f" -> {plan.root / SUMMARY}", done=done, failed=len(failed), summary=str(plan.root / SUMMARY))
    for f in failed:
        print(f"growcli batch: {f['folder']} failed: {f['reason']}", file=sys.stderr)
    code = Exit.SOME_FAILED if failed else Exit.OK
    _print_written(plan, [by_index[t.index] for t in tasks], records, code, log_json, args)
    return code


def _print_written(plan: Plan, ran: list[Variant], records: dict, code: int, log_json: bool, args) -> None:
    """stdout: the manifest of every variant run now and done, then the batch's own files."""
    paths = [plan.root / v.folder / "manifest.json" for v in ran if records.get(v.index, {}).get("status") == "done"]
    paths += [plan.root / RECORDS, plan.root / SUMMARY]
    if not args.no_contact_sheet:
        paths.append(plan.root / CONTACT_SHEET)
    if args.usd:
        paths.append(plan.root / f"{plan.root.name}.usda")
    paths = [str(p) for p in paths if p.is_file()]
    if log_json:
        print(json.dumps({"exit_code": code, "summary": str(plan.root / SUMMARY), "written": paths}, sort_keys=True))
    else:
        for p in paths:
            print(p)
    sys.stdout.flush()
