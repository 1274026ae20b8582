"""Schema: the growth tools (spot, curve, surface) and the ``tools`` list entry.
"""

from __future__ import annotations

import math
import sys
from typing import Annotated, Any, Literal, Union

from pydantic_core import PydanticCustomError
from pydantic import (
    AfterValidator,
    BeforeValidator,
    Discriminator,
    Field,
    Tag,
    model_serializer,
    model_validator,
)

from .. import expr
from .blocks import (
    MAX_TIME,
    MIN_ARC,
    QUANTITIES,
    Angle,
    CurvatureRate,
    Direction,
    Factor,
    Instant,
    Kernel,
    Length,
    Name,
    Pace,
    Ratio,
    SignedTime,
    StiffnessRatio,
    TimeSpan,
    UnitFloat,
    Vec3,
    _check,
    _omit_defaults,
    _keyed,
    _tag,
    _Model,
)
from .yamltree import _oneline
from .sections import TEXTURE_CHANNELS, ImageProjection, Region, Selector, TensorGrowth

# --------------------------------------------------------------------------------------------
# Tools
# --------------------------------------------------------------------------------------------


class Window(_Model):
    start: Instant = 0.0
    duration: TimeSpan | None = None  # None: until the end of the run


class Keys(_Model):
    keys: Annotated[list[Annotated[list[float], Field(min_length=2, max_length=2)]], Field(min_length=1)]
    interpolation: Literal["linear", "smooth", "step"] = "linear"

    @model_validator(mode="after")
    def _keys(self):
        for i, (t, v) in enumerate(self.keys):
            if t < 0:
                raise _check(f"keys.{i}", f"time {t:g} is negative (expected >= 0)")
            if t > MAX_TIME:
                raise _check(f"keys.{i}", f"time {t:g} is past {MAX_TIME:g} (expected a time in [0, {MAX_TIME:g}])")
            if not 0 <= v <= 1:
                raise _check(f"keys.{i}", f"intensity {v:g} is outside [0, 1]")
            if i and t <= self.keys[i - 1][0]:
                before = self.keys[i - 1][0]
                raise _check(f"keys.{i}", f"time {t:g} does not come after {before:g} (expected increasing times)")
        return self


Activation = _keyed([("keys", Keys), (("start", "duration"), Window)], default=Window, what="activation")


class BendTensor(_Model):
    """An anisotropic ``bend``: rates of normal curvature along the first principal direction of the
    tool's growth frame (the direction ``d1`` grows along) and across it (growcli/growth.py
    ``bend_tensor``)."""

    along: CurvatureRate = 0.0
    across: CurvatureRate = 0.0


def bends(bend: float | BendTensor) -> bool:
    """Whether a tool's ``bend`` is not zero."""
    return bool(bend.along or bend.across) if isinstance(bend, BendTensor) else bend != 0


class _Tool(_Model):
    name: Name
    enabled: bool = True  # a disabled tool waits for a `start` event
    activation: Activation = Field(default_factory=Window)
    # a number: rate of the rest mean curvature H̄ (1/length per time unit), the same in every
    # direction; {along, across}: rates of normal curvature in the tool's frame. Weighted like the
    # tool's growth; sign as H̄'s: > 0 convex on the normal side (growcli/growth.py, docs/engine.md "Bend")
    bend: CurvatureRate | BendTensor = 0.0


NO_GROWTH = {"d1": 1.0, "d2": 1.0}


class Tropism(_Model):
    """A tracked tip's direction bias (growcli/tools/apex.py): towards ``direction`` (up: gravitropism;
    a light's direction: phototropism) by ``strength``, times ``decay`` per branch order, plus a
    per-tip ``wander`` towards a direction drawn from the run's seed and the tip's lineage."""

    direction: Direction = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    strength: Ratio = 0.0
    decay: UnitFloat = 1.0
    wander: Ratio = 0.0


