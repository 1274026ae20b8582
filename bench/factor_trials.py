"""The two sparse factors of growcli/cholesky.py on the solver's real matrices, in CPU seconds
(docs/engine.md, "The Newton initial Hessian").

Per size, `make bench`'s `bending_step` disc (bench/bench.py) is grown by its first step and solved
for ``--iterations`` iterations, grown by its second, and `lbfgs_newton`'s preconditioner is
refreshed there: the matrix ``H + σ (M ⊗ I₃)`` of the rung that factored is timed with cholespy
(simplicial) and MKL PARDISO (supernodal: analysis + factor, then a refactor that reuses the
analysis), and so is the ``(n, n)`` stiffness Laplacian ``M`` (three-column solves, as the default
preconditioner makes them). Two PARDISO factors' solutions are compared bit for bit.

    python bench/factor_trials.py [--sizes 5000 20000 50000] [--iterations 400]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from growcli import cholesky, growth  # noqa: E402
from growcli.mechanics.objective import Material, Objective  # noqa: E402
from growcli.mechanics.solver import NewtonPreconditioner, SolverOptions, solve  # noqa: E402
from growcli.mesh import vertex_normals  # noqa: E402
from growcli.primitives import disc  # noqa: E402
from growcli.surface import Surface  # noqa: E402

EDGES = {1500: 0.05, 5000: 0.027, 20000: 0.0135, 50000: 0.0085}  # bench.py's BENDING_SIZES edges


def cpu(fn, repeats=1):
    """``fn()``'s result and its mean CPU seconds over ``repeats`` calls."""
    t = time.process_time()
    out = None
    for _ in range(repeats):
        out = fn()
    return out, (time.process_time() - t) / repeats


def newton_matrix(edge: float, iterations: int):
    """The bending_step disc's second-step objective, its start shape and the Newton matrix that factored."""
    surf = Surface.from_mesh(*disc(1.0, edge))
    w = np.exp(-(1.0 - np.hypot(surf.V[:, 0], surf.V[:, 1])) / 0.15)
    rng = np.random.default_rng(0)
    state, rest, H = surf.V, surf.rest_len, surf.rest_H
    for k in range(2):
        N = vertex_normals(state, surf.F)
        logM = growth.log_tensor(1.25, 1.25, 0.0, growth.tangent_frames(N), N, weight=w)
        rest, H = growth.grow(state, surf.F, surf.topo.E, rest, H, logM, 1.0)
        V0 = growth.perturb(state, N, 1e-3 * edge, rng)
        obj = Objective(surf.topo, rest, H, Material(thickness=0.003))
        if k == 0:
            state, _ = solve(obj, V0, SolverOptions(max_iterations=iterations))
    factored = []
    real = cholesky.Supernodal.refactor

    def keep(self, A):
        ok = real(self, A)
        if ok:
            factored.append(A)
        return ok

    cholesky.Supernodal.refactor = keep
    try:
        pre = NewtonPreconditioner(obj)
        pre.refresh(V0)
    finally:
        cholesky.Supernodal.refactor = real
    if not factored:
        raise SystemExit("no rung of the blend ladder factored")
    return pre, factored[-1].tocsr()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", nargs="*", type=int, choices=sorted(EDGES), default=[5000, 20000, 50000])
    ap.add_argument("--iterations", type=int, default=400, help="iterations of the first step's solve")
    args = ap.parse_args(argv)
    for size in args.sizes:
        pre, A = newton_matrix(EDGES[size], args.iterations)
        b = np.random.default_rng(0).normal(size=A.shape[0])
        f, c_factor = cpu(lambda: cholesky.factor(A))
        _, c_solve = cpu(lambda: f.solve(b), 10)
        del f
        s = cholesky.Supernodal()
        _, p_first = cpu(lambda: s.refactor(A))
        _, p_again = cpu(lambda: s.refactor(A), 2)
        x, p_solve = cpu(lambda: s.solve(b), 10)
        other = cholesky.Supernodal()
        other.refactor(A)
        same = np.array_equal(other.solve(b), x)
        print(f"newton {size}: {A.shape[0] // 3} vertices, {A.shape[0]} unknowns, {A.nnz} non-zeros, σ {pre.blend:g} | "
              f"cholespy factor {c_factor:.2f}s solve {c_solve * 1e3:.1f}ms | PARDISO analysis+factor {p_first:.2f}s "
              f"refactor {p_again:.2f}s solve {p_solve * 1e3:.1f}ms, two factors bit-identical: {same}", flush=True)
        M = pre.matrix
        B = np.random.default_rng(1).normal(size=(M.shape[0], 3))
        f, c_factor = cpu(lambda: cholesky.factor(M))
        _, c_solve = cpu(lambda: f.solve(B), 20)
        s = cholesky.Supernodal()
        _, p_first = cpu(lambda: s.refactor(M))
        _, p_solve = cpu(lambda: s.solve(B), 20)
        print(f"laplacian {size}: {M.shape[0]} unknowns | cholespy factor {c_factor * 1e3:.0f}ms 3-column solve "
              f"{c_solve * 1e3:.2f}ms | PARDISO factor {p_first * 1e3:.0f}ms solve {p_solve * 1e3:.2f}ms", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
