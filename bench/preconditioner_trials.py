"""Trials of shape-dependent L-BFGS preconditioners against the shipped one (docs/engine.md,
"Gauss-Newton preconditioners, shape-dependent: tried, lost").

Not part of the engine: each trial replaces ``growcli.mechanics.solver.Preconditioner`` for the
length of one run, so the speedup disc of bench/bench.py and shipped recipes run through their own
code paths. The engine builds its preconditioner from the objective alone; a trial factors at its
first use, from the shape of the solve's first linearisation (recorded by :func:`using`). Printed
per case and trial: wall time, total iterations and energy evaluations per iteration, capped solves,
and ratios against the shipped preconditioner measured in the same process.

    python bench/preconditioner_trials.py [--cases disc rim_leaf ...] [--trials membrane axis ...]

The trials (``axis`` and ``tangent_normal`` on the Laplacian's sparsity, so each factor keeps its
fill; ``block`` on its 3x3-block version):

- ``axis``: one matrix per coordinate axis, the Gauss-Newton Hessian's diagonal blocks at the
  solve's start shape: membrane edge stiffness times the edge direction's squared cosine with the
  axis, plus the hinge angles' Gauss-Newton term ``k ∇θ ∇θᵀ`` on that axis with its one coupling
  off the mesh's edges (wing to wing) moved onto the diagonal, which keeps it positive
  semi-definite. Three factors and three one-column solves.
- ``tangent_normal``: the shipped membrane Laplacian on the residual's tangential part (in world
  coordinates), and the same Gauss-Newton terms for motion along the vertex normals for its normal
  part. Two factors; one three-column and one one-column solve.
- ``block``: the coupled ``(3n, 3n)`` Gauss-Newton matrix with 3x3 vertex blocks. One factor of
  three times the size, one one-column solve.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402

from growcli import cholesky, growth  # noqa: E402
from growcli.mechanics import solver  # noqa: E402
from growcli.mechanics import bending  # noqa: E402
from growcli.mechanics.bending import hinge_angle_gradients  # noqa: E402
from growcli.mechanics.objective import Material, Objective  # noqa: E402
from growcli.mesh import vertex_normals  # noqa: E402
from growcli.primitives import disc  # noqa: E402
from growcli.surface import Surface  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
WING_PAIRS = ((0, 1), (0, 2), (1, 2), (0, 3), (1, 3))  # hinge vertex pairs that are mesh edges


def gauss_newton(obj: Objective, V: np.ndarray, dirs: np.ndarray) -> sp.csr_matrix:
    """``(n, n)`` Gauss-Newton Hessian of membrane stretch and hinge angles for motion of each
    vertex ``v`` along its own unit direction ``dirs[v]``, on the Laplacian's sparsity.

    Parameters
    ----------
    obj : Objective
    V : (n, 3) float64
    dirs : (n, 3) float64
    """
    n = len(V)
    E = obj.topo.E
    d = V[E[:, 1]] - V[E[:, 0]]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    # edge stretch rate for unit motions of its ends along their directions
    cp = -np.einsum("ij,ij->i", d, dirs[E[:, 0]])
    cq = np.einsum("ij,ij->i", d, dirs[E[:, 1]])
    w = solver.edge_stiffness(obj)
    rows = [E[:, 0], E[:, 1], E[:, 0], E[:, 1]]
    cols = [E[:, 0], E[:, 1], E[:, 1], E[:, 0]]
    vals = [w * cp * cp, w * cq * cq, w * cp * cq, w * cp * cq]
    H4 = bending.hinge_table(obj.topo)[0]
    if len(H4) and obj.bending.form == "hinge":
        _, grad = hinge_angle_gradients(V, H4)
        gam = np.einsum("hkj,hkj->hk", grad, dirs[H4])  # (h, 4)
        k = obj.bending.weight
        for u, v in WING_PAIRS:
            c = k * gam[:, u] * gam[:, v]
            rows += [H4[:, u], H4[:, v]]
            cols += [H4[:, v], H4[:, u]]
            vals += [c, c]
        for u in range(4):
            rows.append(H4[:, u])
            cols.append(H4[:, u])
            vals.append(k * gam[:, u] ** 2)
        wing = k * np.abs(gam[:, 2] * gam[:, 3])
        rows += [H4[:, 2], H4[:, 3]]
        cols += [H4[:, 2], H4[:, 3]]
        vals += [wing, wing]
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))


def _factor(obj: Objective, A: sp.spmatrix, scale: float) -> cholesky.Cholesky:
    return cholesky.factor((A + sp.diags(solver.attachment_diagonal(obj, scale))).tocsc())


class _Trial:
    """A preconditioner factored at its first use, from the shape of the solve's first
    linearisation (the engine builds its preconditioner before it, from the objective alone)."""

    def __init__(self, obj: Objective):
        self.obj = obj
        self.built = False

    def __call__(self, R: np.ndarray) -> np.ndarray:
        if not self.built:
            self.build(self.obj, self.obj._trial_start)  # type: ignore[attr-defined]
            self.built = True
        return self.apply(R)

    def build(self, obj: Objective, V: np.ndarray) -> None:
        raise NotImplementedError

    def apply(self, R: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class AxisGaussNewton(_Trial):
    """Per-axis Gauss-Newton blocks (module docstring, ``axis``)."""

    def build(self, obj: Objective, V: np.ndarray) -> None:
        mats = [gauss_newton(obj, V, np.tile(np.eye(3)[a], (len(V), 1))) for a in range(3)]
        scale = float(np.mean([A.diagonal().mean() for A in mats]))
        self.factors = [_factor(obj, A, scale) for A in mats]

    def apply(self, R: np.ndarray) -> np.ndarray:
        return np.stack([f.solve(np.ascontiguousarray(R[:, a])) for a, f in enumerate(self.factors)], axis=1)


class TangentNormal(_Trial):
    """Membrane Laplacian on the tangential part of the residual, Gauss-Newton along the normals
    (module docstring, ``tangent_normal``). The tangential part keeps world coordinates: a
    per-vertex tangent frame turns from vertex to vertex, and the Laplacian then reads that turn as
    stretch (with the frames of ``growth.tangent_frames``, which switch axis across a flat disc,
    the line search took ~10 evaluations per iteration)."""

    def build(self, obj: Objective, V: np.ndarray) -> None:
        K = solver.stiffness_matrix(obj)
        self.tangent = cholesky.factor(K)
        self.N = vertex_normals(V, obj.topo.F)
        self.free = not len(obj.attachments.pinned)
        self.normal = _factor(obj, gauss_newton(obj, V, self.N), float(K.diagonal().mean()))

    def apply(self, R: np.ndarray) -> np.ndarray:
        u = np.einsum("ij,ij->i", R, self.N)
        Rt = R - u[:, None] * self.N
        if self.free:
            # a balanced force's tangential part is not balanced: its net force would meet the
            # Laplacian's translation mode, which only the 1e-9 diagonal holds, and come back
            # amplified ~1e9 (steps 10⁴ times too long). Removed before and after the solve, so
            # the operator stays symmetric.
            Rt -= Rt.mean(axis=0)
        T = self.tangent.solve(Rt)
        if self.free:
            T -= T.mean(axis=0)
        T -= np.einsum("ij,ij->i", T, self.N)[:, None] * self.N
        return T + self.normal.solve(u)[:, None] * self.N


def block_gauss_newton(obj: Objective, V: np.ndarray) -> sp.csr_matrix:
    """``(3n, 3n)`` Gauss-Newton Hessian of the membrane's edge springs and the hinge angles, with
    3x3 vertex blocks on the Laplacian's sparsity (the hinge's wing-to-wing block moved onto the
    two wings' diagonals as ``k |∇_a θ| |∇_b θ| I``, an upper bound that keeps it semi-definite)."""
    n = len(V)
    E = obj.topo.E
    d = V[E[:, 1]] - V[E[:, 0]]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    Bs = solver.edge_stiffness(obj)[:, None, None] * d[:, :, None] * d[:, None, :]  # (k, 3, 3)
    rows, cols, vals = [], [], []
    k3 = np.arange(3)

    def add(I, J, blocks):  # blocks (m, 3, 3) at vertex pairs (I, J)
        rows.append((3 * I[:, None, None] + k3[None, :, None]).repeat(3, axis=2).ravel())
        cols.append((3 * J[:, None, None] + k3[None, None, :]).repeat(3, axis=1).ravel())
        vals.append(blocks.ravel())

    add(E[:, 0], E[:, 0], Bs)
    add(E[:, 1], E[:, 1], Bs)
    add(E[:, 0], E[:, 1], -Bs)
    add(E[:, 1], E[:, 0], -Bs)
    H4 = bending.hinge_table(obj.topo)[0]
    if len(H4) and obj.bending.form == "hinge":
        _, g = hinge_angle_gradients(V, H4)
        k = obj.bending.weight[:, None, None]
        for u, v in WING_PAIRS:
            blk = k * g[:, u, :, None] * g[:, v, None, :]
            add(H4[:, u], H4[:, v], blk)
            add(H4[:, v], H4[:, u], np.transpose(blk, (0, 2, 1)))
        for u in range(4):
            add(H4[:, u], H4[:, u], k * g[:, u, :, None] * g[:, u, None, :])
        wing = k[:, 0, 0] * np.linalg.norm(g[:, 2], axis=1) * np.linalg.norm(g[:, 3], axis=1)
        eye = wing[:, None, None] * np.eye(3)
        add(H4[:, 2], H4[:, 2], eye)
        add(H4[:, 3], H4[:, 3], eye)
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(3 * n, 3 * n))


