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
