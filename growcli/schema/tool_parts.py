"""Schema: what the tool kinds' recipe models are made of (activation, bend, curves' ``around``,
painted values, textures, expressions) and ``ToolBody``, the base of every tool body.

Each kind declares its body model in its own module (``growcli/tools/spots.py`` ``Spot``, ...);
``growcli/recipe/tool_schema.py`` assembles the ``tools:`` list from the kind registry.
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
    Length,
    Name,
    Pace,
    Ratio,
    SignedTime,
    TimeSpan,
    UnitFloat,
    Vec3,
    field_error,
    omit_defaults,
    keyed,
    tag_of,
    StrictModel,
)
from .yamltree import oneline
from .sections import TEXTURE_CHANNELS, ImageProjection, Selector

# --------------------------------------------------------------------------------------------
# Tools
# --------------------------------------------------------------------------------------------


class Window(StrictModel):
    start: Instant = 0.0
    duration: TimeSpan | None = None  # None: until the end of the run


class Keys(StrictModel):
    keys: Annotated[list[Annotated[list[float], Field(min_length=2, max_length=2)]], Field(min_length=1)]
    interpolation: Literal["linear", "smooth", "step"] = "linear"

    @model_validator(mode="after")
    def _keys(self):
        for i, (t, v) in enumerate(self.keys):
            if t < 0:
                raise field_error(f"keys.{i}", f"time {t:g} is negative (expected >= 0)")
            if t > MAX_TIME:
                raise field_error(f"keys.{i}", f"time {t:g} is past {MAX_TIME:g} (expected a time in [0, {MAX_TIME:g}])")
            if not 0 <= v <= 1:
                raise field_error(f"keys.{i}", f"intensity {v:g} is outside [0, 1]")
            if i and t <= self.keys[i - 1][0]:
                before = self.keys[i - 1][0]
                raise field_error(f"keys.{i}", f"time {t:g} does not come after {before:g} (expected increasing times)")
        return self


Activation = keyed([("keys", Keys), (("start", "duration"), Window)], default=Window, what="activation")


class BendTensor(StrictModel):
    """An anisotropic ``bend``: rates of normal curvature along the first principal direction of the
    tool's growth frame (the direction ``d1`` grows along) and across it (growcli/growth.py
    ``bend_tensor``)."""

    along: CurvatureRate = 0.0
    across: CurvatureRate = 0.0


def bends(bend: float | BendTensor) -> bool:
    """Whether a tool's ``bend`` is not zero."""
    return bool(bend.along or bend.across) if isinstance(bend, BendTensor) else bend != 0


class ToolBody(StrictModel):
    """What every tool body has: its name, whether it starts enabled, its activation and its bend."""

    name: Name
    enabled: bool = True  # a disabled tool waits for a `start` event
    activation: Activation = Field(default_factory=Window)
    # a number: rate of the rest mean curvature H̄ (1/length per time unit), the same in every
    # direction; {along, across}: rates of normal curvature in the tool's frame. Weighted like the
    # tool's growth; sign as H̄'s: > 0 convex on the normal side (growcli/growth.py, docs/engine.md "Bend")
    bend: CurvatureRate | BendTensor = 0.0


NO_GROWTH = {"d1": 1.0, "d2": 1.0}


class Normalize(StrictModel):
    factor: Ratio = 1.0


class ArcOrAcross(StrictModel):
    """A curve laid round an apex (an ``arc`` of a circle) or, with ``across: true``, across it: a
    tool's ``around`` and a rule's ``spawn`` share this rule. A curve across has no arc, so giving
    both is refused, and the dump leaves ``arc`` out (it validates again). Subclasses declare
    ``arc`` and ``across`` themselves, in their own field order."""

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        out = omit_defaults(handler(self), self, across=False)
        if self.across and isinstance(out, dict):
            out.pop("arc", None)
        return out

    @model_validator(mode="after")
    def _across(self):
        if self.across and "arc" in self.model_fields_set:
            raise field_error("arc", "an arc is a part of the circle around the apex; a curve across it has none "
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
        Union[Annotated[T, Tag(tag_of("one"))],  # noqa: UP007 - tagged members
              Annotated[list[T], Field(min_length=min_length, max_length=4096), Tag(tag_of("many"))]],
        Discriminator(lambda v: tag_of("many") if isinstance(v, list) else tag_of("one")),
    ]


