"""One variant grown in a worker process, and the executors that run a batch's tasks: a local pool
of spawned processes or Dask (growcli/batch/__init__.py). Each executor calls ``report(result,
attempts)`` once per task."""

from __future__ import annotations

import os
import sys
import time
import uuid
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .. import recipe as rc
from ..exitcodes import Exit, SetupError, system_fault
from ..options import RunOptions
from ..output import runfolder
from ..output import state as io
from .plan import BatchUsageError
from .records import compatible, file_records, manifest_status

MAX_ATTEMPTS = 2  # a variant whose worker died is retried once
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1", "OPENIMAGEIO_THREADS": "1"}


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
    from .. import run as runmod

    recipe = task.recipe
    folder = Path(task.folder)
    resume = False
    m = manifest_status(folder)
    if m is not None and m.get("status") in ("running", "interrupted") and (folder / runfolder.CHECKPOINT).is_file() and compatible(m, recipe):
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
    m = manifest_status(folder) or {}
    status = "done" if code == Exit.OK and m.get("status") in io.FINISHED else "failed"
    if status == "failed" and reason is None:
        reason = m.get("reason") or f"growcli run exited with {code}"
    return Result(task.index, status, reason, resume, round(time.perf_counter() - t0, 3),
                  file_records(folder) if status == "done" else {})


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
    from ..signals import Signals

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