class Spot(_Tool):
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
        return _omit_defaults(handler(self), self, frame=None, track=False, bend=0.0, tropism=None)

    @model_validator(mode="after")
    def _growth_or_bend(self):
        if "growth" not in self.model_fields_set and not bends(self.bend):
            raise _check("growth", "missing required key 'growth' (a spot needs growth, bend or both)")
        if self.tropism is not None and not self.track:
            raise _check("tropism", "a tropism steers a tracked tip: it needs track: true on this spot")
        return self


class Normalize(_Model):
    factor: Ratio = 1.0


class ArcOrAcross(_Model):
    """A curve laid round an apex (an ``arc`` of a circle) or, with ``across: true``, across it: a
    tool's ``around`` and a rule's ``spawn`` share this rule. A curve across has no arc, so giving
    both is refused, and the dump leaves ``arc`` out (it validates again). Subclasses declare
    ``arc`` and ``across`` themselves, in their own field order."""

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        out = _omit_defaults(handler(self), self, across=False)
        if self.across and isinstance(out, dict):
            out.pop("arc", None)
        return out

    @model_validator(mode="after")
    def _across(self):
        if self.across and "arc" in self.model_fields_set:
            raise _check("arc", "an arc is a part of the circle around the apex; a curve across it has none "
                         "(remove arc or across)")
        return self


class Around(ArcOrAcross):
    apex: Direction
    distance: Length
    arc: Annotated[float, Field(ge=MIN_ARC, le=360)] = 360.0
    heading: Angle = 0.0
    plane: Literal["normal", "vertical"] = "normal"
    # a half circle across the apex (its normal section along `heading`), not an arc around it
    across: bool = False


def _one_or_list(T, min_length: int = 1):
    """One value of type ``T`` or a list of them (errors name the field, or the list item)."""
    return Annotated[
        Union[Annotated[T, Tag(_tag("one"))],  # noqa: UP007 - tagged members
              Annotated[list[T], Field(min_length=min_length, max_length=4096), Tag(_tag("many"))]],
        Discriminator(lambda v: _tag("many") if isinstance(v, list) else _tag("one")),
    ]


#: a curve's expansion factor per unit time: one value, or a 1D texture along it (one per control point)
CurveRate = Factor
CurveRates = _one_or_list(CurveRate)


class Curve(_Tool):
    points: Annotated[list[Selector], Field(min_length=2)] | None = None
    around: Around | None = None
    closed: bool | None = None  # default: False for points, arc == 360 for around
    radius: Length
    kernel: Kernel = "gaussian"
    d_tangent: CurveRates = 1.0
    d_normal: CurveRates = 1.0
    normalize: Normalize | None = None
    intensity: Annotated[list[UnitFloat], Field(min_length=1)] | None = None
    time_offset: Annotated[list[SignedTime], Field(min_length=1)] | None = None
    pace: Annotated[list[Pace], Field(min_length=1)] | None = None
    # I(s) over the normalised local time s = (t − t0(u))·pace(u) in [0, 1] (growcli/tools/curves.py)
    profile: Annotated[list[UnitFloat], Field(min_length=1, max_length=4096)] | None = None

    @property
    def d_tangent_values(self) -> list[float]:
        """``d_tangent`` as a 1D texture (one value: a constant)."""
        return self.d_tangent if isinstance(self.d_tangent, list) else [self.d_tangent]

    @property
    def d_normal_values(self) -> list[float]:
        """``d_normal`` as a 1D texture (one value: a constant)."""
        return self.d_normal if isinstance(self.d_normal, list) else [self.d_normal]

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return _omit_defaults(handler(self), self, profile=None, bend=0.0)

    @model_validator(mode="after")
    def _shape(self):
        if (self.points is None) == (self.around is None):
            raise _check("", "a curve needs exactly one of: points, around")
        if self.profile is not None and self.pace is None:
            raise _check("profile", "a profile is a function of s = (t − time_offset)·pace: give pace (and time_offset, "
                         "default 0)")
        if self.normalize is not None and isinstance(self.d_tangent, list):
            raise _check("d_tangent", "normalize computes d_tangent from d_normal (remove d_tangent or normalize)")
        if self.around is not None and self.around.across:
            if self.closed:
                raise _check("closed", "a curve across an apex is open (remove closed)")
            self.closed = False
        elif self.around is not None:
            full = self.around.arc == 360
            if self.closed is not None and self.closed != full:
                raise _check(
                    "closed",
                    f"closed: {str(self.closed).lower()} contradicts around.arc {self.around.arc:g}"
                    " (an arc closes only at 360; remove closed)",
                )
            self.closed = full
        elif self.closed is None:
            self.closed = False
        return self


