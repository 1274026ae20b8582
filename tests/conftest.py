import os
from pathlib import Path

import pytest

# One BLAS thread, like `make test`, so timings and results match CI when pytest is run directly.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".numba_cache"))

# The files that grow whole recipes through the CLI or the run loop: most of the suite's time.
# `make test-fast` leaves them out, and the tests marked `slow`: the other files' whole runs of a
# shipped recipe, the fuzzers and the property tests over many runs (each says its cost where it is
# marked). `make test` runs everything. A test bounds work, never wall time (CPU seconds,
# iterations, evaluations); timings are `make bench`'s.
END_TO_END = {"test_gallery.py", "test_plants.py", "test_batch.py", "test_pipeline.py", "test_run.py",
              "test_hostile.py"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if Path(str(item.fspath)).name in END_TO_END:
            item.add_marker(pytest.mark.e2e)
    for item, group in shared_fixture_groups(items).items():
        item.add_marker(pytest.mark.xdist_group(group))
    if hasattr(config, "workerinput"):
        # An xdist worker: the end-to-end and slow tests first (xdist hands out the groups, largest
        # first, then the other tests in this order), so the last tests left are short ones and
        # neither worker idles while the other finishes a long one. Serially the order stays the
        # files', which keeps each module fixture's tests together.
        items.sort(key=lambda item: item.get_closest_marker("e2e") is None and item.get_closest_marker("slow") is None)


# A shipped recipe grown through the CLI at a test size, once per worker for every file that checks
# it: the key is the recipe and its ``--set`` overrides, so the files that ask for the same run share
# it (the tree's took ~130 s a run), and, this being one session fixture, run on one worker.
SHIPPED_FLAGS = ("output.preview=false", "output.formats=[ply]", "output.attributes=[]")


@pytest.fixture(scope="session")
def shipped(tmp_path_factory):
    """``shipped(name, *sets) -> Path``: the run folder of ``recipes/<name>.yaml`` grown with
    :data:`SHIPPED_FLAGS` then ``sets`` (a later ``--set`` wins), on the recipe's default pivot."""
    from growcli.cli import main

    recipes = Path(__file__).resolve().parent.parent / "recipes"
    runs: dict[tuple[str, ...], Path] = {}

    def run(name: str, *sets: str) -> Path:
        key = (name, *sets)
        if key not in runs:
            out = tmp_path_factory.mktemp(name)
            args = ["run", str(recipes / f"{name}.yaml"), "-o", str(out), "--quiet"]
            for s in (*SHIPPED_FLAGS, *sets):
                args += ["--set", s]
            assert main(args) == 0
            runs[key] = out / name
        return runs[key]

    return run


# `make test` runs on both cores (pytest-xdist, `-n 2 --dist loadgroup`). A module- or session-scoped
# fixture of a test file (a gallery recipe grown once for the checks on it) would be computed on each
# worker that runs one of its tests, so the tests that share one, directly or through another such
# fixture, form one xdist group and run on one worker; every other test is scheduled on its own.
def shared_fixture_groups(items) -> dict:
    """``{item: group name}`` for the items that use a module- or session-scoped fixture defined in
    the tests (not pytest's own, such as ``tmp_path_factory``); items linked through any shared
    fixture get one name, the first such fixture's ``file::name`` in sorted order."""
    parent: dict[str, str] = {}

    def find(a: str) -> str:
        while parent.setdefault(a, a) != a:
            a = parent[a]
        return a

    uses = {}
    for item in items:
        info = getattr(item, "_fixtureinfo", None)  # pytest's per-item fixture closure
        shared = sorted(
            f"{Path(d.func.__code__.co_filename).name}::{name}"
            for name, defs in (info.name2fixturedefs.items() if info else ())
            for d in defs[-1:]
            if d.scope in ("module", "session", "package")
            and Path(d.func.__code__.co_filename).resolve().parent == Path(__file__).resolve().parent)
        if shared:
            uses[item] = shared
            for other in shared[1:]:
                parent[find(other)] = find(shared[0])
    roots: dict[str, str] = {}
    for shared in uses.values():
        for f in shared:
            r = find(f)
            roots[r] = min(roots.get(r, f), f)
    return {item: roots[find(shared[0])] for item, shared in uses.items()}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """In CI (``CI`` set, as `.ci/run` is run) a skip is a failure naming its reason: every test
    that can skip says why (a missing tool), and CI, which has them all, runs every check."""
    outcome = yield
    rep = outcome.get_result()
    if call.when == "teardown" and _CPU_START in item.stash:
        rep.user_properties.append(("cpu_seconds", _cpu_seconds() - item.stash[_CPU_START]))
    if os.environ.get("CI") and rep.skipped and not hasattr(rep, "wasxfail"):
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        rep.outcome = "failed"
        rep.longrepr = f"skipped in CI ({reason}): CI must run every test"


# `--cpu-durations=N`: the N tests that took the most CPU seconds (the process's and its waited-for
# children's), and the total. The machines are shared: CPU seconds compare across loads, wall
# seconds (`--durations`) do not. Each test's figure rides on its teardown report, so under
# pytest-xdist (`-n 2`) the controller lists the workers' tests, and each worker sends its session
# total when it ends.
def pytest_addoption(parser):
    parser.addoption("--cpu-durations", type=int, default=None, metavar="N",
                     help="show the N tests with the most CPU seconds (0: all) and the total")


def _cpu_seconds() -> float:
    import resource

    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


_CPU: dict[str, float] = {}
_WORKER_CPU: dict[str, float] = {}  # xdist worker id -> its whole session's CPU seconds
_CPU_START = pytest.StashKey[float]()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    if item.config.getoption("--cpu-durations") is not None:
        item.stash[_CPU_START] = _cpu_seconds()
    yield


def pytest_runtest_logreport(report):
    for key, value in report.user_properties:
        if key == "cpu_seconds" and report.when == "teardown":
            _CPU[report.nodeid] = value


def pytest_sessionfinish(session):
    if session.config.getoption("--cpu-durations") is not None and hasattr(session.config, "workeroutput"):
        session.config.workeroutput["cpu_seconds"] = _cpu_seconds()


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    if "cpu_seconds" in getattr(node, "workeroutput", {}):
        _WORKER_CPU[node.gateway.id] = node.workeroutput["cpu_seconds"]


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    n = config.getoption("--cpu-durations")
    if n is None or not _CPU:
        return
    terminalreporter.section("CPU seconds (self + children)")
    top = sorted(_CPU.items(), key=lambda kv: -kv[1])
    for nodeid, sec in top[: n or None]:
        terminalreporter.write_line(f"{sec:8.2f}  {nodeid}")
    # the controller's own (collection, scheduling) plus each worker's session; a worker's figure
    # counts the processes it waited for, and the controller's its own only (its workers are not
    # children it waits for in getrusage's sense until they end, so they would count twice or not)
    if _WORKER_CPU:
        import resource

        own = resource.getrusage(resource.RUSAGE_SELF)
        session = own.ru_utime + own.ru_stime + sum(_WORKER_CPU.values())
        where = f" ({len(_WORKER_CPU)} workers and the controller)"
    else:
        session, where = _cpu_seconds(), ""
    terminalreporter.write_line(f"{sum(_CPU.values()):8.2f}  total over {len(_CPU)} tests, "
                                f"{session:.2f} for the whole session{where}")
