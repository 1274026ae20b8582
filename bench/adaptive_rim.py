"""Adaptive against uniform remeshing on `rim_leaf`: vertices for the same rim waves.

    .venv/bin/python bench/adaptive_rim.py [outdir] [--only NAME ...]

Grows recipes/rim_leaf.yaml under each variant below (``--set`` overrides, in-process through the
CLI) and prints, per variant: final vertices and faces, the rim's wave count (peak of the strongest
band from mode 5 up) and that band's amplitude, the RMS rim height (growcli/rim.py: height along
the arc length, bowl and tilt removed), the manifest's status,
capped steps and intersecting pairs, and the wall time. The uniform variants bracket the mesh that
resolves the waves; the adaptive ones keep the interior coarse (``remesh.edge``) and the rim at
``min_edge`` through the growth term (the band grows at ln 1.25 = 0.22 per unit time), the
``buckled_*`` ones only while the band is flat (``until_buckled``), from a start mesh
(``mesh.edge``) as fine as ``min_edge``: the first solve runs on it. ``bench/adaptive_rim_final.py``
remeshes a grown state instead, holding the waves fixed.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from growcli.output import meshfile as io  # noqa: E402
from growcli.cli import main as cli  # noqa: E402
from growcli.rim import rim_waves  # noqa: E402

VARIANTS: dict[str, list[str]] = {
    "uniform_0.02": ["mesh.edge=0.02"],
    "uniform_0.025": ["mesh.edge=0.025"],
    "uniform_0.035": [],  # the recipe as shipped
    "uniform_0.05": ["mesh.edge=0.05"],
    "uniform_0.07": ["mesh.edge=0.07"],
    "adaptive_0.1_0.025": ["remesh.edge=0.1", "remesh.adaptive={min_edge: 0.025, growth_rate: 0.2}"],
    "adaptive_0.1_0.025_30deg": ["remesh.edge=0.1", "remesh.adaptive={min_edge: 0.025, growth_rate: 0.2, turning: 30}"],
    "adaptive_0.105": ["remesh.edge=0.105", "remesh.adaptive={min_edge: 0.035, growth_rate: 0.2}"],
    "adaptive_0.14": ["remesh.edge=0.14", "remesh.adaptive={min_edge: 0.035, growth_rate: 0.2}"],
    "adaptive_0.14_30deg": ["remesh.edge=0.14", "remesh.adaptive={min_edge: 0.035, growth_rate: 0.2, turning: 30}"],
    # from a 0.025 start (the first solve, off the flat state, picks the waves), growth term only while flat
    "buckled_0.1_0.025": ["mesh.edge=0.025", "remesh.edge=0.1",
                          "remesh.adaptive={min_edge: 0.025, growth_rate: 0.2, until_buckled: true}"],
    "buckled_0.1_0.025_10deg": ["mesh.edge=0.025", "remesh.edge=0.1",
                                "remesh.adaptive={min_edge: 0.025, growth_rate: 0.2, until_buckled: true, turning: 10}"],
    "buckled_0.05_0.025": ["mesh.edge=0.025", "remesh.edge=0.05",
                           "remesh.adaptive={min_edge: 0.025, growth_rate: 0.2, until_buckled: true}"],
    "buckled_0.1_0.02": ["mesh.edge=0.02", "remesh.edge=0.1",
                         "remesh.adaptive={min_edge: 0.02, growth_rate: 0.2, until_buckled: true}"],
    "buckled_0.1_0.02_60deg": ["mesh.edge=0.02", "remesh.edge=0.1",
                               "remesh.adaptive={min_edge: 0.02, growth_rate: 0.2, until_buckled: true, turning: 60}"],
    "adaptive_0.1_0.02_start": ["mesh.edge=0.02", "remesh.edge=0.1", "remesh.adaptive={min_edge: 0.02, growth_rate: 0.2}"],
    "adaptive_0.14_45deg": ["remesh.edge=0.14", "remesh.adaptive={min_edge: 0.035, growth_rate: 0.2, turning: 45}"],
}


def run(out: Path, name: str, sets: list[str]) -> dict:
    args = ["run", str(ROOT / "recipes" / "rim_leaf.yaml"), "-o", str(out / name), "--quiet",
            "--set", "output.preview=false", "--set", "output.attributes=[]"]
    for s in sets:
        args += ["--set", s]
    t0 = time.perf_counter()
    code = cli(args)
    wall = time.perf_counter() - t0
    folder = out / name / "rim_leaf"
    V, F, _ = io.read_mesh(folder / "rim_leaf.ply")
    man = json.loads((folder / "manifest.json").read_text())
    waves, rms, bands = rim_waves(V, F)
    frames = man["frames"]
    amplitude = bands[0].amplitude if bands else 0.0
    return {"variant": name, "exit": code, "vertices": len(V), "faces": len(F), "waves": waves, "amplitude": amplitude,
            "rms": rms,
            "status": man["status"], "capped": sum(f.get("capped_steps", 0) for f in frames),
            "intersections": max((f.get("intersections") or 0) for f in frames), "wall": wall}


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv and not argv[0].startswith("--") else ROOT / "outputs" / "bench" / "adaptive_rim"
    names = argv[argv.index("--only") + 1:] if "--only" in argv else list(VARIANTS)
    print(f"{'variant':16} {'exit':>4} {'vertices':>8} {'faces':>7} {'waves':>5} {'amp':>6} {'rms':>7} {'status':>8} "
          f"{'capped':>6} {'inter':>5} {'wall s':>7}")
    for name in names:
        r = run(out, name, VARIANTS[name])
        print(f"{r['variant']:16} {r['exit']:4d} {r['vertices']:8d} {r['faces']:7d} {r['waves']:5d} "
              f"{r['amplitude']:6.3f} {r['rms']:7.4f} "
              f"{r['status']:>8} {r['capped']:6d} {r['intersections']:5d} {r['wall']:7.1f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