def _channel_shorthand(v: Any) -> Any:
    # `d1: r` is short for `d1: {channel: r}` (the value's default range)
    return {"channel": v} if isinstance(v, str) else v


class TextureChannel(_Model):
    channel: Literal[TEXTURE_CHANNELS]  # type: ignore[valid-type]
    # None: the value's default; each value's range is checked by TextureChannels
    range: Annotated[list[float], Field(min_length=2, max_length=2)] | None = None


TexChannel = Annotated[TextureChannel, BeforeValidator(_channel_shorthand)]


class TextureChannels(_Model):
    d1: TexChannel | None = None
    d2: TexChannel | None = None
    angle: TexChannel | None = None
    intensity: TexChannel | None = None
    time_offset: TexChannel | None = None  # a per-vertex t0 (needs a range: no default)
    pace: TexChannel | None = None  # a per-vertex pace (needs a range > 0)

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return _omit_defaults(handler(self), self, time_offset=None, pace=None)

    def mapped(self) -> tuple[str, ...]:
        """The values the channels paint, in :data:`PAINTED_VALUES` order."""
        return tuple(k for k in PAINTED_VALUES if getattr(self, k) is not None)

    @model_validator(mode="after")
    def _ranges(self):
        names = self.mapped()
        if not names:
            raise _check("", "a texture needs at least one of: d1, d2, angle, intensity, time_offset, pace")
        for k in ("time_offset", "pace"):
            ch = getattr(self, k)
            if ch is not None and ch.range is None:
                raise _check(k, f"a painted {k} needs a range (the values black and white map to), e.g. "
                             + ("[0, 2]" if k == "time_offset" else "[0.5, 2]"))
        ch = self.pace
        if ch is not None and min(ch.range) <= 0:
            raise _check("pace.range", f"got {ch.range} (expected paces > 0)")
        for k, q in (("time_offset", "signed time"), ("pace", "pace")):
            ch = getattr(self, k)
            for j, x in enumerate(ch.range if ch is not None else ()):
                _in_range(QUANTITIES[q], x, f"{k}.range.{j}")
        for k in ("d1", "d2"):
            ch = getattr(self, k)
            if ch is not None and ch.range is not None and min(ch.range) <= 0:
                raise _check(f"{k}.range", f"got {ch.range} (expected expansion factors > 0)")
            if ch is not None and ch.range is not None:
                for j, x in enumerate(ch.range):
                    _in_range(QUANTITIES["growth factor"], x, f"{k}.range.{j}")
        ch = self.angle
        if ch is not None and ch.range is not None:
            for j, x in enumerate(ch.range):
                _in_range(QUANTITIES["angle"], x, f"angle.range.{j}")
        ch = self.intensity
        if ch is not None and ch.range is not None and not all(0 <= x <= 1 for x in ch.range):
            raise _check("intensity.range", f"got {ch.range} (expected intensities in [0, 1])")
        return self


class Texture(ImageProjection):
    channels: TextureChannels


def _expression(v: Any) -> Any:
    # a number is a constant expression (handy with --set); the text is kept as written
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return repr(v)
    return v


