"""`growcli batch`: many variants of one recipe (seeds x sweep points), locally, on Dask or a farm.

A batch is a plan of variants, numbered 0 ... n-1. Variant ``k`` takes sweep point ``k % P`` (of
the recipe's ``P`` sweep points, 1 without a sweep) and replica ``k // P``, and its seed is drawn
from the stream ``variant`` (``k``) of ``(recipe sha256, batch seed)`` (growcli/streams.py): a variant
depends on nothing but the recipe, the batch seed and its own number, so it is the same run alone
(``--only k``), in any batch that contains it, on any executor and any number of workers.

Layout of ``DIR/<name>/``::

    v0000/ ... v0019/        one run folder per variant (the files of ``growcli run``)
    batch.jsonl              one JSON line per finished attempt (appended atomically)
    batch_summary.json       the state of every variant of the plan (rewritten atomically)
    contact_sheet.png        every variant's preview, labelled with its number and seed
    .batch.lock              held while a shard rebuilds the summary, sheet and stage from the journal

A rerun skips variants whose record says done and whose files still have the recorded sizes and
SHA-256, resumes interrupted ones from their checkpoint, and redoes the rest. A worker that dies
(killed process) has its variant retried once, then reported failed. Exit codes: 0 all selected
variants done, 2 bad recipe or usage, 3 some variants failed (reasons listed), 130 interrupted (143 on SIGTERM).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import re
import sys
import time
import uuid
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from . import recipe as rc
from .output import state as io
from .output import atomic
from .output import runfolder
from .output.contact_sheet import Tile, write_contact_sheet
from .exitcodes import Exit, SetupError, system_fault
from .options import RunOptions

RECORDS = "batch.jsonl"
SUMMARY = "batch_summary.json"
LOCK = ".batch.lock"
CONTACT_SHEET = "contact_sheet.png"
MAX_ATTEMPTS = 2  # a variant whose worker died is retried once
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1", "OPENIMAGEIO_THREADS": "1"}


class BatchUsageError(Exception):
    """Bad options (exit 2)."""


# ------------------------------------------------------------------------------------------------
# The plan


def variant_seed(sha256: str, batch_seed: int, index: int) -> int:
    """Seed of variant ``index`` (63 bits, a valid recipe seed)."""
    import numpy as np

    from .streams import seed_sequence

    ss = seed_sequence((int(sha256, 16), int(batch_seed)), "variant", index)
    return int(ss.generate_state(1, np.uint64)[0]) >> 1


@dataclass(frozen=True)
class Variant:
    index: int
    point: int
    seed: int
    folder: str


@dataclass
class Plan:
    name: str
    recipe_path: Path
    sha256: str
    batch_seed: int
    replicas: int
    family: rc.RecipeFamily
    variants: list[Variant]
    selected: list[int]
    root: Path  # DIR/<name>

    @property
    def points(self) -> int:
        return len(self.family.points)

    def recipe(self, v: Variant) -> rc.Recipe:
        return self.family.variant(v.point, v.seed)


def parse_only(spec: str, total: int) -> list[int]:
    """Variant numbers (0-based) of ``--only``: ``17``, ``0-9``, ``1,3,5-7``."""
    out: set[int] = set()
    for item in spec.split(","):
        m = re.fullmatch(r"\s*(\d+)(?:-(\d+))?\s*", item)
        if not m:
            raise BatchUsageError(f"--only {spec}: {item.strip()!r} is not a variant number or range (e.g. 17, 0-9, 1,3,5-7)")
        a = int(m[1])
        b = int(m[2]) if m[2] else a
        if b < a:
            raise BatchUsageError(f"--only {spec}: {item.strip()!r} ends before it starts")
        if b >= total:
            raise BatchUsageError(f"--only {spec}: variant {b} does not exist (the batch has {total}: 0-{total - 1})")
        out.update(range(a, b + 1))
    return sorted(out)


def parse_shard(spec: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", spec)
    if not m:
        raise BatchUsageError(f"--shard {spec}: expected i/N, e.g. 0/4 (shard i of N, counted from 0)")
    i, n = int(m[1]), int(m[2])
    if n < 1 or i >= n:
        raise BatchUsageError(f"--shard {spec}: expected 0 <= i < N")
    return i, n


def slurm_shard(environ: dict[str, str]) -> tuple[int, int] | None:
    """(i, N) from SLURM_ARRAY_TASK_ID / _COUNT (/ _MIN), or None outside an array job."""
    if "SLURM_ARRAY_TASK_COUNT" not in environ or "SLURM_ARRAY_TASK_ID" not in environ:
        return None
    try:
        n = int(environ["SLURM_ARRAY_TASK_COUNT"])
        i = int(environ["SLURM_ARRAY_TASK_ID"]) - int(environ.get("SLURM_ARRAY_TASK_MIN", "0"))
    except ValueError:
        raise BatchUsageError("SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT / SLURM_ARRAY_TASK_MIN are not integers") from None
    if n < 1 or not 0 <= i < n:
        raise BatchUsageError(f"SLURM array task {i} of {n}: expected a contiguous array such as --array=0-{max(n - 1, 0)}")
    return i, n


def make_plan(family: rc.RecipeFamily, *, replicas: int, batch_seed: int | None, output, only: str | None,
              shard: str | None, environ: dict[str, str] | None = None) -> Plan:  # fmt: skip
    base = family.base
    seed = base.seed if batch_seed is None else batch_seed
    P = len(family.points)
    total = P * replicas
    width = max(4, len(str(total - 1)))
    variants = [Variant(k, k % P, variant_seed(base.sha256, seed, k), f"v{k:0{width}d}") for k in range(total)]
    selected = list(range(total))
    if only is not None:
        selected = parse_only(only, total)
    sh = parse_shard(shard) if shard is not None else slurm_shard(dict(os.environ if environ is None else environ))
    if sh is not None:
        i, n = sh
        selected = [k for k in selected if k % n == i]
    return Plan(base.name, Path(base.source), base.sha256, seed, replicas, family, variants, selected,
                Path(output) / base.name)


def _flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for k, v in obj.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out or {prefix[:-1]: {}}
    if isinstance(obj, list) and obj and any(isinstance(x, (dict, list)) for x in obj):
        out = {}
        for i, v in enumerate(obj):
            out.update(_flatten(v, f"{prefix}{i}."))
        return out
    return {prefix[:-1]: obj}


def parameter_differences(base: dict, variant: dict) -> dict[str, Any]:
    """Dotted paths whose resolved value differs from the base recipe's (seed left out)."""
    a, b = _flatten(base), _flatten(variant)
    return {k: b.get(k) for k in sorted(set(a) | set(b)) if k != "seed" and a.get(k) != b.get(k)}