class BlockGaussNewton(_Trial):
    """The coupled Gauss-Newton matrix of :func:`block_gauss_newton`, one factor, one solve."""

    def build(self, obj: Objective, V: np.ndarray) -> None:
        A = block_gauss_newton(obj, V)
        scale = float(A.diagonal().mean())
        self.factor = cholesky.factor((A + sp.diags(np.repeat(solver.attachment_diagonal(obj, scale), 3))).tocsc())

    def apply(self, R: np.ndarray) -> np.ndarray:
        return self.factor.solve(np.ascontiguousarray(R).ravel()).reshape(R.shape)


TRIALS: dict[str, Callable[[Objective], Any]] = {
    "membrane": solver.Preconditioner, "axis": AxisGaussNewton, "tangent_normal": TangentNormal,
    "block": BlockGaussNewton}


@contextlib.contextmanager
def using(trial: str):
    """Solve with ``trial``'s preconditioner; yields the list that collects every solve's report."""
    import growcli.simulate as simulate

    reports: list[dict] = []

    def recorded(*args, **kwargs):
        V, rep = saved_solve(*args, **kwargs)
        reports.append(rep.as_dict())
        return V, rep

    def linearise(self, V):  # the shape the solve starts from, for the trial's factor
        if not hasattr(self, "_trial_start"):
            self._trial_start = V.copy()
        saved_linearise(self, V)

    saved, saved_solve, saved_linearise = solver.Preconditioner, simulate.solve, Objective.linearise
    solver.Preconditioner = TRIALS[trial]  # type: ignore[misc, assignment]
    simulate.solve = recorded
    Objective.linearise = linearise  # type: ignore[method-assign]
    try:
        yield reports
    finally:
        solver.Preconditioner, simulate.solve = saved, saved_solve  # type: ignore[misc]
        Objective.linearise = saved_linearise  # type: ignore[method-assign]