def _in_range(q, value: float, field: str) -> None:
    """``value`` checked against quantity ``q``, reported at ``field`` (relative)."""
    try:
        q(value)
    except PydanticCustomError as e:
        raise _check(field, e.context["message"]) from None


def _literals(node: expr.Node):
    if node.kind == "num":
        yield node
    for a in node.args:
        yield from _literals(a)


def _parsed(v: str) -> str:
    try:
        ex = expr.parse(v)
    except expr.ExprError as e:
        raise _check("", e.oneline()) from None
    # 1e400 reads as infinity: it would pass every check that compares, then poison the solve
    for lit in _literals(ex.root):
        if not math.isfinite(lit.value):
            token = v[lit.col - 1:].split()[0][:20] if v[lit.col - 1:].strip() else _oneline(v, 40)
            raise _check("", f"the number {token!r} at column {lit.col} is not finite (expected a number of at most "
                             f"{sys.float_info.max:.3g} in size)")
    return v


Expression = Annotated[str, BeforeValidator(_expression), AfterValidator(_parsed)]
FIELD_VALUES = ("d1", "d2", "angle", "intensity", "time_offset", "pace")
# the range a constant field value is checked against (the tool value it replaces has that range)
_FIELD_QUANTITY = {"d1": "growth factor", "d2": "growth factor", "angle": "angle", "time_offset": "signed time",
                   "pace": "pace"}


class Procedural(_Model):
    """Per-vertex values as expressions of the material position, distance and time (growcli/procedural.py)."""

    d1: Expression | None = None
    d2: Expression | None = None
    angle: Expression | None = None
    intensity: Expression | None = None
    time_offset: Expression | None = None
    pace: Expression | None = None
    source: Selector | None = None  # where d (geodesic distance) is measured from
    center: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    axis: Direction = Field(default_factory=lambda: [0.0, 0.0, 1.0])

    def expressions(self) -> dict[str, str]:
        """The values given, ``{value: text}`` in :data:`FIELD_VALUES` order."""
        return {k: getattr(self, k) for k in FIELD_VALUES if getattr(self, k) is not None}

    @model_validator(mode="after")
    def _uses(self):
        given = self.expressions()
        if not given:
            raise _check("", f"a field needs at least one of: {', '.join(FIELD_VALUES)}")
        for k, text in given.items():
            ex = expr.parse(text)
            if "d" in ex.names and self.source is None:
                raise _check(k, "uses d, the geodesic distance from source, but there is no source"
                                " (add source: a selector, e.g. {apex: [0, 0, 1]})")
            if k in ("time_offset", "pace") and "t" in ex.names:
                raise _check(k, f"{k} may not depend on t (it sets when each vertex grows)")
            if ex.constant:  # the same everywhere: check its value now
                try:
                    value = float(expr.evaluate(ex, {}, 1)[0])
                except expr.ExprError as e:
                    raise _check(k, e.oneline()) from None
                if k in ("d1", "d2", "pace") and value <= 0:
                    raise _check(k, f"{_oneline(text, 40)!r} is {value:g} (expected > 0)")
                if k in _FIELD_QUANTITY:
                    q = QUANTITIES[_FIELD_QUANTITY[k]]
                    if not q.lo <= value <= q.hi:
                        raise _check(k, f"{_oneline(text, 40)!r} is {value:g} (expected {q.what} in [{q.lo:g}, {q.hi:g}])")
        return self


#: the values a painted point or curve may give, in the order they are reported
PAINTED_VALUES = ("d1", "d2", "angle", "intensity", "time_offset", "pace")
PaintRate = Factor
PaintAngle = Angle
PaintTime = SignedTime
PaintPace = Pace