#: a curve's expansion factor per unit time: one value, or a 1D texture along it (one per control point)
CurveRate = Factor
CurveRates = _one_or_list(CurveRate)


def _channel_shorthand(v: Any) -> Any:
    # `d1: r` is short for `d1: {channel: r}` (the value's default range)
    return {"channel": v} if isinstance(v, str) else v


class TextureChannel(StrictModel):
    channel: Literal[TEXTURE_CHANNELS]  # type: ignore[valid-type]
    # None: the value's default; each value's range is checked by TextureChannels
    range: Annotated[list[float], Field(min_length=2, max_length=2)] | None = None


TexChannel = Annotated[TextureChannel, BeforeValidator(_channel_shorthand)]


class TextureChannels(StrictModel):
    d1: TexChannel | None = None
    d2: TexChannel | None = None
    angle: TexChannel | None = None
    intensity: TexChannel | None = None
    time_offset: TexChannel | None = None  # a per-vertex t0 (needs a range: no default)
    pace: TexChannel | None = None  # a per-vertex pace (needs a range > 0)

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return omit_defaults(handler(self), self, time_offset=None, pace=None)

    def mapped(self) -> tuple[str, ...]:
        """The values the channels paint, in :data:`PAINTED_VALUES` order."""
        return tuple(k for k in PAINTED_VALUES if getattr(self, k) is not None)

    @model_validator(mode="after")
    def _ranges(self):
        names = self.mapped()
        if not names:
            raise field_error("", "a texture needs at least one of: d1, d2, angle, intensity, time_offset, pace")
        for k in ("time_offset", "pace"):
            ch = getattr(self, k)
            if ch is not None and ch.range is None:
                raise field_error(k, f"a painted {k} needs a range (the values black and white map to), e.g. "
                             + ("[0, 2]" if k == "time_offset" else "[0.5, 2]"))
        ch = self.pace
        if ch is not None and min(ch.range) <= 0:
            raise field_error("pace.range", f"got {ch.range} (expected paces > 0)")
        for k, q in (("time_offset", "signed time"), ("pace", "pace")):
            ch = getattr(self, k)
            for j, x in enumerate(ch.range if ch is not None else ()):
                _in_range(QUANTITIES[q], x, f"{k}.range.{j}")
        for k in ("d1", "d2"):
            ch = getattr(self, k)
            if ch is not None and ch.range is not None and min(ch.range) <= 0:
                raise field_error(f"{k}.range", f"got {ch.range} (expected expansion factors > 0)")
            if ch is not None and ch.range is not None:
                for j, x in enumerate(ch.range):
                    _in_range(QUANTITIES["growth factor"], x, f"{k}.range.{j}")
        ch = self.angle
        if ch is not None and ch.range is not None:
            for j, x in enumerate(ch.range):
                _in_range(QUANTITIES["angle"], x, f"angle.range.{j}")
        ch = self.intensity
        if ch is not None and ch.range is not None and not all(0 <= x <= 1 for x in ch.range):
            raise field_error("intensity.range", f"got {ch.range} (expected intensities in [0, 1])")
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
        raise field_error(field, e.context["message"]) from None


def _literals(node: expr.Node):
    if node.kind == "num":
        yield node
    for a in node.args:
        yield from _literals(a)


def _parsed(v: str) -> str:
    try:
        ex = expr.parse(v)
    except expr.ExprError as e:
        raise field_error("", e.oneline()) from None
    # 1e400 reads as infinity: it would pass every check that compares, then poison the solve
    for lit in _literals(ex.root):
        if not math.isfinite(lit.value):
            token = v[lit.col - 1:].split()[0][:20] if v[lit.col - 1:].strip() else oneline(v, 40)
            raise field_error("", f"the number {token!r} at column {lit.col} is not finite (expected a number of at most "
                             f"{sys.float_info.max:.3g} in size)")
    return v


Expression = Annotated[str, BeforeValidator(_expression), AfterValidator(_parsed)]
FIELD_VALUES = ("d1", "d2", "angle", "intensity", "time_offset", "pace")
# the range a constant field value is checked against (the tool value it replaces has that range)
_FIELD_QUANTITY = {"d1": "growth factor", "d2": "growth factor", "angle": "angle", "time_offset": "signed time",
                   "pace": "pace"}


