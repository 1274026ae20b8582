"""Spots: growth around one anchored surface point (paper §4.1).

A spot is anchored at a surface point; weight ``w(d / radius) · Ī``; ``(d1, d2, angle)`` in the
geodesic polar frame, ``d1`` at ``angle + twist · t`` (degrees) from the radial direction (the
gradient of ``d``) towards the circumferential one (``n × radial``); with ``frame`` (a world
direction) from that direction projected into each tangent plane instead. A polar-frame spot is
symmetric about its anchor, so it grows a surface of revolution whatever its twist (the sheared
metric is isometric to an unsheared one); a fixed frame makes it elongate along ``d1``, and a
twist then winds that elongation round as the spot grows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pydantic import Field, model_serializer, model_validator

from .. import growth
from ..geodesic import radial_directions
from ..schema.blocks import Angle, Direction, Kernel, Length, Ratio, UnitFloat, field_error, StrictModel, omit_defaults
from ..schema.sections import Selector, TensorGrowth
from ..schema.tool_parts import NO_GROWTH, BendTensor, ToolBody, bends
from ..selectors import selector_point, unit
from .base import GrowthContext, SetupContext, ToolKind, point_frame
from .kernels import kernel_weight, mean_intensity


class Tropism(StrictModel):
    """A tracked tip's direction bias (growcli/tools/apex.py): towards ``direction`` (up: gravitropism;
    a light's direction: phototropism) by ``strength``, times ``decay`` per branch order, plus a
    per-tip ``wander`` towards a direction drawn from the run's seed and the tip's lineage."""

    direction: Direction = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    strength: Ratio = 0.0
    decay: UnitFloat = 1.0
    wander: Ratio = 0.0


class Spot(ToolBody):
    """A spot's recipe body (``tools: - spot: {...}``)."""

    at: Selector
    radius: Length
    kernel: Kernel = "gaussian"
    growth: TensorGrowth = Field(default_factory=lambda: TensorGrowth(**NO_GROWTH))  # required unless bend
    twist: Angle = 0.0
    # None: `angle` from the radial direction (geodesic polar frame); a direction: from that world
    # direction projected into each tangent plane (a spot that is not symmetric about its anchor)
    frame: Direction | None = None
    # re-anchor on the tip before every step (growcli/tools/apex.py): a spot that stays on its branch's apex
    track: bool = False
    # a tracked tip's direction bias: it turns towards `direction` as it grows (growcli/tools/apex.py)
    tropism: Tropism | None = None

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return omit_defaults(handler(self), self, frame=None, track=False, bend=0.0, tropism=None)

    @model_validator(mode="after")
    def _growth_or_bend(self):
        if "growth" not in self.model_fields_set and not bends(self.bend):
            raise field_error("growth", "missing required key 'growth' (a spot needs growth, bend or both)")
        if self.tropism is not None and not self.track:
            raise field_error("tropism", "a tropism steers a tracked tip: it needs track: true on this spot")
        return self


@dataclass
class LiveSpot:
    name: str
    root: str  # the recipe spot whose parameters it has (itself, or the ancestor it split from)
    anchor: int
    enabled: bool
    # For the rules (growcli/rules.py): when it was created (its age is t - born), its lineage
    # (recipe tool index, then the child index of every split from that root; depth = len - 1), the
    # heading (degrees) its next split or leaf is turned by, its symbol (None: root), per-spot
    # overrides of the root's spot parameters, and the rule engine's own per-spot state.
    born: float = 0.0
    lineage: tuple[int, ...] = ()
    heading: float = 0.0
    symbol: str | None = None
    params: dict = field(default_factory=dict)
    rule_state: dict = field(default_factory=dict)

    @property
    def depth(self) -> int:
        return max(len(self.lineage) - 1, 0)