def _painted(model, where_tensor: str = "") -> tuple[str, ...]:
    """Check and list the values a painted point or curve gives (a tensor is d1 and d2 together)."""
    if (model.d1 is None) != (model.d2 is None):
        raise _check("d2" if model.d2 is None else "d1", "d1 and d2 are painted together (give both)")
    if model.d1 is None and model.angle is not None:
        raise _check("angle", "an angle needs d1 and d2 (the tensor it orients)")
    tensor = ("d1", "d2", "angle") if model.d1 is not None else ()
    scalars = tuple(k for k in ("intensity", "time_offset", "pace") if getattr(model, k) is not None)
    if not tensor and not scalars:
        raise _check("", f"{where_tensor} needs at least one of: d1 and d2, intensity, time_offset, pace")
    return tensor + scalars


class PaintedPoint(_Model):
    """Values painted at one surface point, spread over the surface by :class:`Interpolate`."""

    at: Selector
    d1: PaintRate | None = None
    d2: PaintRate | None = None
    angle: PaintAngle | None = None  # degrees from the painted frame; 0 when d1, d2 are given without it
    intensity: UnitFloat | None = None
    time_offset: PaintTime | None = None  # when the vertex starts growing (a hot surface's t0)
    pace: PaintPace | None = None  # 1 / how long it grows

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return _omit_defaults(handler(self), self, time_offset=None, pace=None)

    @model_validator(mode="after")
    def _values(self):
        _painted(self, "a painted point")
        if self.d1 is not None and self.angle is None:
            self.angle = 0.0
        return self

    def painted(self) -> tuple[str, ...]:
        """The values this point paints, among :data:`PAINTED_VALUES`."""
        return _painted(self)


class PaintedCurve(_Model):
    """Values painted along a polyline through surface points (one value, or one per point, linear
    along arc length), spread over the surface by :class:`Interpolate` (growcli/painting.py)."""

    points: Annotated[list[Selector], Field(min_length=2, max_length=4096)]
    closed: bool = False
    d1: _one_or_list(PaintRate, 2) | None = None  # type: ignore[valid-type]
    d2: _one_or_list(PaintRate, 2) | None = None  # type: ignore[valid-type]
    angle: _one_or_list(PaintAngle, 2) | None = None  # type: ignore[valid-type]
    intensity: _one_or_list(UnitFloat, 2) | None = None  # type: ignore[valid-type]
    time_offset: _one_or_list(PaintTime, 2) | None = None  # type: ignore[valid-type]
    pace: _one_or_list(PaintPace, 2) | None = None  # type: ignore[valid-type]

    @model_validator(mode="after")
    def _values(self):
        for k in _painted(self, "a painted curve"):
            v = getattr(self, k)
            if isinstance(v, list) and len(v) != len(self.points):
                raise _check(k, f"{len(v)} values for {len(self.points)} points (give one value, or one per point)")
        if self.d1 is not None and self.angle is None:
            self.angle = 0.0
        return self

    def painted(self) -> tuple[str, ...]:
        return _painted(self)

    def per_point(self, k: str) -> list[float]:
        """Value ``k`` at each point."""
        v = getattr(self, k)
        return list(v) if isinstance(v, list) else [float(v)] * len(self.points)


class Interpolate(_Model):
    """Sparse painted values spread by harmonic (Laplace) interpolation (growcli/painting.py)."""

    points: Annotated[list[PaintedPoint], Field(min_length=1)] | None = None
    curves: Annotated[list[PaintedCurve], Field(min_length=1, max_length=256)] | None = None

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return _omit_defaults(handler(self), self, curves=None)

    @model_validator(mode="after")
    def _same_values(self):
        items = [(f"points.{i}", p) for i, p in enumerate(self.points or [])]
        items += [(f"curves.{i}", c) for i, c in enumerate(self.curves or [])]
        if not items:
            raise _check("", "interpolate needs painted points, curves, or both")
        where0, first = items[0][0], items[0][1].painted()
        for where, p in items[1:]:
            if p.painted() != first:
                raise _check(where, f"paints {', '.join(p.painted())} but {where0} paints {', '.join(first)} "
                             "(every point and curve paints the same values)")
        return self

    def painted(self) -> tuple[str, ...]:
        return (self.points or self.curves)[0].painted()


