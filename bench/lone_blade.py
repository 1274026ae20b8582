"""Grow one leaf blade alone, its base row pinned, by the leaf kind's growth rules: a few CPU seconds
per trial of ``margin``, ``rib``, ``thickness`` and ``triangles`` (a whole plant takes minutes).

    .venv/bin/python bench/lone_blade.py [LENGTH WIDTH PETIOLE TRIANGLES GROWTH MARGIN RIB THICKNESS DROOP TIME
                                          [RINGS MARGIN_START CONTACT_STIFFNESS GROWTH_END]]

The blade's remesh edge is finer at its margin (``growcli.tools.leaves.margin_refine``), as the leaf
kind's is. Defaults: an earlier recipes/plant.yaml blade (0.25 0.12 0.05 500 1.8 1.2 30 0.001 10
2.0), steps of 0.2, the stem's material (thickness 0.02) and remesh edge 0.1, contact on (distance
0.02, 6 rings, as the finer margin needs; stiffness 40). ``MARGIN_START``: the time from which the margin grows (0: from the start; the
lamina's isotropic growth is unchanged), ``GROWTH_END`` the time at which the lamina stops
growing (default: never), so a ruffle can first form on a grown blade; a finer blade
(more ``TRIANGLES``) needs more ``RINGS`` (keep 0.02 under that many of its edges). Prints per step the blade's
triangles, thickness / length (``growcli.tools.leaves.blade_extents``), margin / outline perimeter
(``margin_and_outline``), the solve's stop and the intersecting pairs.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from growcli import growth
from growcli.fields import EDGE_SCALE, LEAF_ALONG, LEAF_MARGIN, THICKNESS, attach_field
from growcli.mechanics.objective import Material
from growcli.mesh import rest_triangle_areas, vertex_normals
from growcli.simulate import ContactOptions, EngineConfig, RemeshOptions, step
from growcli.streams import Streams
from growcli.surface import Surface
from growcli.tools.leaves import (blade_extents, blade_mesh, budget_edge, margin_and_outline, margin_refine,
                                  margin_weight, rib_stiffness)

DEFAULTS = (0.25, 0.12, 0.05, 500, 1.8, 1.2, 30.0, 0.001, 10.0, 2.0, 6, 0.0, 40.0, float("inf"))
STEM_THICKNESS, EDGE, DT = 0.02, 0.1, 0.2
BUDGET_TARGET = 1.15  # as growcli/tools/leaves.py: a budgeted blade's remesh target over its mesh edge


def main(argv: list[str]) -> None:
    args = [float(a) for a in argv] + list(DEFAULTS[len(argv):])
    length, width, petiole, tri, rate, margin, rib, thick, droop, duration, rings, margin_start, stiff, growth_end = args
    e = budget_edge(length, width, petiole, int(tri))
    V, F, base, v, sa = blade_mesh(length, width, e, droop, petiole, across=True, along=True)
    s = Surface.from_mesh(V, F)
    s.fields[attach_field("pin")] = np.isin(np.arange(len(V)), base)
    s.fields[LEAF_MARGIN] = v
    s.fields[LEAF_ALONG] = sa
    s.fields[THICKNESS] = np.full(len(V), thick / STEM_THICKNESS)
    s.fields[EDGE_SCALE] = BUDGET_TARGET * e / EDGE * margin_refine(v, margin)  # finer at the margin, as the kind's
    area0 = rest_triangle_areas(s.rest_len, s.topo.FE).sum()
    cfg = EngineConfig(material=Material(thickness=STEM_THICKNESS), remesh=RemeshOptions(target=EDGE),
                       contact=ContactOptions(distance=0.02, stiffness=stiff, rings=int(rings)), count_intersections=True)
    rng = Streams(1)
    c0 = time.process_time()
    for k in range(int(round(duration / DT))):
        N = vertex_normals(s.V, s.F)
        w = s.fields[LEAF_MARGIN]
        on = float(DT * k >= margin_start - 1e-9)  # the margin's extra growth from margin_start on
        grows = float(DT * k < growth_end - 1e-9)  # the lamina's isotropic growth until growth_end
        logM = grows * growth.uniform_log_tensor(N, rate) + on * margin_weight(w, s.fields[LEAF_ALONG])[:, None, None] * growth.uniform_log_tensor(N, margin)
        logM[s.fields[attach_field("pin")]] = 0.0
        s, rep = step(s, logM, DT, cfg, rng, k, stiffness=rib_stiffness(w, rib), test=False)
        area = rest_triangle_areas(s.rest_len, s.topo.FE).sum()
        s.fields[EDGE_SCALE] = BUDGET_TARGET * e / EDGE * np.sqrt(area / area0) * margin_refine(s.fields[LEAF_MARGIN], margin)
        L, _, T = blade_extents(s.V)
        m, o = margin_and_outline(s.V, s.F)
        print(f"t={DT * (k + 1):.2f} triangles={len(s.F)} length={L:.3f} thickness/length={T / L:.3f} "
              f"margin/outline={m / o:.3f} stop={rep.solve.stop} intersections={rep.intersections} "
              f"cpu={time.process_time() - c0:.1f}s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