def run_disc(reports: list[dict]) -> dict:
    """bench/bench.py's speedup disc: L-BFGS only, 10 steps, the same tolerances."""
    edge = 0.026
    surf = Surface.from_mesh(*disc(1.0, edge))
    w = np.exp(-np.sum(surf.V[:, :2] ** 2, axis=1) / 0.1)
    opts = solver.SolverOptions(tol=1e-9, force_tol=1e-6, max_iterations=100000)
    mat = Material(thickness=0.01)
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    for _ in range(10):
        N = vertex_normals(surf.V, surf.F)
        logM = growth.log_tensor(1.3, 1.3, 0.0, growth.tangent_frames(N), N, weight=w)
        rest, H = growth.grow(surf.V, surf.F, surf.topo.E, surf.rest_len, surf.rest_H, logM, 0.1)
        V0 = growth.perturb(surf.V, N, 1e-6 * edge, rng)
        V, rep = solver.solve(Objective(surf.topo, rest, H, mat), V0, opts)
        reports.append(rep.as_dict())  # solver.solve directly: the recorder wraps only the engine's step
        surf = Surface(V=V, F=surf.F, rest_len=rest, rest_H=H, fields=surf.fields)
    return {"wall": time.perf_counter() - t0, "status": f"final energy {reports[-1]['energy']:.6e}"}


def run_recipe(name: str, reports: list[dict]) -> dict:
    """A shipped recipe through `growcli run` in this process."""
    from growcli.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            code = main(["run", str(ROOT / "recipes" / f"{name}.yaml"), "-o", tmp, "--quiet"])
        wall = time.perf_counter() - t0
        man = json.loads((Path(tmp) / name / "manifest.json").read_text())
    return {"wall": wall, "code": code, "status": man["status"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["disc", "rim_leaf", "cabbage_leaf", "sphere_spot_isotropic"])
    ap.add_argument("--trials", nargs="+", default=list(TRIALS), choices=list(TRIALS))
    args = ap.parse_args(argv)
    for case in args.cases:
        base = None
        for trial in args.trials:
            with using(trial) as reports:
                out = run_disc(reports) if case == "disc" else run_recipe(case, reports)
            its = sum(r["iterations"] for r in reports)
            evals = sum(r["evaluations"] for r in reports)
            capped = sum(r["stop"] == "max_iterations" for r in reports)
            base = base or (out["wall"], its)
            print(f"{case:22s} {trial:15s} wall {out['wall']:6.1f}s ({out['wall'] / base[0]:.2f}x)  "
                  f"iterations {its:6d} ({its / base[1]:.2f}x)  evaluations/iteration {evals / max(its, 1):.2f}  "
                  f"capped {capped}  {out.get('status', '')}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