class Procedural(StrictModel):
    """Per-vertex values as expressions of the material position, distance and time (growcli/paint/procedural.py)."""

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
            raise field_error("", f"a field needs at least one of: {', '.join(FIELD_VALUES)}")
        for k, text in given.items():
            ex = expr.parse(text)
            if "d" in ex.names and self.source is None:
                raise field_error(k, "uses d, the geodesic distance from source, but there is no source"
                                " (add source: a selector, e.g. {apex: [0, 0, 1]})")
            if k in ("time_offset", "pace") and "t" in ex.names:
                raise field_error(k, f"{k} may not depend on t (it sets when each vertex grows)")
            if ex.constant:  # the same everywhere: check its value now
                try:
                    value = float(expr.evaluate(ex, {}, 1)[0])
                except expr.ExprError as e:
                    raise field_error(k, e.oneline()) from None
                if k in ("d1", "d2", "pace") and value <= 0:
                    raise field_error(k, f"{oneline(text, 40)!r} is {value:g} (expected > 0)")
                if k in _FIELD_QUANTITY:
                    q = QUANTITIES[_FIELD_QUANTITY[k]]
                    if not q.lo <= value <= q.hi:
                        raise field_error(k, f"{oneline(text, 40)!r} is {value:g} (expected {q.what} in [{q.lo:g}, {q.hi:g}])")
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
        raise field_error("d2" if model.d2 is None else "d1", "d1 and d2 are painted together (give both)")
    if model.d1 is None and model.angle is not None:
        raise field_error("angle", "an angle needs d1 and d2 (the tensor it orients)")
    tensor = ("d1", "d2", "angle") if model.d1 is not None else ()
    scalars = tuple(k for k in ("intensity", "time_offset", "pace") if getattr(model, k) is not None)
    if not tensor and not scalars:
        raise field_error("", f"{where_tensor} needs at least one of: d1 and d2, intensity, time_offset, pace")
    return tensor + scalars


class PaintedPoint(StrictModel):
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
        return omit_defaults(handler(self), self, time_offset=None, pace=None)

    @model_validator(mode="after")
    def _values(self):
        _painted(self, "a painted point")
        if self.d1 is not None and self.angle is None:
            self.angle = 0.0
        return self

    def painted(self) -> tuple[str, ...]:
        """The values this point paints, among :data:`PAINTED_VALUES`."""
        return _painted(self)


class PaintedCurve(StrictModel):
    """Values painted along a polyline through surface points (one value, or one per point, linear
    along arc length), spread over the surface by :class:`Interpolate` (growcli/paint/painting.py)."""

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
                raise field_error(k, f"{len(v)} values for {len(self.points)} points (give one value, or one per point)")
        if self.d1 is not None and self.angle is None:
            self.angle = 0.0
        return self

    def painted(self) -> tuple[str, ...]:
        return _painted(self)

    def per_point(self, k: str) -> list[float]:
        """Value ``k`` at each point."""
        v = getattr(self, k)
        return list(v) if isinstance(v, list) else [float(v)] * len(self.points)


class Interpolate(StrictModel):
    """Sparse painted values spread by harmonic (Laplace) interpolation (growcli/paint/painting.py)."""

    points: Annotated[list[PaintedPoint], Field(min_length=1)] | None = None
    curves: Annotated[list[PaintedCurve], Field(min_length=1, max_length=256)] | None = None

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return omit_defaults(handler(self), self, curves=None)

    @model_validator(mode="after")
    def _same_values(self):
        items = [(f"points.{i}", p) for i, p in enumerate(self.points or [])]
        items += [(f"curves.{i}", c) for i, c in enumerate(self.curves or [])]
        if not items:
            raise field_error("", "interpolate needs painted points, curves, or both")
        where0, first = items[0][0], items[0][1].painted()
        for where, p in items[1:]:
            if p.painted() != first:
                raise field_error(where, f"paints {', '.join(p.painted())} but {where0} paints {', '.join(first)} "
                             "(every point and curve paints the same values)")
        return self

    def painted(self) -> tuple[str, ...]:
        return (self.points or self.curves)[0].painted()