class Surface(_Tool):
    region: Region
    growth: TensorGrowth | None = None
    intensity: UnitFloat = 1.0
    time_offset: SignedTime = 0.0
    pace: Pace | None = None  # None: no end
    rigid: bool = False
    stiffness: StiffnessRatio = 1.0
    texture: Texture | None = None  # per-vertex values painted from an image (growcli/textures.py)
    field: Procedural | None = None  # per-vertex values from expressions (growcli/procedural.py)
    interpolate: Interpolate | None = None  # sparse painted values, spread by Laplace interpolation
    # None: `angle` from the recipe's +z projected into each tangent plane (growcli.growth.axis_frames,
    # the default painted frame); a direction: from that one projected instead
    frame: Direction | None = None

    @model_validator(mode="after")
    def _growth(self):
        if self.rigid and self.growth is not None:
            raise _check("growth", "a rigid surface does not grow (remove growth or rigid)")
        if self.rigid and self.texture is not None:
            raise _check("texture", "a rigid surface does not grow (remove texture or rigid)")
        if self.rigid and self.interpolate is not None:
            raise _check("interpolate", "a rigid surface does not grow (remove interpolate or rigid)")
        if self.rigid and self.field is not None:
            raise _check("field", "a rigid surface does not grow (remove field or rigid)")
        if self.rigid and bends(self.bend):
            raise _check("bend", "a rigid surface does not grow (remove bend or rigid)")
        mapped = () if self.texture is None else self.texture.channels.mapped()
        spread = () if self.interpolate is None else self.interpolate.painted()
        both = [k for k in mapped if k in spread]
        if both:
            raise _check("interpolate", f"the texture and interpolate both paint {', '.join(both)} (keep one source "
                         "per value)")
        computed = () if self.field is None else tuple(self.field.expressions())
        for k in computed:
            if k in mapped + spread:
                source = "the texture" if k in mapped else "interpolate"
                raise _check(f"field.{k}", f"{source} and field both paint {k} (keep one source per value)")
        painted = {"d1", "d2"} <= set(mapped + spread + computed)
        if not self.rigid and self.growth is None and not painted and not bends(self.bend):
            raise _check("growth", "missing required key 'growth' (a surface that is not rigid needs growth, "
                         "bend or both)")
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return _omit_defaults(handler(self), self, texture=None, interpolate=None, field=None, frame=None, bend=0.0)


class SpotTool(_Model):
    spot: Spot


class CurveTool(_Model):
    curve: Curve


class SurfaceTool(_Model):
    surface: Surface


# The tool kinds: recipe key -> (``tools`` list entry, tool body). A new kind adds its two models above
# and one line here (and its live kind in growcli/tools/registry.py).
TOOL_KINDS: dict[str, tuple[type[_Model], type[_Tool]]] = {
    "spot": (SpotTool, Spot),
    "curve": (CurveTool, Curve),
    "surface": (SurfaceTool, Surface),
}
_KIND_OF_ENTRY = {entry: kind for kind, (entry, _) in TOOL_KINDS.items()}
TOOL_KIND_OF_BODY = {body: kind for kind, (_, body) in TOOL_KINDS.items()}

Tool = _keyed([(kind, entry) for kind, (entry, _) in TOOL_KINDS.items()], what="tool")


def tool_body(entry: SpotTool | CurveTool | SurfaceTool) -> Spot | Curve | Surface:
    """The tool inside a ``tools`` entry."""
    return getattr(entry, tool_kind(entry))


def tool_kind(entry: SpotTool | CurveTool | SurfaceTool) -> str:
    return _KIND_OF_ENTRY[type(entry)]
