"""Surface tools: growth painted on a region of the material (paper §4.3).

The region is resolved **once**, on the initial mesh (it is painted on the material,
paper §4.3), into a float mask field ``mask:<name>`` that remeshing carries (0/1, or soft values
in [0, 1] for a ``mask`` image region); ``(d1, d2, angle)``
with ``angle`` from the painted frame direction ``frame_dir``; weight ``mask · intensity · Ī``;
a vertex grows while ``0 ≤ (t − t0)·pace < 1``. Rigid: no growth at all (every tool's growth and
the global one are multiplied by ``1 − mask``, the largest mask of the enabled rigid tools), for the
whole run (a time window on a rigid tool is refused). ``stiffness`` (of any surface tool) multiplies
Young's modulus by ``1 + mask · (stiffness − 1)``: :meth:`ToolSet.stiffness`, for the
``stiffness`` field the engine reads. A ``texture`` (:mod:`growcli.paint.textures`) is sampled once, on
the initial mesh's vertex positions, into fields ``tex:<name>:<value>`` carried like the mask; its
painted ``d1``/``d2``/``angle`` replace the constants of ``growth`` per vertex and its painted
``intensity`` multiplies the weight. ``interpolate`` (:mod:`growcli.paint.painting`) spreads values
painted at a few points over the initial mesh by harmonic interpolation into the same fields
(each value comes from one source: the schema refuses a texture and points painting the same).
``field`` (:mod:`growcli.paint.procedural`) gives values as expressions of material variables: stored
like a texture's (``field:<name>:<value>``) when they do not depend on ``t``, else evaluated at
each step's midpoint. A ``time_offset`` or ``pace`` from any of the three (a texture channel,
interpolated points and curves, an expression) makes the window per vertex.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pydantic import model_serializer, model_validator

from .. import growth
from ..paint import procedural
from ..schema.blocks import Direction, Pace, SignedTime, StiffnessRatio, UnitFloat, field_error, omit_defaults
from ..schema.sections import Region, TensorGrowth
from ..schema.tool_parts import NO_GROWTH, Interpolate, Procedural, Texture, ToolBody, Window, bends
from ..fields import FRAME_DIR, UV, frame_field, mask_field, texture_field
from ..mesh import vertex_normals
from ..selectors import region_mask, sampled, selector_point
from .base import GrowthContext, SetupContext, ToolKind, not_supported
from .kernels import mean_intensity


class Surface(ToolBody):
    """A surface tool's recipe body (``tools: - surface: {...}``)."""


    region: Region
    growth: TensorGrowth | None = None
    intensity: UnitFloat = 1.0
    time_offset: SignedTime = 0.0
    pace: Pace | None = None  # None: no end
    rigid: bool = False
    stiffness: StiffnessRatio = 1.0
    texture: Texture | None = None  # per-vertex values painted from an image (growcli/paint/textures.py)
    field: Procedural | None = None  # per-vertex values from expressions (growcli/paint/procedural.py)
    interpolate: Interpolate | None = None  # sparse painted values, spread by Laplace interpolation
    # None: `angle` from the recipe's +z projected into each tangent plane (growcli.growth.axis_frames,
    # the default painted frame); a direction: from that one projected instead
    frame: Direction | None = None

    @model_validator(mode="after")
    def _growth(self):
        if self.rigid and self.growth is not None:
            raise field_error("growth", "a rigid surface does not grow (remove growth or rigid)")
        if self.rigid and self.texture is not None:
            raise field_error("texture", "a rigid surface does not grow (remove texture or rigid)")
        if self.rigid and self.interpolate is not None:
            raise field_error("interpolate", "a rigid surface does not grow (remove interpolate or rigid)")
        if self.rigid and self.field is not None:
            raise field_error("field", "a rigid surface does not grow (remove field or rigid)")
        if self.rigid and bends(self.bend):
            raise field_error("bend", "a rigid surface does not grow (remove bend or rigid)")
        mapped = () if self.texture is None else self.texture.channels.mapped()
        spread = () if self.interpolate is None else self.interpolate.painted()
        both = [k for k in mapped if k in spread]
        if both:
            raise field_error("interpolate", f"the texture and interpolate both paint {', '.join(both)} (keep one source "
                         "per value)")
        computed = () if self.field is None else tuple(self.field.expressions())
        for k in computed:
            if k in mapped + spread:
                source = "the texture" if k in mapped else "interpolate"
                raise field_error(f"field.{k}", f"{source} and field both paint {k} (keep one source per value)")
        painted = {"d1", "d2"} <= set(mapped + spread + computed)
        if not self.rigid and self.growth is None and not painted and not bends(self.bend):
            raise field_error("growth", "missing required key 'growth' (a surface that is not rigid needs growth, "
                         "bend or both)")
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return omit_defaults(handler(self), self, texture=None, interpolate=None, field=None, frame=None, bend=0.0)


