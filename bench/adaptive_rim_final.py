"""The sizing field on a resolved rim_leaf shape: remesh the final state of a uniform run to it,
re-solve the equilibrium on the adaptive mesh (same rest state, no growth) and compare the waves.

    .venv/bin/python bench/adaptive_rim_final.py RUN_FOLDER [EDGE MIN_EDGE TURNING_DEG ...]

``RUN_FOLDER`` is a finished ``bench/adaptive_rim.py`` variant (``.../uniform_0.02``: its
``rim_leaf/checkpoint.npz``, the full state at the last frame). For each ``(edge, min_edge,
turning)`` triple the state is remeshed to the sizing field (no growth term: the curvature of the
shape and of its rest form), solved, remeshed and solved again (the second pass sizes the mesh on
the shape it holds), and the rim's waves and amplitude (growcli/rim.py, as bench/adaptive_rim.py
prints them), vertices, the solve's stop rule and intersecting pairs are printed beside the
uniform state's, and each mesh is written to ``RUN_FOLDER/held/EDGE_MIN_TURNING.ply`` (to render
and look at). This separates "does the adaptive mesh hold the waves" from the growth path,
on which the wave count is chosen (bench/adaptive_rim.py).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from growcli import scene  # noqa: E402
from growcli.mechanics.contact import count_intersections  # noqa: E402
from growcli.output.meshfile import write_mesh  # noqa: E402
from growcli.recipe.loading import load_recipe  # noqa: E402
from growcli.rim import rim_waves  # noqa: E402
from growcli.simulate import Adaptive, RemeshOptions, relax, remesh_surface  # noqa: E402
from growcli.streams import Streams  # noqa: E402
from growcli.surface import Surface  # noqa: E402


def load_state(folder: Path) -> Surface:
    a = dict(np.load(folder / "rim_leaf" / "checkpoint.npz", allow_pickle=False))
    fields = {k[len("field."):].replace("..", ":"): v for k, v in a.items() if k.startswith("field.")}
    return Surface(V=a["V"], F=a["F"], rest_len=a["rest_len"], rest_H=a["rest_H"], rest_b=a.get("rest_b"),
                   fields=fields, anchor_face=a["anchor_face"], anchor_bary=a["anchor_bary"])


def row(name: str, surf: Surface, stop: str, wall: float) -> str:
    waves, rms, bands = rim_waves(surf.V, surf.F)
    amp = bands[0].amplitude if bands else 0.0
    return (f"{name:28} {len(surf.V):8d} {waves:5d} {amp:6.3f} {rms:7.4f} {stop:>14} "
            f"{count_intersections(surf.V, surf.F):5d} {wall:7.1f}")


def main(argv: list[str]) -> int:
    folder = Path(argv[0])
    nums = [float(x) for x in argv[1:]] or [0.1, 0.02, 15.0]
    cfg = scene.engine_config(load_recipe(ROOT / "recipes" / "rim_leaf.yaml"))
    rng = Streams(1)
    surf = load_state(folder)
    print(f"{'state':28} {'vertices':>8} {'waves':>5} {'amp':>6} {'rms':>7} {'stop':>14} {'inter':>5} {'wall s':>7}")
    print(row(folder.name, surf, "(as grown)", 0.0), flush=True)
    for edge, min_edge, turning in zip(nums[0::3], nums[1::3], nums[2::3]):
        opts = RemeshOptions(target=edge, adaptive=Adaptive(min_edge=min_edge, turning=float(np.radians(turning))))
        t0 = time.perf_counter()
        s, stop = surf, ""
        for _ in range(2):
            s, _ = remesh_surface(s, opts)
            s, rep = relax(s, cfg, rng)
            stop = rep.stop
        print(row(f"adaptive {edge}/{min_edge}/{turning:g}deg", s, stop, time.perf_counter() - t0), flush=True)
        (folder / "held").mkdir(exist_ok=True)
        write_mesh(folder / "held" / f"{edge}_{min_edge}_{turning:g}.ply", s.V, s.F)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
