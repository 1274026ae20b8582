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


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """In CI (``CI`` set, as `.ci/run` is run) a skip is a failure naming its reason: every test
    that can skip says why (a missing tool), and CI, which has them all, runs every check."""
    outcome = yield
    rep = outcome.get_result()
    if os.environ.get("CI") and rep.skipped and not hasattr(rep, "wasxfail"):
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        rep.outcome = "failed"
        rep.longrepr = f"skipped in CI ({reason}): CI must run every test"


# `--cpu-durations=N`: the N tests that took the most CPU seconds (the process's and its waited-for
# children's), and the total. The machines are shared: CPU seconds compare across loads, wall
# seconds (`--durations`) do not.
def pytest_addoption(parser):
    parser.addoption("--cpu-durations", type=int, default=None, metavar="N",
                     help="show the N tests with the most CPU seconds (0: all) and the total")


def _cpu_seconds() -> float:
    import resource

    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


_CPU: dict[str, float] = {}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    if item.config.getoption("--cpu-durations") is None:
        yield
        return
    t0 = _cpu_seconds()
    yield
    _CPU[item.nodeid] = _cpu_seconds() - t0


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    n = config.getoption("--cpu-durations")
    if n is None or not _CPU:
        return
    terminalreporter.section("CPU seconds (self + children)")
    top = sorted(_CPU.items(), key=lambda kv: -kv[1])
    for nodeid, sec in top[: n or None]:
        terminalreporter.write_line(f"{sec:8.2f}  {nodeid}")
    terminalreporter.write_line(f"{sum(_CPU.values()):8.2f}  total over {len(_CPU)} tests, "
                                f"{_cpu_seconds():.2f} for the whole session")
