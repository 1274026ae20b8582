"""Wave bands along a grown leaf's rim (growcli/rim.py): the measurement of `kale`'s two generations.

    .venv/bin/python bench/rim_bands.py MESH.ply [MESH.ply ...]
    .venv/bin/python bench/rim_bands.py --run RECIPE.yaml [outdir] [--set KEY=VALUE ...]

Per mesh: vertices, faces, rim length, RMS rim height (bowl and tilt removed), every band the
spectrum holds from mode 5 up (peak mode = waves along the rim, the mode range, the power and its
share of the strongest band's), and whether two of them are two generations (the coarser >= 5
waves, the finer >= 3x as many with >= 1/10 of its power). ``--run`` grows the recipe first (wall
time, manifest status, capped steps and intersecting pairs printed) with the given overrides, then
measures its final mesh.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from growcli.output import meshfile as io  # noqa: E402
from growcli.cli import main as cli  # noqa: E402
from growcli.recipe import load_recipe  # noqa: E402
from growcli.rim import boundary_loops, power_spectrum, rim_profile, two_generations, wave_bands  # noqa: E402


def measure(path: Path) -> None:
    V, F, _ = io.read_mesh(path)
    loop = boundary_loops(V, np.asarray(F))[0]
    z, length = rim_profile(V, loop)
    p = power_spectrum(z)
    bands = wave_bands(p)
    print(f"{path}: {len(V)} vertices, {len(F)} faces, rim length {length:.3f}, rms height {np.sqrt(p.sum()):.4f}")
    for b in sorted(bands, key=lambda b: b.peak):
        print(f"  band: {b.peak:4d} waves (modes {b.lo}-{b.hi}), power {b.power:.3e} "
              f"({b.power / bands[0].power:.3f} of the strongest), amplitude {b.amplitude:.4f}")
    pair = two_generations(bands)
    print("  two generations: " + ("no" if pair is None else
                                   f"{pair[0].peak} and {pair[1].peak} waves, power ratio {pair[1].power / pair[0].power:.3f}"))


def main(argv: list[str]) -> int:
    if argv and argv[0] == "--run":
        recipe, rest = Path(argv[1]), argv[2:]
        out = Path(rest.pop(0)) if rest and not rest[0].startswith("--") else ROOT / "outputs" / "bench" / "rim_bands"
        args = ["run", str(recipe), "-o", str(out), "--quiet", "--set", "output.preview=false"] + rest
        t0 = time.perf_counter()
        code = cli(args)
        name = load_recipe(recipe, ()).name  # the run folder's name
        man = json.loads((out / name / "manifest.json").read_text())
        inter = max((f.get("intersections") or 0) for f in man["frames"])
        capped = sum(f.get("capped_steps", 0) for f in man["frames"])
        print(f"{name}: exit {code}, {time.perf_counter() - t0:.1f} s wall, status {man['status']}, "
              f"{capped} capped steps, {inter} intersecting pairs (largest over the frames)")
        argv = [str(out / name / f"{name}.ply")]
    for a in argv:
        measure(Path(a))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
