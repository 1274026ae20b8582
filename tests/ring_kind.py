"""A throwaway tool kind for tests/test_kinds.py: a band round ``z = height`` that grows isotropically
and stiffens. One module, as every kind is (docs/architecture.md, "Adding a tool kind"): its recipe
body model and its behaviour; the test registers it with one line, ``registry.register(RingKind())``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from growcli import growth
from growcli.fields import mask_field
from growcli.schema.blocks import Coordinate, Factor, Length, StiffnessRatio
from growcli.schema.tool_parts import ToolBody
from growcli.tools.base import GrowthContext, SetupContext, ToolKind
from growcli.tools.kernels import mean_intensity


class Ring(ToolBody):
    """``tools: - ring: {name, height, width, growth, stiffness}``."""

    height: Coordinate = 0.0
    width: Length
    growth: Factor
    stiffness: StiffnessRatio = 1.0


@dataclass
class LiveRing:
    name: str
    enabled: bool

    @property
    def field(self) -> str:
        return mask_field(self.name)


class RingKind(ToolKind):
    name = "ring"
    state_key = "rings"
    schema = Ring

    def setup(self, index: int, body: Ring, where: str, ctx: SetupContext) -> LiveRing:
        band = np.abs(ctx.V[:, 2] - body.height) <= 0.5 * body.width
        if not band.any():
            raise ValueError(f"{where}.height: the band {body.height:g} ± {0.5 * body.width:g} holds no vertex")
        live = LiveRing(body.name, body.enabled)
        ctx.fields[live.field] = band.astype(np.float64)  # a field: remeshing carries it
        return live

    def contribute(self, tools, live: list[LiveRing], ctx: GrowthContext) -> None:
        for r in live:
            spec = tools.specs[r.name]
            if not r.enabled:
                continue
            w = np.asarray(ctx.surface.fields[r.field], dtype=np.float64) * float(
                mean_intensity(spec.activation, ctx.t, ctx.dt))
            idx = np.flatnonzero(w > 0)
            if len(idx):
                ctx.add(idx, growth.uniform_log_tensor(ctx.N[idx], spec.growth) * w[idx, None, None], w[idx], spec.bend)

    def stiffness(self, tools, live: list[LiveRing], surface) -> np.ndarray | None:
        out = None
        for r in live:
            k = tools.specs[r.name].stiffness
            if r.enabled and k != 1.0:
                m = 1.0 + np.asarray(surface.fields[r.field], dtype=np.float64) * (k - 1.0)
                out = m if out is None else out * m
        return out

    def state(self, r: LiveRing) -> dict:
        return {"name": r.name, "enabled": r.enabled}

    def restore(self, d: dict, names: set[str]) -> LiveRing:
        return LiveRing(d["name"], bool(d["enabled"]))
