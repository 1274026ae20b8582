"""A bloom grown from its rim (`celosia`): size, area gain, crossings, openness and rim waves per frame.

    .venv/bin/python bench/bloom.py RUN_DIR
    .venv/bin/python bench/bloom.py --run RECIPE.yaml [outdir] [--set KEY=VALUE ...]

Per frame of a run folder (manifest.json and its frames): vertices, faces, surface area over the
initial mesh's (the run's resolved mesh primitive, rebuilt), intersecting pairs
(growcli/mechanics/contact.py, recounted on the frame's mesh), iterations and solve seconds; then on
the last frame's mesh the rim's length and wave bands (growcli/rim.py, from mode 5 up) and how much of the
bloom's middle is covered by its own folds (growcli/rim.py ``covered``, along the middle's mean
normal, both ways). ``--run`` grows the recipe first and prints its wall time.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from growcli.cli import main as cli  # noqa: E402
from growcli.mechanics.contact import count_intersections  # noqa: E402
from growcli.mesh import face_areas, vertex_normals  # noqa: E402
from growcli.output import meshfile as io  # noqa: E402
from growcli.recipe import load_recipe  # noqa: E402
from growcli.rim import boundary_loops, covered, power_spectrum, rim_profile, wave_bands  # noqa: E402
from growcli.primitives import make_primitive  # noqa: E402


def middle_covered(V: np.ndarray, F: np.ndarray, middle: np.ndarray, clearance: float) -> tuple[float, float]:
    """Fractions of the ``middle`` vertices with a fold over them along the middle's mean normal, and under."""
    n = vertex_normals(V, F)[middle].sum(axis=0)
    P = V[middle]
    return float(covered(V, F, P, n, clearance).mean()), float(covered(V, F, P, -n, clearance).mean())


def report(folder: Path) -> None:
    man = json.loads((folder / "manifest.json").read_text())
    mesh = dict(man["parameters"]["mesh"])  # the resolved recipe's: the run's overrides included
    V0, F0 = make_primitive(mesh.pop("shape"), **{k: v for k, v in mesh.items() if v is not None})
    a0 = float(face_areas(V0, F0).sum())
    print(f"{folder}: status {man['status']}, start area {a0:.4f}")
    print(f"{'frame':>5} {'vertices':>8} {'faces':>7} {'area x':>7} {'pairs':>5} {'counted':>7} {'iters':>7} {'solve s':>8}")
    V = F = None
    attrs: dict = {}
    for f in man["frames"]:
        V, F, attrs = io.read_mesh(folder / f["path"])
        F = np.asarray(F)
        print(f"{f['index']:5d} {len(V):8d} {len(F):7d} {face_areas(V, F).sum() / a0:7.2f} "
              f"{f.get('intersections') or 0:5d} {count_intersections(V, F):7d} {f['iterations']:7d} {f['seconds']:8.1f}")
    if V is None:
        return
    loop = boundary_loops(V, F)[0]
    z, length = rim_profile(V, loop)
    bands = wave_bands(power_spectrum(z))
    print(f"rim: {len(boundary_loops(V, F))} loops, longest {length:.2f} long; bands (waves, share of the strongest): "
          + ", ".join(f"{b.peak} ({b.power / bands[0].power:.2f})" for b in sorted(bands, key=lambda b: b.peak)))
    g = attrs.get("growth")
    if g is not None:
        middle = np.flatnonzero(g < 0.05 * g.max())  # the material that has hardly grown
        up, down = middle_covered(V, F, middle, 0.05)
        print(f"middle ({len(middle)} vertices, growth < 5 % of the most): covered {up:.2f} along its normal, {down:.2f} against it")


def main(argv: list[str]) -> int:
    if argv and argv[0] == "--run":
        recipe, rest = Path(argv[1]), argv[2:]
        out = Path(rest.pop(0)) if rest and not rest[0].startswith("--") else ROOT / "outputs" / "bench" / "bloom"
        sets = [rest[i + 1] for i in range(len(rest) - 1) if rest[i] == "--set"]
        t0 = time.perf_counter()
        code = cli(["run", str(recipe), "-o", str(out), "--quiet"] + rest)
        name = load_recipe(recipe, tuple(sets)).name
        print(f"{name}: exit {code}, {time.perf_counter() - t0:.1f} s wall")
        report(out / name)
        return 0
    report(Path(argv[0]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
