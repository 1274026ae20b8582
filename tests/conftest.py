import os
from pathlib import Path

import pytest

# One BLAS thread, like `make test`, so timings and results match CI when pytest is run directly.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".numba_cache"))

# The files that grow whole recipes through the CLI or the run loop: most of the suite's time.
# `make test-fast` leaves them (and tests marked `slow`) out; `make test` runs everything.
END_TO_END = {"test_gallery.py", "test_plants.py", "test_batch.py", "test_pipeline.py", "test_run.py",
              "test_hostile.py"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if Path(str(item.fspath)).name in END_TO_END:
            item.add_marker(pytest.mark.e2e)
