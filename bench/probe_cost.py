"""The stability test's share of the solve time where it finds nothing, per solve of a recipe.

Runs ``growcli run RECIPE`` (with any ``--set`` overrides) into a temporary folder, records every
growth step's report, and prints the median and quartiles of ``probe_seconds / seconds`` over the
steps without an escape, the number of steps the test ran on, and the run's wall time::

    .venv/bin/python bench/probe_cost.py recipes/demo.yaml [--set key=value ...]
"""

from __future__ import annotations

import contextlib
import io
import sys
import tempfile
import time

import numpy as np

from growcli import simulate
from growcli.cli import main


def run(recipe: str, sets: list[str]) -> None:
    reports = []
    step = simulate.step

    def recorded(*args, **kwargs):
        out = step(*args, **kwargs)
        reports.append(out[1])
        return out

    simulate.step = recorded
    args = ["run", recipe, "--quiet", "--set", "output.preview=false"]
    for s in sets:
        args += ["--set", s]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            code = main([*args, "-o", tmp])
        wall = time.perf_counter() - t0
    simulate.step = step
    quiet = [r.solve for r in reports if r.solve.escapes == 0 and r.solve.seconds > 0]
    share = np.array([r.probe_seconds / r.seconds for r in quiet])
    tested = sum(r.probe_seconds > 0 for r in quiet)
    total = sum(r.probe_seconds for r in quiet) / max(sum(r.seconds for r in quiet), 1e-300)
    q = np.percentile(share, [25, 50, 75]) if len(share) else [np.nan] * 3
    print(f"{recipe}: exit {code}, {len(reports)} steps, {len(quiet)} without an escape, tested on {tested}; "
          f"probe/solve median {q[1]:.3f} (quartiles {q[0]:.3f}-{q[2]:.3f}), summed {total:.3f}; wall {wall:.1f} s")


if __name__ == "__main__":
    argv = sys.argv[1:]
    if not argv:
        sys.exit(__doc__)
    sets = [argv[i + 1] for i, a in enumerate(argv) if a == "--set"]
    run(argv[0], sets)