class SpotKind(ToolKind):
    name = "spot"
    state_key = "spots"
    schema = Spot
    events = ("stop", "start", "split")

    def before_step(self, tools, live: list[LiveSpot], surface) -> None:
        """Re-anchor ``track: true`` spots on their tips (:mod:`growcli.tools.apex`), turned by their
        tropism, and paint the branch order each tip's apex sweeps (field ``branch``), in place."""
        from . import apex
        from ..fields import BRANCH, LEAF
        from ..mesh import vertex_areas, vertex_normals

        tracked = [s for s in live if s.enabled and tools.spot_spec(s).track]
        if not tracked:
            return
        V, F = surface.V, surface.F
        VN = vertex_normals(V, F)
        blade = np.rint(surface.fields.get(LEAF, np.zeros(len(V)))) > 0
        area = vertex_areas(V, F)
        face, bary = surface.anchor_face.copy(), surface.anchor_bary.copy()
        tips = np.array([point_frame(surface, s.anchor, VN)[0] for s in tracked])
        for i, s in enumerate(tracked):
            P = tips[i]
            spec = tools.spot_spec(s)
            tr = spec.tropism
            bias = None
            if tr is not None:  # the tips as they were before this step's moves: independent of tool order
                ramp = apex.tropism_ramp(P, np.delete(tips, i, axis=0), spec.radius)
                bias = ramp * apex.tropism_bias(tr.direction, tr.strength, tr.decay, tr.wander, s.depth,
                                                tools.recipe.seed, s.lineage)
            v = apex.tip_vertex(V, VN, area, P, spec.radius, blade, bias)
            rows, cols = np.nonzero(F == v)
            face[s.anchor] = rows[0]
            bary[s.anchor] = np.eye(3)[cols[0]]
        surface.anchor_face, surface.anchor_bary = face, bary
        # branch order: what each tip's apex sweeps is its branch (deeper tips last, so a child's
        # zone on its parent's dome is the child's); not on blades
        order = np.asarray(surface.fields.get(BRANCH, np.zeros(len(V), dtype=np.int64)), dtype=np.int64).copy()
        for i in sorted(range(len(tracked)), key=lambda k: tracked[k].depth):
            swept = (np.linalg.norm(V - tips[i], axis=1) <= 0.5 * tools.spot_spec(tracked[i]).radius) & ~blade
            order[swept] = tracked[i].depth
        surface.fields[BRANCH] = order

    def setup(self, index: int, body: Spot, where: str, ctx: SetupContext) -> LiveSpot:
        f, b = selector_point(body.at, ctx.V, ctx.F, f"{where}.at")
        return LiveSpot(body.name, body.name, ctx.add(f, b)[0], body.enabled, lineage=(index,))

    def contribute(self, tools, live: list[LiveSpot], ctx: GrowthContext) -> None:
        surface, V, F, N, t, dt = ctx.surface, ctx.V, ctx.F, ctx.N, ctx.t, ctx.dt
        t_mid = t + 0.5 * dt
        # spots: one heat factorisation for all of them, one solve per spot
        active = []
        for s in live:
            spec = tools.spot_spec(s)
            a = float(mean_intensity(spec.activation, t, dt)) if s.enabled else 0.0
            if a > 0:
                active.append((s, spec, a))
        if active:
            anchors = np.array([s.anchor for s, _, _ in active])
            D = ctx.heat().distance(surface.anchor_face[anchors], surface.anchor_bary[anchors])
            for (s, spec, a), d in zip(active, D):
                w = kernel_weight(spec.kernel, d / spec.radius) * a
                idx = np.flatnonzero(w > 0)
                if len(idx) == 0:
                    continue
                # an isotropic tensor ignores its frame: skip the gradient (unless a bend tensor reads it)
                if spec.growth.d1 == spec.growth.d2 and not isinstance(spec.bend, BendTensor):
                    R = np.zeros_like(V)
                elif spec.frame is None:
                    R = radial_directions(V, F, d)
                else:  # log_tensor projects it into each tangent plane
                    R = np.broadcast_to(unit(spec.frame), V.shape)
                ang = np.radians(spec.growth.angle + spec.twist * t_mid)
                ctx.add(idx, growth.log_tensor(spec.growth.d1, spec.growth.d2, ang, R[idx], N[idx], w[idx]), w[idx],
                        spec.bend, R[idx], ang)

    def state(self, s: LiveSpot) -> dict:
        return {"name": s.name, "root": s.root, "anchor": s.anchor, "enabled": s.enabled, "born": s.born,
                "lineage": list(s.lineage), "heading": s.heading, "symbol": s.symbol, "params": s.params,
                "rule_state": s.rule_state}

    def restore(self, s: dict, names: set[str]) -> LiveSpot:
        if s["root"] not in names:
            raise ValueError(f"tool state refers to spot {s['root']!r}, which the recipe does not define")
        # the rule fields are absent from states written before rules existed
        return LiveSpot(s["name"], s["root"], int(s["anchor"]), bool(s["enabled"]), float(s.get("born", 0.0)),
                        tuple(int(k) for k in s.get("lineage", ())), float(s.get("heading", 0.0)),
                        s.get("symbol"), dict(s.get("params", {})), dict(s.get("rule_state", {})))
