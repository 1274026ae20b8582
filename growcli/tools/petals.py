"""Petals: the blades of a flower that ends a tip (docs/rules.md, "Flowers").

A rules ``flower`` production stops its spot and lays a whorl of ``N`` petals round its apex, on
the geodesic circle of radius ``distance`` (the receptacle), ``360/N`` degrees apart. Each petal is
a blade of :mod:`growcli.tools.leaves` (made by its :func:`~growcli.tools.leaves.spawn`: the tied
base row, the seat, the blade's own isotropic growth, margin, rib, thickness and triangle budget),
with an ``obovate`` outline (widest at 0.7 of its length, round at the tip, on a narrow claw). What
makes it a petal rather than a leaf is its **curl**: a rest curvature along it, growing at rate
``curl`` (1/length per unit time) for the petal's growth window, in the petal's along direction
(the gradient of ``leaf_along``, 0 at the base, 1 at the tip). A petal is born leaning ``angle`` off
the stem axis with its upper side facing in; ``curl > 0`` bends it towards its back, so it turns
out and back (reflexed, as a lily's); ``curl < 0`` closes it into a cup.

Blades' growth override (:meth:`growcli.tools.leaves.LeafKind.finish`) zeroes every blade's bend;
this kind is registered after it, so its :meth:`PetalKind.finish` then adds the petals' curl. The
live petals (``petals`` in the checkpoint) name their blade by ``leaf_id``, so the part of a vertex
(:mod:`growcli.parts`, ``petal``) is read off ``leaf_id`` and the petals' ids, exact through
remeshing and ``--resume``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .. import growth
from ..fields import LEAF, LEAF_ALONG, TIED
from ..geodesic import radial_directions
from . import leaves
from .base import GrowthContext, SetupContext, ToolKind, point_frame

__all__ = ["LivePetal", "PetalKind", "bloom", "petal_blade", "petal_ids", "receptacle_slope"]


@dataclass
class LivePetal:
    """A petal a flower made: ``id`` its blade's ``leaf_id``, ``flower`` the spot it ended, ``curl``
    its rest-curvature rate along it from ``start`` for ``duration`` (None: no end)."""

    id: int
    name: str
    flower: str
    curl: float
    start: float
    duration: float | None
    enabled: bool = True


def petal_ids(tools: Any) -> list[int]:
    """The ``leaf_id`` of every petal of a :class:`~growcli.tools.ToolSet` (the ``petal`` part)."""
    return [p.id for p in tools.live.get("petal", [])]


def bloom(tools, surface, spot, spec, count: int, length: float, curl: float, gap: float, clear: float,
          t: float, where: str) -> dict:
    """Lay ``count`` petals (``spec``: a ``RuleFlower``, its drawn ``length`` and ``curl``) round
    ``spot``'s apex, ``360/count`` degrees apart from the spot's heading plus ``spec.heading``,
    each a blade (:func:`growcli.tools.leaves.spawn`, which turns a petal away from what is in its
    way, or blocks it), with a :class:`LivePetal` for its curl. Mutates ``surface``, ``tools.leaves``
    and ``tools.live["petal"]``; the caller stops the spot.

    Returns
    -------
    dict
        ``petals`` (names made), ``blocked`` (reasons of those not made).

    Raises
    ------
    ValueError
        The receptacle circle does not fit on the mesh.
    """
    blade = petal_blade(spec, length)
    # spawn leans a blade ``angle`` off the tangent towards the apex; on the tip's dome that tangent
    # is itself tilted in by the receptacle's slope, which would stand the petals up: add the slope
    blade = replace(blade, angle=min(179.0, blade.angle + receptacle_slope(tools, surface, spot, spec.distance)))
    made, blocked = [], []
    for k in range(count):
        heading = (spot.heading + spec.heading + 360.0 * k / count) % 360.0
        out = leaves.spawn(tools, surface, spot, blade, heading, gap, clear, t, where)
        if out["leaf"] is None:
            blocked.append(out["reason"])
            continue
        lf = tools.leaves[-1]
        tools.live["petal"].append(LivePetal(lf.id, lf.name, spot.name, float(curl), float(t), spec.duration))
        made.append(out["leaf"])
    return {"petals": made, "blocked": blocked}


def receptacle_slope(tools, surface, spot, distance: float) -> float:
    """Degrees the stem surface at ``distance`` from ``spot``'s anchor is tilted from the stem axis's
    normal plane (0 on a flat top, 90 on a cylinder's side): ``asin`` of the mean of ``axis · n``
    over the stem vertices about that far from the anchor, ``axis`` the tip's heading as
    :func:`growcli.tools.leaves.spawn` measures it."""
    from . import apex
    from ..mesh import vertex_areas, vertex_normals

    V, F = surface.V, surface.F
    VN = vertex_normals(V, F)
    stem = np.rint(surface.fields.get(LEAF, np.zeros(len(V)))) == 0
    P0, _ = point_frame(surface, spot.anchor, VN)
    axis = apex.tip_heading(V[stem], VN[stem], vertex_areas(V, F)[stem], P0, tools.spot_spec(spot).radius)
    r = np.linalg.norm(V - P0, axis=1)
    ring = stem & (np.abs(r - distance) <= 0.3 * distance)
    if not ring.any():
        return 0.0
    return float(90.0 - np.degrees(np.arccos(np.clip(np.mean(VN[ring] @ axis), -1.0, 1.0))))


@dataclass(frozen=True)
class _Blade:
    """What :func:`growcli.tools.leaves.spawn` reads of a production, for a petal."""

    name: str
    distance: float
    angle: float
    length: float
    width: float
    petiole: float
    droop: float
    growth: float
    duration: float | None
    triangles: int | None
    margin: float
    rib: float
    thickness: float | None
    outline: str


def petal_blade(spec, length: float) -> _Blade:
    """The blade a ``RuleFlower`` ``spec`` makes, ``length`` long (its drawn length); its claw is
    the blade's petiole."""
    return _Blade(spec.name, float(spec.distance), float(spec.angle), float(length), float(spec.width),
                  float(spec.claw), 0.0, float(spec.growth), spec.duration, spec.triangles, float(spec.margin),
                  float(spec.rib), spec.thickness, spec.outline)


class PetalKind(ToolKind):
    """Petals: no recipe ``tools:`` entry (a flower production makes them) and no events; their
    blades are the leaf kind's (held, grown, welded by it), and this kind adds their curl
    (:meth:`finish`, after the leaf kind's)."""

    name = "petal"
    state_key = "petals"
    events = ()

    def setup(self, index: int, body: Any, where: str, ctx: SetupContext) -> LivePetal:
        raise ValueError(f"{where}: petals are made by a rules' flower production, not listed as tools")

    def contribute(self, tools, live: list[LivePetal], ctx: GrowthContext) -> None:
        """Nothing: a petal's curl is added in :meth:`finish`, after the blades' override."""

    def finish(self, tools, live: list[LivePetal], ctx: GrowthContext) -> None:
        """Every petal vertex but its base row gets the curl ``curl`` along the petal (the gradient
        of ``leaf_along``) times its share of ``[t, t + dt]`` in the petal's window."""
        curled = [p for p in live if p.curl and p.enabled]
        surface = ctx.surface
        if not curled or LEAF_ALONG not in surface.fields:
            return
        n = len(ctx.N)
        lid = np.rint(surface.fields[LEAF]).astype(np.int64)
        base = np.asarray(surface.fields.get(TIED, np.zeros(n, dtype=bool)), dtype=bool)
        # the petal's length direction: the gradient of leaf_along (0 at the base, 1 at the tip)
        d = radial_directions(surface.V, surface.F, np.asarray(surface.fields[LEAF_ALONG], dtype=np.float64))
        t, dt = ctx.t, ctx.dt
        for p in curled:
            mine = np.flatnonzero((lid == p.id) & ~base)
            end = math.inf if p.duration is None else p.start + p.duration
            share = leaves.step_share(t, dt, p.start, end)
            if share > 0 and len(mine):
                # the petal's face normal is its upper side, facing in: a positive rate turns it away, out
                ctx.dK[mine] += growth.bend_tensor(p.curl, 0.0, 0.0, d[mine], ctx.N[mine], share)

    def state(self, p: LivePetal) -> dict:
        return {"id": p.id, "name": p.name, "flower": p.flower, "curl": p.curl, "start": p.start,
                "duration": p.duration, **({} if p.enabled else {"enabled": False})}

    def restore(self, d: dict, names: set[str]) -> LivePetal:
        return LivePetal(int(d["id"]), d["name"], d["flower"], float(d["curl"]), float(d["start"]),
                         None if d["duration"] is None else float(d["duration"]), bool(d.get("enabled", True)))
