"""What self-contact costs per energy evaluation, and the per-solve intersection check, on a mesh.

Times ``Objective(V)`` (energy and gradient) on a grown mesh (a PLY, e.g. a run's final mesh)
without and with self-contact at the recipe defaults (``d0`` half the mean edge, stiffness 10,
rings 3), and one ``count_intersections`` call (the check after every solve with contact on)::

    .venv/bin/python bench/contact_cost.py outputs/gallery/rim_leaf/rim_leaf.ply
"""

from __future__ import annotations

import sys
import time

import numpy as np

from growcli.output import meshfile
from growcli.mechanics.contact import count_intersections
from growcli.simulate import ContactOptions, EngineConfig, build_objective
from growcli.surface import Surface


def best_of(f, repeats: int = 20) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(path: str) -> None:
    V, F = meshfile.read_mesh(path)[:2]
    surf = Surface.from_mesh(np.asarray(V, dtype=np.float64), np.asarray(F, dtype=np.int64))
    h = float(surf.rest_len.mean())
    off = build_objective(surf, EngineConfig())
    on = build_objective(surf, EngineConfig(contact=ContactOptions(distance=h / 2)))
    on(surf.V)  # build the pair list once (and compile)
    count_intersections(surf.V, surf.F)
    t_off, t_on = best_of(lambda: off(surf.V)), best_of(lambda: on(surf.V))
    t_check = best_of(lambda: count_intersections(surf.V, surf.F), 5)
    t_build = best_of(lambda: on.contact.update(surf.V), 5)
    print(f"{path}: {len(surf.V)} vertices; evaluation {1e3 * t_off:.2f} ms without contact, "
          f"{1e3 * t_on:.2f} ms with ({t_on / t_off:.2f}x; {len(on.contact.pairs)} candidate pairs); "
          f"pair-list rebuild {1e3 * t_build:.2f} ms; intersection check {1e3 * t_check:.2f} ms")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