@dataclass
class LiveSurface:
    name: str
    enabled: bool

    @property
    def field(self) -> str:
        return mask_field(self.name)


def _texture_fields(body: Surface, V: np.ndarray, uv: np.ndarray | None, where: str) -> dict[str, np.ndarray]:
    """The ``tex:<name>:<value>`` fields of a surface tool's texture, sampled on the initial mesh."""
    from ..paint import textures

    values = sampled(textures.vertex_values, body.texture, V, uv, where)
    if any(np.any(values[k] <= 0) for k in ("d1", "d2") if k in values):
        raise ValueError(f"{where}.channels: a painted expansion factor is <= 0 (expected a range > 0)")
    return {texture_field(body.name, k): v for k, v in values.items()}


def _interpolated_fields(body: Surface, V: np.ndarray, F: np.ndarray, fields: dict, where: str) -> dict:
    """The ``tex:<name>:<value>`` fields of a surface tool's ``interpolate`` (:mod:`growcli.paint.painting`),
    spread on the initial mesh from the nearest vertex of each painted point and the vertices along
    each painted curve (a point wins over a curve at its vertex; curves meeting at a vertex average)."""
    from ..paint import painting
    from ..mesh import edge_lengths
    from ..mesh import build_topology

    names = body.interpolate.painted()
    seen: dict[int, int] = {}
    vertices: list[int] = []
    rows: list[list[float]] = []
    for j, p in enumerate(body.interpolate.points or []):
        f, b = selector_point(p.at, V, F, f"{where}.points.{j}.at")
        v = int(F[f, int(np.argmax(b))])
        if v in seen:
            raise ValueError(f"{where}.points.{j}.at: lands on vertex {v}, like points.{seen[v]} (paint points at "
                             "least an edge apart)")
        seen[v] = j
        vertices.append(v)
        rows.append([float(getattr(p, k)) for k in names])
    if body.interpolate.curves:
        spacing = 0.25 * float(edge_lengths(V, build_topology(F, len(V)).E).mean())
        acc: dict[int, list] = {}
        for j, c in enumerate(body.interpolate.curves):
            pts = [selector_point(s_, V, F, f"{where}.curves.{j}.points.{i}") for i, s_ in enumerate(c.points)]
            P = np.array([np.einsum("i,ij->j", b, V[F[f]]) for f, b in pts])
            vals = np.array([c.per_point(k) for k in names]).T
            cv, cvals = painting.curve_vertices(V, P, vals, c.closed, spacing)
            for v, row in zip(cv.tolist(), cvals):
                acc.setdefault(v, []).append(row)
        for v in sorted(acc):
            if v not in seen:
                vertices.append(v)
                rows.append(np.mean(acc[v], axis=0).tolist())
    table = np.array(rows, dtype=np.float64).reshape(len(vertices), len(names))
    values = {k: table[:, i] for i, k in enumerate(names)}
    N = vertex_normals(V, F)
    try:
        frame = fields[FRAME_DIR if body.frame is None else frame_field(body.name)]
        out = painting.painted_fields(V, F, N, frame, np.array(vertices), values)
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from e
    return {texture_field(body.name, k): v for k, v in out.items()}