def variant_command(plan: Plan, v: Variant, overrides) -> list[str]:
    """A ``growcli run`` command line that grows this variant by itself, into
    ``DIR/<name>.runs/vNNNN/<name>/``: beside the batch, never into it (``-o DIR`` would make the
    run set the whole batch folder aside as an earlier run)."""
    cmd = ["growcli", "run", str(plan.recipe_path), "--seed", str(v.seed)]
    for text in (*overrides, *plan.family.points[v.point].overrides()):
        cmd += ["--set", text]
    return cmd + ["-o", str(plan.root.with_name(plan.root.name + ".runs") / v.folder)]


# ------------------------------------------------------------------------------------------------
# Files, records, verification


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def file_records(folder: Path) -> dict[str, dict[str, Any]]:
    """Size and SHA-256 of every file under ``folder`` (relative POSIX paths, sorted)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() and not atomic.is_temp(p):
            out[p.relative_to(folder).as_posix()] = {"size": p.stat().st_size, "sha256": sha256_file(p)}
    return out


def verify_files(folder: Path, files: dict[str, dict[str, Any]]) -> str:
    """Why the files recorded for ``folder`` do not match what is there ('' when they all do)."""
    for rel, want in files.items():
        p = folder / rel
        if not p.is_file():
            return f"{rel} is missing"
        if p.stat().st_size != want["size"]:
            return f"{rel} has {p.stat().st_size} bytes, {want['size']} recorded"
        if sha256_file(p) != want["sha256"]:
            return f"{rel} does not match its recorded SHA-256"
    return ""


def append_record(path: Path, record: dict[str, Any]) -> None:
    """Append one JSON line with a single ``write`` on an O_APPEND descriptor, then fsync: a
    reader sees whole lines only (an interrupted write leaves at most a torn last line, which
    :func:`read_records` skips)."""
    line = (json.dumps(record, sort_keys=True, allow_nan=False, ensure_ascii=False) + "\n").encode("utf-8")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        # A torn line from an earlier crash would swallow this one: start on a fresh line.
        if os.fstat(fd).st_size > 0:
            with open(path, "rb") as f:
                f.seek(-1, os.SEEK_END)
                if f.read(1) != b"\n":
                    line = b"\n" + line
        os.write(fd, line)
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def _batch_lock(root: Path):
    """An exclusive lock on the batch folder, held across processes (shards) on one file system."""
    fd = os.open(root / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def read_records(path: Path) -> dict[int, dict[str, Any]]:
    """The latest record of each variant in ``batch.jsonl`` (unreadable lines are skipped)."""
    latest: dict[int, dict[str, Any]] = {}
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        return latest
    for line in text.splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(rec, dict) and isinstance(rec.get("index"), int):
            latest[rec["index"]] = rec
    return latest


def _manifest_status(folder: Path) -> dict[str, Any] | None:
    try:
        return json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


class _Recipes(dict):
    """Variant number -> its recipe, validated on first use (a plan may hold many thousands)."""

    def __init__(self, plan: Plan):
        super().__init__()
        self.plan = plan

    def __missing__(self, k: int) -> rc.Recipe:
        r = self[k] = self.plan.recipe(self.plan.variants[k])
        return r


def variant_state(plan: Plan, v: Variant, recipes: Mapping[int, rc.Recipe], records: dict[int, dict]) -> tuple[str, str]:
    """(state, detail): ``done`` (verified), ``adopt`` (a finished run without a record),
    ``corrupt`` (finished but its files changed, or a run of other parameters), ``partial``,
    ``failed`` or ``missing``. ``recipes`` is read only for a folder that holds a finished run."""
    folder = plan.root / v.folder
    m = _manifest_status(folder)
    rec = records.get(v.index)
    if m is None:
        if rec is not None and rec.get("status") == "failed":
            return "failed", rec.get("reason") or ""
        return ("partial", "no manifest") if folder.exists() else ("missing", "")
    if m.get("status") in io.FINISHED:
        if not _compatible(m, recipes[v.index]):
            return "corrupt", "it holds a finished run of other parameters or another seed"
        if rec is not None and rec.get("status") == "done" and rec.get("seed") == v.seed:
            problem = verify_files(folder, rec.get("files", {}))
            return ("corrupt", problem) if problem else ("done", "")
        return "adopt", "finished run without a batch record"
    if m.get("status") == "failed":
        return "failed", m.get("reason") or ""
    return "partial", "interrupted run"


# ------------------------------------------------------------------------------------------------
# One variant, in a worker


@dataclass(frozen=True)
class Task:
    """One variant for a worker (it travels to the worker by pickle: a local pool or Dask)."""

    index: int
    folder: str  # absolute: workers may run elsewhere
    recipe: rc.Recipe
    hook: Callable[[Task], None] | None = None  # fault injection (tests): run in the worker before each attempt
    attempt: int = 1


@dataclass(frozen=True)
class Result:
    """What a worker reports for one task (``files``: the run's files and their hashes when done)."""

    index: int
    status: str  # "done" or "failed"
    reason: str | None = None
    resumed: bool = False
    seconds: float = 0.0
    files: dict[str, dict[str, Any]] = field(default_factory=dict)


def limit_threads() -> None:
    """One BLAS / OpenMP / numba / OpenImageIO thread in this process."""
    for k, v in THREAD_ENV.items():
        os.environ[k] = v
    try:
        from threadpoolctl import threadpool_limits

        if "numpy" in sys.modules:  # already loaded (a Dask worker): limit the live pools
            threadpool_limits(1)
    except ImportError:  # pragma: no cover - threadpoolctl is optional
        pass


def _compatible(manifest: dict, recipe: rc.Recipe) -> bool:
    from .checkpoint import manifest_matches  # the engine is imported in the workers only

    return manifest_matches(manifest, recipe)


def run_variant(task: Task) -> Result:
    """Grow one variant into ``task.folder`` (resuming an interrupted run of the same recipe);
    returns its result record. Runs in a worker process (local pool or Dask)."""
    limit_threads()
    import OpenImageIO as oiio

    oiio.attribute("threads", 1)
    t0 = time.perf_counter()
    try:
        return _grow_variant(task, t0)
    except OSError as e:  # its folder met a full disk, a forbidden or vanished folder: this variant's failure, named
        return Result(task.index, "failed", system_fault(e), seconds=round(time.perf_counter() - t0, 3))


def _grow_variant(task: Task, t0: float) -> Result:
    from . import run as runmod

    recipe = task.recipe
    folder = Path(task.folder)
    resume = False
    m = _manifest_status(folder)
    if m is not None and m.get("status") in ("running", "interrupted") and (folder / runfolder.CHECKPOINT).is_file() and _compatible(m, recipe):
        resume = True
    elif folder.exists():  # a partial or failed attempt, never a finished one (the parent checks): its own files
        try:
            runfolder.clear(folder, recipe.name)
        except runfolder.FolderRefused as e:
            return Result(task.index, "failed", str(e), seconds=round(time.perf_counter() - t0, 3))
    if task.hook is not None:  # fault injection: batch_command's worker_hook (tests)
        task.hook(task)
    args = RunOptions(output=str(folder.parent), quiet=True, resume=resume)
    progress = runmod.Progress(recipe.time.n_steps, True, "text")
    reason = None
    try:
        code = runmod.run_into(recipe, args, folder, progress)
    except SetupError as e:
        code, reason = Exit.USAGE, str(e)
    finally:
        progress.close()
    m = _manifest_status(folder) or {}
    status = "done" if code == Exit.OK and m.get("status") in io.FINISHED else "failed"
    if status == "failed" and reason is None:
        reason = m.get("reason") or f"growcli run exited with {code}"
    return Result(task.index, status, reason, resume, round(time.perf_counter() - t0, 3),
                  file_records(folder) if status == "done" else {})


# ------------------------------------------------------------------------------------------------
# Executors: each calls ``report(index, result)`` once per task, ``result`` None-free.


def _die_with_parent() -> None:
    """Linux: this process gets SIGKILL when its parent dies, so a killed batch leaves no worker
    writing into a folder that a rerun is about to use (best effort elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _pool_worker(conn, parent_pid: int) -> None:  # pragma: no cover - runs in a child process
    from .signals import Signals

    # SIGTERM (the batch stopping it) and SIGINT (Ctrl-C, to the whole process group) raise in the
    # variant's run, which marks its manifest interrupted before the worker returns
    Signals().__enter__()
    limit_threads()
    _die_with_parent()
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        return
    while True:
        try:
            task = conn.recv()
        except (EOFError, KeyboardInterrupt):
            return
        if task is None:
            return
        try:
            result = run_variant(task)
        except KeyboardInterrupt:
            return
        except BaseException as e:  # noqa: BLE001 - reported as the variant's failure
            result = Result(task.index, "failed", f"internal error: {type(e).__name__}: {e}")
        conn.send(result)


def _dead(index: int, why: str) -> Result:
    return Result(index, "failed", why)


def run_local(tasks: list[Task], workers: int, report: Callable[[Result, int], None]) -> None:
    """A pool of ``workers`` spawned processes, one task at a time each; a worker that dies is
    replaced and its task retried once."""
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context("spawn")
    pending = deque((t, 1) for t in tasks)
    busy: dict[Any, tuple[Any, Any, Task, int]] = {}  # conn -> (process, conn, task, attempt)

    def start():
        parent, child = ctx.Pipe()
        p = ctx.Process(target=_pool_worker, args=(child, os.getpid()), daemon=True, name="growcli-batch-worker")
        p.start()
        child.close()
        return p, parent

    idle = []
    lost = 0
    try:
        for _ in range(min(workers, len(tasks))):
            idle.append(start())
        while pending or busy:
            while pending and idle:
                p, conn = idle.pop()
                task, attempt = pending.popleft()
                try:
                    conn.send(replace(task, attempt=attempt))
                except (OSError, ValueError):  # an idle worker that died: replace it, keep the task
                    p.join(1)
                    conn.close()
                    lost += 1
                    if lost > 3 * workers:
                        raise RuntimeError(f"batch workers keep dying before taking work (exit code {p.exitcode})")
                    pending.appendleft((task, attempt))
                    idle.append(start())
                    continue
                busy[conn] = (p, conn, task, attempt)
            ready = wait(list(busy) + [b[0].sentinel for b in busy.values()])
            for conn in list(busy):
                p, _, task, attempt = busy[conn]
                result = None
                if conn in ready:
                    try:
                        result = conn.recv()
                    except (EOFError, OSError):
                        result = None
                elif p.sentinel not in ready:
                    continue
                if result is not None:
                    del busy[conn]
                    idle.append((p, conn))
                    report(result, attempt)
                    continue
                # the worker died with this task
                del busy[conn]
                p.join(5)
                conn.close()
                why = f"worker process died (exit code {p.exitcode})"
                if attempt < MAX_ATTEMPTS:
                    pending.appendleft((task, attempt + 1))
                    print(f"growcli batch: {Path(task.folder).name}: {why}; retrying", file=sys.stderr)
                else:
                    report(_dead(task.index, f"{why} on each of {attempt} attempts"), attempt)
                if pending:
                    idle.append(start())
    finally:
        for p, conn in idle + [(b[0], b[1]) for b in busy.values()]:
            try:
                conn.send(None)
            except (OSError, ValueError):
                pass
        for p, conn in idle + [(b[0], b[1]) for b in busy.values()]:
            p.join(2 if not busy else 0.1)
            if p.is_alive():
                p.terminate()  # SIGTERM: a running variant marks its manifest interrupted, then the worker ends
                p.join(10)
            if p.is_alive():
                p.kill()
                p.join()
            conn.close()


def run_dask(tasks: list[Task], workers: int, scheduler: str, report: Callable[[Result, int], None]) -> None:
    """On Dask: ``dask-local`` starts a LocalCluster of ``workers`` processes on 127.0.0.1 (closed
    afterwards); ``dask://HOST:PORT`` uses a running scheduler. Unique keys, ``pure=False``; a task
    whose worker dies is retried once (``distributed.scheduler.allowed-failures`` = 1 for the local
    cluster; a remote scheduler uses its own setting)."""
    try:
        import dask
        from distributed import Client, LocalCluster, as_completed
        from distributed.scheduler import KilledWorker
    except ImportError as e:
        raise BatchUsageError(f"--scheduler {scheduler} needs dask.distributed ({e.name} is not installed)") from None
    run_id = uuid.uuid4().hex[:8]
    cluster = None
    with dask.config.set({"distributed.scheduler.allowed-failures": MAX_ATTEMPTS - 1,
                          "distributed.nanny.pre-spawn-environ": {**THREAD_ENV, "MALLOC_TRIM_THRESHOLD_": 65536}}):
        try:
            if scheduler == "dask-local":
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None, scheduler_port=0, silence_logs=40)
                client = Client(cluster, timeout="60s")
            else:
                address = "tcp://" + scheduler[len("dask://"):]
                try:
                    client = Client(address, timeout="15s")
                except (OSError, TimeoutError) as e:
                    raise BatchUsageError(f"--scheduler {scheduler}: cannot reach the Dask scheduler: {e}") from None
            try:
                futures = {}
                for t in tasks:
                    key = f"growcli-{Path(t.folder).name}-{run_id}"
                    futures[client.submit(run_variant, replace(t, attempt=1), key=key, pure=False, retries=0)] = t
                for fut in as_completed(list(futures)):
                    t = futures[fut]
                    try:
                        report(fut.result(), 1)
                    except KilledWorker:
                        report(_dead(t.index, f"worker process died on each of {MAX_ATTEMPTS} attempts"), MAX_ATTEMPTS)
                    except Exception as e:  # noqa: BLE001 - the variant's failure
                        report(_dead(t.index, f"internal error: {type(e).__name__}: {e}"), 1)
            finally:
                client.close()
        finally:
            if cluster is not None:
                cluster.close()


# ------------------------------------------------------------------------------------------------
# Summary and contact sheet


def summarise(plan: Plan, records: dict[int, dict], started: float, ran: int, workers: int,
              scheduler: str) -> dict:  # fmt: skip
    variants = []
    failed = []
    for v in plan.variants:
        rec = records.get(v.index)
        status = rec["status"] if rec is not None and rec.get("seed") == v.seed else "missing"
        variants.append({"index": v.index, "folder": v.folder, "seed": v.seed, "status": status})
        if status == "failed":
            failed.append({"index": v.index, "folder": v.folder, "reason": rec.get("reason")})
    seconds = time.time() - started
    return {
        "name": plan.name, "recipe": str(plan.recipe_path), "recipe_sha256": plan.sha256,
        "batch_seed": plan.batch_seed, "points": plan.points, "replicas": plan.replicas,
        "total": len(plan.variants), "selected": len(plan.selected),
        "done": sum(x["status"] == "done" for x in variants), "failed": failed,
        "missing": [x["index"] for x in variants if x["status"] == "missing"],
        "this_run": {"ran": ran, "seconds": round(seconds, 3), "workers": workers, "scheduler": scheduler,
                     "variants_per_minute": round(60.0 * ran / seconds, 3) if ran and seconds > 0 else None},
        "variants": variants,
    }


def contact_sheet(plan: Plan, path: Path, tile: int = 128, use_font: bool = True) -> Path:
    """Every variant's preview in a grid (:func:`growcli.output.contact_sheet.write_contact_sheet`), labelled
    ``v0017`` and its seed; missing or failed variants are dark tiles."""
    tiles = [Tile(v.index, v.folder, v.seed, plan.root / v.folder, _manifest_status(plan.root / v.folder))
             for v in plan.variants]
    return write_contact_sheet(tiles, path, tile, use_font)


# ------------------------------------------------------------------------------------------------
# The command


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
            from .output import usd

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
    recipes = _Recipes(plan)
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
    with _batch_lock(plan.root):
        records = read_records(records_path)
        summary = summarise(plan, records, started, len(tasks), args.workers, scheduler)
        atomic.atomic_write_json(plan.root / SUMMARY, summary)
        if not args.no_contact_sheet:
            contact_sheet(plan, plan.root / CONTACT_SHEET)
        if args.usd:
            from .output import usd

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
