"""One mid-run solve of shipped recipes, timed with each L-BFGS initial Hessian (docs/engine.md,
"The Newton initial Hessian").

The recipe runs through `growcli run`'s own code path in this process until its ``--call``-th
solve; that solve's objective and start shape are copied and solved with each method in turn
(``--repeats`` times, the median wall time kept), then the run is stopped. Printed per recipe and
method: wall time, iterations, energy evaluations, the stop rule and the final largest force over
the force tolerance, and the wall-time ratio against ``lbfgs``.

    python bench/solver_trials.py [--recipes cabbage_leaf flower ...] [--call 12] [--repeats 3]
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

import growcli.simulate as sim  # noqa: E402
from growcli.cli import main as cli_main  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
METHODS = ("lbfgs", "lbfgs_newton")


class _Done(Exception):
    pass


def trial(recipe: str, call: int, repeats: int, extra: list[str], save: str | None = None) -> list[dict]:
    """Time the ``call``-th solve of ``recipe`` with every method."""
    original = sim.solve
    count = 0
    rows: list[dict] = []

    def intercept(obj, V, options, rng=None, test=True):
        nonlocal count
        count += 1
        if count < call:
            return original(obj, V, options, rng, test)
        if save:
            import pickle

            Path(save).write_bytes(pickle.dumps((obj, V, options, rng, test)))
        for method in METHODS:
            times, rep = [], None
            for _ in range(repeats):
                o = copy.deepcopy(obj)
                r = copy.deepcopy(rng)
                _, rep = original(o, V.copy(), replace(options, method=method, deadline=None), r, test)
                times.append(rep.seconds)
            assert rep is not None
            rows.append({"recipe": recipe, "method": method, "n": len(V), "seconds": float(np.median(times)),
                         "iterations": rep.iterations, "evaluations": rep.evaluations, "stop": rep.stop,
                         "force": rep.max_force / (options.force_tol * obj.force_scale)})
        raise _Done

    sim.solve = intercept
    try:
        with tempfile.TemporaryDirectory() as tmp:  # the CLI reports _Done as an internal error
            code = cli_main(["run", str(ROOT / "recipes" / f"{recipe}.yaml"), "-o", tmp, "--quiet", *extra])
    finally:
        sim.solve = original
    if not rows:
        raise SystemExit(f"{recipe}: the run ended ({code}) before solve {call}")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recipes", nargs="*", default=["cabbage_leaf", "flower", "tablecloth", "rim_leaf"])
    ap.add_argument("--call", type=int, default=10, help="which solve of the run to time (1-based)")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], help="recipe overrides, as growcli run --set")
    ap.add_argument("--save", help="also pickle each timed solve's (objective, shape, options, rng, test) here")
    args = ap.parse_args(argv)
    extra = [a for s in args.set for a in ("--set", s)]
    for name in args.recipes:
        rows = trial(name, args.call, args.repeats, extra, args.save and f"{args.save}/{name}.pkl")
        base = next(r["seconds"] for r in rows if r["method"] == "lbfgs")
        for r in rows:
            print(f"{r['recipe']:>14} n={r['n']:>6} {r['method']:>13}: {r['seconds']:7.2f}s "
                  f"{r['iterations']:>5} it {r['evaluations']:>5} ev stop={r['stop']:<14} "
                  f"force/tol={r['force']:8.3g}  lbfgs/this={base / r['seconds']:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