class SurfaceKind(ToolKind):
    name = "surface"
    state_key = "surfaces"
    schema = Surface
    needs_frame = True

    def check(self, spec: Surface, where: str) -> None:
        if spec.rigid:
            # rigidity (growth suppression and stiffness) is a material property for the whole run
            if not (isinstance(spec.activation, Window) and spec.activation.start == 0
                    and spec.activation.duration is None):
                not_supported(f"{where}.activation", "an activation curve on a rigid surface is")
            if spec.time_offset != 0 or spec.pace is not None:
                not_supported(f"{where}.time_offset", "a time window (time_offset, pace) on a rigid surface is")
            if spec.intensity != 1:
                not_supported(f"{where}.intensity", "a partial intensity on a rigid surface is")

    def setup(self, index: int, body: Surface, where: str, ctx: SetupContext) -> LiveSurface:
        V, F, fields = ctx.V, ctx.F, ctx.fields
        live = LiveSurface(body.name, body.enabled)
        fields[live.field] = region_mask(body.region, V, F, f"{where}.region",
                                         fields.get(UV)).astype(np.float64)
        if body.texture is not None:
            fields.update(_texture_fields(body, V, fields.get(UV), f"{where}.texture"))
        if body.frame is not None:
            fields[frame_field(body.name)] = growth.axis_frames(vertex_normals(V, F), body.frame)
        if body.interpolate is not None:
            if FRAME_DIR not in fields:  # the painted frame the interpolated angles refer to
                fields[FRAME_DIR] = growth.axis_frames(vertex_normals(V, F))
            fields.update(_interpolated_fields(body, V, F, fields, f"{where}.interpolate"))
        if body.field is not None:  # expressions: stored values or material variables
            fields.update(procedural.setup(body, ctx.recipe, V, F, fields, fields[live.field], where))
        return live

    def contribute(self, tools, live: list[LiveSurface], ctx: GrowthContext) -> None:
        surface, N, t, dt = ctx.surface, ctx.N, ctx.t, ctx.dt
        for s in live:
            spec = tools.specs[s.name]
            if not s.enabled:
                continue
            frame = ctx.frame if spec.frame is None else ctx.painted_frame(frame_field(s.name))
            mask = np.asarray(surface.fields[s.field], dtype=np.float64)
            if spec.rigid:
                ctx.rigid = np.maximum(ctx.rigid, mask)
                continue
            end = np.inf if spec.pace is None else spec.time_offset + 1.0 / spec.pace
            a = float(mean_intensity(spec.activation, t, dt, spec.time_offset, end)) * spec.intensity
            computed = {}
            if spec.field is not None:  # expressions (growcli/paint/procedural.py), at the step's midpoint
                computed = procedural.values(spec, tools.recipe.seed, surface.fields, mask, t + 0.5 * dt,
                                             tools.paths[s.name])
            # a window painted per vertex (a texture, interpolate or field): `a` is (n,)
            window = {k: computed.pop(k) if k in computed else surface.fields.get(texture_field(s.name, k))
                      for k in ("time_offset", "pace")}
            if window["time_offset"] is not None or window["pace"] is not None:
                t0 = spec.time_offset if window["time_offset"] is None else np.asarray(window["time_offset"], float)
                pace = spec.pace if window["pace"] is None else np.asarray(window["pace"], float)
                end = np.inf if pace is None else t0 + 1.0 / pace
                a = mean_intensity(spec.activation, t, dt, t0, end) * spec.intensity
            gg = spec.growth or TensorGrowth(**NO_GROWTH)  # none: a bend-only (or painted) surface
            if spec.texture is None and spec.interpolate is None and spec.field is None:
                w = mask * a
                idx = np.flatnonzero(w > 0)
                if len(idx):
                    ctx.add(idx, growth.log_tensor(gg.d1, gg.d2, np.radians(gg.angle), frame[idx], N[idx], w[idx]),
                            w[idx], spec.bend, frame[idx], np.radians(gg.angle))
                continue
            # painted values (a texture's channels, interpolated points) replace the constants
            tex = {k: surface.fields.get(texture_field(s.name, k)) for k in ("d1", "d2", "angle", "intensity")}
            tex.update(computed)
            w = mask * a
            if tex["intensity"] is not None:
                w = w * np.asarray(tex["intensity"], dtype=np.float64)
            idx = np.flatnonzero(w > 0)
            if len(idx):
                def value(k: str, const: float):
                    return const if tex[k] is None else np.asarray(tex[k], dtype=np.float64)[idx]

                d1, d2 = value("d1", gg.d1), value("d2", gg.d2)
                ang = np.radians(value("angle", gg.angle))
                ctx.add(idx, growth.log_tensor(d1, d2, ang, frame[idx], N[idx], w[idx]), w[idx], spec.bend, frame[idx],
                        ang)

    def stiffness(self, tools, live: list[LiveSurface], surface) -> np.ndarray | None:
        """``(n,)`` stiffness multiplier, ``Π (1 + mask · (stiffness − 1))`` over enabled surface
        tools; ``None`` when every multiplier is 1."""
        out = None
        for s in live:
            spec = tools.specs[s.name]
            if not s.enabled or spec.stiffness == 1.0:
                continue
            m = 1.0 + np.asarray(surface.fields[s.field], dtype=np.float64) * (spec.stiffness - 1.0)
            out = m if out is None else out * m
        return out

    def state(self, s: LiveSurface) -> dict:
        return {"name": s.name, "enabled": s.enabled}

    def restore(self, s: dict, names: set[str]) -> LiveSurface:
        return LiveSurface(s["name"], bool(s["enabled"]))
