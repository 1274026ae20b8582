"""growcli benchmarks: `make bench`.

Every figure is printed with a ratio against a baseline measured in the same run (these machines
are shared and noisy), and quoted as a median. Results also go to outputs/bench/bench.json as a list
of {"name", "value", "unit", "target", "met"} records.

    python bench/bench.py [--quick] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

from growcli.streams import Streams  # noqa: E402
from growcli import growth  # noqa: E402
from growcli.mechanics import bending, membrane  # noqa: E402
from growcli.mechanics.objective import Material, Objective  # noqa: E402
from growcli.mechanics.solver import SolverOptions, solve  # noqa: E402
from growcli.mesh import vertex_normals  # noqa: E402
from growcli.primitives import disc, icosphere, rectangle  # noqa: E402
from growcli.simulate import EngineConfig, RemeshOptions, step  # noqa: E402
from growcli.surface import Surface  # noqa: E402

OUT = Path(__file__).resolve().parent.parent / "outputs" / "bench" / "bench.json"


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def bench_throughput(quick: bool) -> list[dict]:
    """Membrane + hinge bending energy and gradient, numba kernels vs plain vectorised numpy."""
    V, F = rectangle(1.0, 1.0, 0.0044 if not quick else 0.01)
    surf = Surface.from_mesh(V, F)
    rng = np.random.default_rng(0)
    X = V + 1e-3 * rng.standard_normal(V.shape)
    mp = membrane.prepare(F, surf.topo.FE, surf.rest_len * 1.01, 1.0, 0.3, 0.01)
    bp = bending.prepare(surf.topo, surf.rest_len, surf.rest_H, 1.0, 0.3, 0.01)
    G = np.zeros_like(X)

    def kernels():
        G[:] = 0.0
        membrane.energy(X, mp, G)
        bending.energy(X, bp, G)

    def plain():
        membrane.energy_numpy(X, mp)
        bending.hinge_energy_numpy(X, bp)

    kernels()  # compile / load the cache
    E1 = membrane.energy(X, mp)[0] + bending.energy(X, bp)[0]
    E2 = membrane.energy_numpy(X, mp)[0] + bending.hinge_energy_numpy(X, bp)[0]
    assert abs(E1 - E2) <= 1e-9 * abs(E2), "kernels and numpy disagree"
    t_k = median_time(kernels, 31)
    t_n = median_time(plain, 7)
    m = len(F)
    rate = m / t_k / 1e6
    ratio = t_n / t_k
    print(f"throughput: {m} triangles, kernels {t_k * 1e3:.2f} ms ({rate:.1f} M tri/s), "
          f"numpy {t_n * 1e3:.1f} ms ({m / t_n / 1e6:.2f} M tri/s): {ratio:.1f}x numpy")
    return [
        {"name": "throughput", "value": rate, "unit": "M triangles/s", "target": ">= 15", "met": rate >= 15},
        {"name": "throughput_vs_numpy", "value": ratio, "unit": "x", "target": ">= 5", "met": ratio >= 5},
    ]


def bench_speedup_vs_ncg(quick: bool) -> list[dict]:
    """Centre of a flat ~10k-triangle disc grows 30% over 10 steps; each step is solved from the same
    state by both methods to the same tolerance. The trajectory follows the default solver."""
    edge = 0.026 if not quick else 0.05
    surf = Surface.from_mesh(*disc(1.0, edge))
    steps = 10 if not quick else 3
    w = np.exp(-np.sum(surf.V[:, :2] ** 2, axis=1) / 0.1)
    rate = 1.3 ** (1.0 / 1.0)
    opts = {m: SolverOptions(method=m, tol=1e-9, force_tol=1e-6, max_iterations=100000) for m in ("lbfgs", "ncg")}
    mat = Material(thickness=0.01)
    rng = np.random.default_rng(0)
    t = {"lbfgs": 0.0, "ncg": 0.0}
    worse = 0
    ncg_capped = 0
    for i in range(steps):
        N = vertex_normals(surf.V, surf.F)
        logM = growth.log_tensor(rate, rate, 0.0, growth.tangent_frames(N), N, weight=w)
        rest, H = growth.grow(surf.V, surf.F, surf.topo.E, surf.rest_len, surf.rest_H, logM, 1.0 / steps)
        V0 = growth.perturb(surf.V, N, 1e-6 * edge, rng)
        obj = Objective(surf.topo, rest, H, mat)
        res = {}
        for m in ("lbfgs", "ncg"):
            t0 = time.perf_counter()
            res[m] = solve(obj, V0.copy(), opts[m])
            t[m] += time.perf_counter() - t0
        (Vl, rl), (_, rn) = res["lbfgs"], res["ncg"]
        worse += rl.energy > rn.energy + 1e-9 * abs(rn.energy) + obj.energy_floor
        ncg_capped += rn.stop == "max_iterations"
        print(f"  step {i + 1}: lbfgs {rl.iterations} it {rl.seconds:.2f}s E={rl.energy:.6e} ({rl.stop}) | "
              f"ncg {rn.iterations} it {rn.seconds:.2f}s E={rn.energy:.6e} ({rn.stop})")
        surf = Surface(V=Vl, F=surf.F, rest_len=rest, rest_H=H, fields=surf.fields)
    ratio = t["ncg"] / t["lbfgs"]
    print(f"speedup_vs_ncg: {len(surf.F)} triangles, {steps} steps: lbfgs {t['lbfgs']:.2f}s, ncg {t['ncg']:.2f}s "
          f"-> {ratio:.1f}x; steps where lbfgs ended higher: {worse}; ncg capped: {ncg_capped}")
    return [{"name": "speedup_vs_ncg", "value": ratio, "unit": "x", "target": ">= 10 with energy <= ncg",
             "met": bool(ratio >= 10 and worse == 0)}]


def bench_icosphere(quick: bool) -> list[dict]:
    """~20k-triangle icosphere, a growth patch at the top, follower pressure and remeshing, 50 steps.

    Also the share of the stepping wall time spent inside energy + gradient evaluations."""
    edge = 0.037 if not quick else 0.12
    surf = Surface.from_mesh(*icosphere(1.0, edge))
    steps = 50 if not quick else 5
    cfg = EngineConfig(material=Material(thickness=0.01, pressure=0.002), remesh=RemeshOptions(target=edge),
                       solver=SolverOptions(max_iterations=500, substeps=2))
    rng = Streams(0)
    apex = np.array([0.0, 0.0, 1.0])
    # baseline: the same machine's speed at the numpy membrane, to compare runs across machines
    base = bench_unit()
    t0 = time.perf_counter()
    iters = 0
    t_energy = 0.0
    for i in range(steps):
        N = vertex_normals(surf.V, surf.F)
        d = np.linalg.norm(surf.V / np.linalg.norm(surf.V, axis=1, keepdims=True) - apex, axis=1)
        w = np.exp(-(d / 0.35) ** 2)
        logM = growth.log_tensor(1.6, 1.6, 0.0, growth.tangent_frames(N), N, weight=w)
        surf, rep = step(surf, logM, 0.1, cfg, rng, i)
        iters += rep.solve.iterations
        t_energy += rep.solve.energy_seconds
        if not np.isfinite(surf.V).all():
            raise SystemExit("icosphere benchmark diverged")
    wall = time.perf_counter() - t0
    share = t_energy / wall
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"icosphere_50_steps: {steps} steps, {len(surf.F)} final triangles, {iters} solver iterations, "
          f"{wall:.1f}s ({wall / base:.0f} numpy-membrane units), peak RSS {peak_mb:.0f} MB; "
          f"energy + gradient {t_energy:.1f}s = {share:.2f} of the stepping time")
    return [
        {"name": "icosphere_50_steps", "value": wall, "unit": "s", "target": "< 30", "met": wall < 30},
        {"name": "icosphere_50_steps_peak_rss", "value": peak_mb, "unit": "MB", "target": "reported", "met": True},
        {"name": "energy_share_icosphere", "value": share, "unit": "fraction", "target": ">= 0.5",
         "met": share >= 0.5},
    ]


#: (vertices wanted, disc edge, repeats) of the bending-dominated step benchmark
BENDING_SIZES = ((5000, 0.027, 3), (20000, 0.0135, 3), (50000, 0.0085, 1))
SIZES: list[int] = []  # --bending-sizes: a subset of BENDING_SIZES (all when empty)


def bench_bending_step(quick: bool) -> list[dict]:
    """One bending-dominated step, solved by ``lbfgs_newton`` and by ``lbfgs`` from the same state in
    the same run, at about 5k, 20k and 50k vertices (``--quick``: about 1.5k).

    A thin disc (t = 0.003, shell bending) grows at its rim (weight ``exp(−(1 − r)/0.15)``, 1.25x
    over the step) after a first such step solved with the default solver: the timed solve starts
    from a buckled rim that must ruffle further, the regime of cabbage_leaf and rim_leaf. Printed
    per size: the median wall time of each method, their ratio, iterations, stop rules and the final
    largest force over the force tolerance."""
    sizes = ((1500, 0.05, 3),) if quick else tuple(x for x in BENDING_SIZES if not SIZES or x[0] in SIZES)
    mat = Material(thickness=0.003)
    records = []
    for want, edge, repeats in sizes:
        surf = Surface.from_mesh(*disc(1.0, edge))
        r = np.hypot(surf.V[:, 0], surf.V[:, 1])
        w = np.exp(-(1.0 - r) / 0.15)
        rng = np.random.default_rng(0)
        state = surf.V
        rest, H = surf.rest_len, surf.rest_H
        for k in range(2):
            N = vertex_normals(state, surf.F)
            logM = growth.log_tensor(1.25, 1.25, 0.0, growth.tangent_frames(N), N, weight=w)
            rest, H = growth.grow(state, surf.F, surf.topo.E, rest, H, logM, 1.0)
            V0 = growth.perturb(state, N, 1e-3 * edge, rng)
            obj = Objective(surf.topo, rest, H, mat)
            if k == 0:
                state, _ = solve(obj, V0, SolverOptions(max_iterations=3000))
        out = {}
        for method in ("lbfgs", "lbfgs_newton"):
            times = []
            for _ in range(repeats):
                _, rep = solve(obj, V0.copy(), SolverOptions(method=method))
                times.append(rep.seconds)
            out[method] = (float(np.median(times)), rep)
        (tl, rl), (tn, rn) = out["lbfgs"], out["lbfgs_newton"]
        tol = SolverOptions().force_tol * obj.force_scale
        ratio = tl / tn
        print(f"bending_step_{want}: {len(surf.V)} vertices, median of {repeats}: lbfgs {tl:.1f}s "
              f"({rl.iterations} it, {rl.stop}, force/tol {rl.max_force / tol:.3g}) | lbfgs_newton {tn:.1f}s "
              f"({rn.iterations} it, {rn.stop}, force/tol {rn.max_force / tol:.3g}) -> lbfgs/newton {ratio:.2f}x", flush=True)
        records.append({"name": f"bending_step_{want}", "value": ratio, "unit": f"x lbfgs/lbfgs_newton ({len(surf.V)} vertices)",
                        "target": "reported", "met": True})
    return records


GALLERY_RECIPE = "rim_leaf"


def bench_energy_share_recipe(quick: bool) -> list[dict]:
    """A shipped gallery recipe through `growcli run`'s own code path (in this process): the share of
    its stepping time (growth field + engine step + events) spent in energy + gradient evaluations.
    Writing frames and outputs is not stepping and is left out."""
    import tempfile

    import growcli.run as run_mod
    from growcli.cli import main as cli_main
    from growcli.tools.toolset import ToolSet

    acc = {"stepping": 0.0, "energy": 0.0, "steps": 0}

    def timed(fn, energy=False):
        def wrapper(*a, **k):
            t = time.perf_counter()
            out = fn(*a, **k)
            acc["stepping"] += time.perf_counter() - t
            if energy:
                acc["energy"] += out[1].solve.energy_seconds
                acc["steps"] += 1
            return out
        return wrapper

    saved = (run_mod.step, ToolSet.log_metric, ToolSet.stiffness, ToolSet.apply_events)
    run_mod.step = timed(run_mod.step, energy=True)
    ToolSet.log_metric = timed(ToolSet.log_metric)
    ToolSet.stiffness = timed(ToolSet.stiffness)
    ToolSet.apply_events = timed(ToolSet.apply_events)
    recipe = Path(__file__).resolve().parent.parent / "recipes" / f"{GALLERY_RECIPE}.yaml"
    extra = ["--set", "time.duration=0.5"] if quick else []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            code = cli_main(["run", str(recipe), "-o", tmp, "--quiet", *extra])
    finally:
        run_mod.step, ToolSet.log_metric, ToolSet.stiffness, ToolSet.apply_events = saved
    if code != 0:
        raise SystemExit(f"growcli run {recipe.name} failed ({code})")
    share = acc["energy"] / acc["stepping"]
    print(f"energy_share_recipe: {GALLERY_RECIPE}, {acc['steps']} steps, stepping {acc['stepping']:.1f}s, "
          f"energy + gradient {acc['energy']:.1f}s = {share:.2f}")
    return [{"name": "energy_share_recipe", "value": share, "unit": f"fraction ({GALLERY_RECIPE})",
             "target": ">= 0.5", "met": share >= 0.5}]


def bench_large_disc(quick: bool) -> list[dict]:
    """A ~100k-triangle flat disc whose centre grows 30% in 10 steps, default solver tolerances.

    Runs in a fresh process so its peak RSS is its own."""
    import subprocess

    cmd = [sys.executable, __file__, "--large-disc-child"] + (["--quick"] if quick else [])
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    print(out.stdout, end="")
    rec = json.loads(out.stdout.strip().splitlines()[-1])
    wall, peak_mb = rec["wall"], rec["peak_mb"]
    return [
        {"name": "large_disc", "value": wall, "unit": f"s ({rec['triangles']} triangles)", "target": "<= 120",
         "met": wall <= 120},
        {"name": "large_disc_peak_rss", "value": peak_mb, "unit": "MB", "target": "< 2048", "met": peak_mb < 2048},
    ]


def large_disc_child(quick: bool) -> None:
    edge = 0.0085 if not quick else 0.03
    surf = Surface.from_mesh(*disc(1.0, edge))
    steps = 10
    w = np.exp(-np.sum(surf.V[:, :2] ** 2, axis=1) / 0.1)
    cfg = EngineConfig(material=Material(thickness=0.01))
    rng = Streams(0)
    t0 = time.perf_counter()
    its = []
    for i in range(steps):
        N = vertex_normals(surf.V, surf.F)
        logM = growth.log_tensor(1.3, 1.3, 0.0, growth.tangent_frames(N), N, weight=w)
        surf, rep = step(surf, logM, 1.0 / steps, cfg, rng, i)
        its.append(f"{rep.solve.iterations}{rep.solve.stop[0]}")
        if not np.isfinite(surf.V).all():
            raise SystemExit("large disc benchmark diverged")
    wall = time.perf_counter() - t0
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"large_disc: {len(surf.F)} triangles, {steps} steps, iterations (stop) {' '.join(its)}, "
          f"{wall:.1f}s, peak RSS {peak_mb:.0f} MB, rise {np.ptp(surf.V[:, 2]):.3f}")
    print(json.dumps({"wall": wall, "peak_mb": peak_mb, "triangles": len(surf.F)}))


def bench_sphere_20k(quick: bool) -> list[dict]:
    """A 20k-face icosphere: the heat method's build and one source, and one 512-pixel preview (the
    timings tests/test_geodesic.py and tests/test_preview.py asserted until issue 25)."""
    from growcli.output import preview
    from growcli.geodesic import HeatSolver

    V, F = icosphere(1.0, frequency=32 if not quick else 8)
    build = median_time(lambda: HeatSolver(V, F), 3)
    solver = HeatSolver(V, F)
    f = int(np.flatnonzero((F == 7).any(axis=1))[0])
    one = median_time(lambda: solver.distance([f], [(F[f] == 7).astype(float)]), 5)
    preview.render(V, F, size=64, supersample=2)  # compile (or load the cached kernels)
    render = median_time(lambda: preview.render(V, F, size=512, supersample=2), 3)
    print(f"sphere_20k: {len(F)} faces, heat-method build {build:.3f}s, one source {one:.4f}s, "
          f"512-pixel preview {render:.3f}s")
    return [
        {"name": "geodesic_build_20k", "value": build, "unit": "s", "target": "< 1.5", "met": build < 1.5},
        {"name": "geodesic_one_source_20k", "value": one, "unit": "s", "target": "< 0.3", "met": one < 0.3},
        {"name": "preview_512_20k", "value": render, "unit": "s", "target": "< 1.0", "met": render < 1.0},
    ]


def bench_contact_rebuild(quick: bool) -> list[dict]:
    """Self-contact's candidate rebuild on a rolled strip, against the old path in the same run
    (bench/contact_rebuild.py: same pairs, checked)."""
    import contact_rebuild

    records = []
    for n in (5000,) if quick else (20000, 50000):
        m = contact_rebuild.measure(n)
        ratio = m["old"] / m["new"]
        print(f"contact_rebuild: {m['vertices']} vertices, {m['pairs']} pairs, {1e3 * m['new']:.1f} ms, "
              f"old path {1e3 * m['old']:.1f} ms ({ratio:.2f}x)")
        records.append({"name": f"contact_rebuild_speedup_{n // 1000}k", "value": ratio, "unit": "x",
                        "target": ">= 2", "met": ratio >= 2.0})
    return records


def bench_unit() -> float:
    """Median seconds of a fixed numpy workload: the in-run baseline for absolute timings."""
    V, F = rectangle(1.0, 1.0, 0.01)
    surf = Surface.from_mesh(V, F)
    mp = membrane.prepare(F, surf.topo.FE, surf.rest_len * 1.01, 1.0, 0.3, 0.01)
    return median_time(lambda: membrane.energy_numpy(V, mp), 15)


BENCHES = {"throughput": bench_throughput, "speedup_vs_ncg": bench_speedup_vs_ncg, "icosphere": bench_icosphere,
           "energy_share_recipe": bench_energy_share_recipe, "large_disc": bench_large_disc,
           "sphere_20k": bench_sphere_20k, "bending_step": bench_bending_step,
           "contact_rebuild": bench_contact_rebuild}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, for a smoke test")
    ap.add_argument("--only", nargs="*", choices=sorted(BENCHES), help="run only these")
    ap.add_argument("--large-disc-child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--bending-sizes", nargs="*", type=int, choices=[x[0] for x in BENDING_SIZES], default=[],
                    help="bending_step at these sizes only")
    args = ap.parse_args(argv)
    SIZES[:] = args.bending_sizes
    if args.large_disc_child:
        large_disc_child(args.quick)
        return 0
    records = []
    for name, fn in BENCHES.items():
        if args.only and name not in args.only:
            continue
        records.extend(fn(args.quick))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    tmp = OUT.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(records, indent=2) + "\n")
    os.replace(tmp, OUT)
    print(f"wrote {OUT}")
    for r in records:
        print(f"  {'ok ' if r['met'] else 'MISS'} {r['name']}: {r['value']:.3g} {r['unit']} (target {r['target']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
