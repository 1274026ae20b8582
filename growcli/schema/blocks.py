"""Schema building blocks: constrained scalar types, key-picked unions and the strict base model.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    StringConstraints,
    Tag,
)
from pydantic_core import PydanticCustomError

from .yamltree import describe

# --------------------------------------------------------------------------------------------
# Schema building blocks
# --------------------------------------------------------------------------------------------

NAME_PATTERN = r"^[A-Za-z0-9_.-]+$"
MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off", ".glb", ".gltf")

Name = Annotated[str, StringConstraints(pattern=NAME_PATTERN)]
UnitFloat = Annotated[float, Field(ge=0, le=1)]
#: the tools' falloff kernels (growcli/tools/kernels.py computes them, from this list)
KERNELS = ("gaussian", "smooth", "linear", "constant")
Kernel = Literal[KERNELS]  # type: ignore[valid-type]


def omit_defaults(out: Any, model: BaseModel, **defaults: Any) -> Any:
    """A model's dump without the optional keys still at their given defaults: keys added after
    recipes were first resolved stay out of resolved recipes (and manifests) that do not use them."""
    if isinstance(out, dict):
        for key, default in defaults.items():
            if getattr(model, key) == default:
                out.pop(key, None)
    return out


def field_error(field: str, message: str) -> PydanticCustomError:
    """A relation between fields of one model, reported at ``field`` (dotted, relative)."""
    return PydanticCustomError("check", "{message}", {"field": field, "message": message})


def _vec3(v: list[float]) -> list[float]:
    if len(v) != 3:
        raise field_error("", f"got {len(v)} numbers (expected 3: [x, y, z])")
    return v


def _nonzero(v: list[float]) -> list[float]:
    if not any(v):
        raise field_error("", "got [0, 0, 0] (expected a non-zero direction)")
    return v


def _positive3(v: list[float]) -> list[float]:
    if min(v) <= 0:
        raise field_error("", f"got {v} (expected three sizes > 0)")
    return v


def _run_stem(v: str) -> str:
    # The run's folder, its files and its set-aside copy are named after it, so it must be a plain
    # file stem: "." or ".." would resolve to -o itself or its parent, and "x.previous" is where the
    # earlier run of "x" is kept.
    if v.startswith(".") or v.endswith(".previous") or len(v) > RUN_NAME_MAX:
        raise field_error("", f"got {describe(v)} (expected a file stem of at most {RUN_NAME_MAX} characters "
                         "that does not start with '.' nor end in '.previous')")
    return v


RUN_NAME_MAX = 64
RunName = Annotated[Name, AfterValidator(_run_stem)]


# --------------------------------------------------------------------------------------------
# Physical ranges: every number of a recipe is in a finite, documented range (docs/recipes.md,
# "Ranges"), so what validates is something the engine can compute with. growcli has no units,
# but float64 does: a length of 1e-320 is a denormal that makes the stiffness exactly singular,
# a point at 1e300 squares to infinity. Lengths and positions are bounded by one scene extent.
# --------------------------------------------------------------------------------------------

SCENE_EXTENT = 1e4  # model units: every coordinate within ±SCENE_EXTENT, every length at most it
MIN_LENGTH = 1e-6  # model units: 10 decades below the extent, float64 keeps ~6 digits in every strain
MAX_TIME = 1e6  # recipe time units
MIN_TIME = 1e-6
MAX_INDEX = 10**9  # vertex numbers (beyond any mesh limits.max_vertices allows)
MIN_ARC = 0.1  # degrees: an arc's control points must not coincide


@dataclass(frozen=True)
class Quantity:
    """A kind of number and its range ``[lo, hi]`` (the rows of docs/recipes.md, "Ranges")."""

    name: str  # the row's name
    what: str  # in messages: "a length"
    lo: float
    hi: float
    unit: str = ""

    def __call__(self, v: float) -> float:
        if not self.lo <= v <= self.hi:
            unit = f" {self.unit}" if self.unit else ""
            raise field_error("", f"got {describe(v)} (expected {self.what} in [{self.lo:g}, {self.hi:g}]{unit})")
        return v

    def type(self, **sign: float) -> Any:
        """The float type of this quantity; ``sign`` (``gt=0``, ``ge=0``) keeps the plainer
        message for a value of the wrong sign."""
        return Annotated[float, Field(**sign), AfterValidator(self)] if sign else Annotated[float, AfterValidator(self)]


QUANTITIES: dict[str, Quantity] = {q.name: q for q in (
    Quantity("length", "a length", MIN_LENGTH, SCENE_EXTENT, "model units"),
    Quantity("coordinate", "a coordinate", -SCENE_EXTENT, SCENE_EXTENT, "model units"),
    Quantity("time", "a time", 0.0, MAX_TIME, "time units"),
    Quantity("signed time", "a time offset", -MAX_TIME, MAX_TIME, "time units"),
    Quantity("time span", "a time span", MIN_TIME, MAX_TIME, "time units"),
    Quantity("pace", "a pace", 1 / MAX_TIME, 1 / MIN_TIME, "per time unit"),
    Quantity("growth factor", "a growth factor", 1e-3, 1e3, "per time unit"),
    Quantity("angle", "an angle", -3600.0, 3600.0, "degrees"),
    # up to the curvature of a circle of radius MIN_LENGTH per time unit (1 / 1e-6, written exactly)
    Quantity("curvature rate", "a curvature rate", -1e6, 1e6, "per length per time unit"),
    Quantity("modulus", "a modulus", 1e-9, 1e12, "force per area"),
    Quantity("pressure", "a pressure", -1e12, 1e12, "force per area"),
    Quantity("stiffness ratio", "a stiffness ratio", 1e-6, 1e6),
    Quantity("tolerance", "a tolerance", 1e-16, 1.0),
    Quantity("force tolerance", "a force tolerance", 1e-16, 1e3),
    Quantity("ratio", "a ratio", 0.0, 1e3),
    Quantity("weight", "a weight", 1e-6, 1e6),
    Quantity("bound", "a bound", -1e9, 1e9),
    Quantity("seconds", "a number of seconds", 1e-3, 1e7, "seconds"),
    Quantity("scale", "a scale", 1e-9, 1e9, "metres per model unit"),
)}

Length = QUANTITIES["length"].type(gt=0)
Coordinate = QUANTITIES["coordinate"].type()
Instant = QUANTITIES["time"].type(ge=0)
SignedTime = QUANTITIES["signed time"].type()
TimeSpan = QUANTITIES["time span"].type(gt=0)
Pace = QUANTITIES["pace"].type(gt=0)
Factor = QUANTITIES["growth factor"].type(gt=0)
Angle = QUANTITIES["angle"].type()
CurvatureRate = QUANTITIES["curvature rate"].type()
Modulus = QUANTITIES["modulus"].type(gt=0)
Pressure = QUANTITIES["pressure"].type()
NonNegPressure = QUANTITIES["pressure"].type(ge=0)
PositivePressure = QUANTITIES["pressure"].type(gt=0)
StiffnessRatio = QUANTITIES["stiffness ratio"].type(gt=0)
Tolerance = QUANTITIES["tolerance"].type(gt=0)
ForceTolerance = QUANTITIES["force tolerance"].type(gt=0)
Ratio = QUANTITIES["ratio"].type(ge=0)
Weight = QUANTITIES["weight"].type(gt=0)
BoundValue = QUANTITIES["bound"].type()
Seconds = QUANTITIES["seconds"].type(gt=0)
@dataclass(frozen=True)
class Meaning:
    """What a bounded number is, with its range, in ``Annotated`` metadata: a value out of range is
    told this instead of the bare bound (growcli/recipe/messages.py)."""

    text: str


#: A share of something, in (0, 1): ``output.lod``'s fractions of the face count.
FaceFraction = Annotated[float, Field(gt=0, lt=1), Meaning("a fraction of the face count, in (0, 1)")]

Scale = QUANTITIES["scale"].type(gt=0)
Index = Annotated[int, Field(ge=0, le=MAX_INDEX)]


def count(lo: int, hi: int) -> Any:
    """An integer in ``[lo, hi]``."""
    return Annotated[int, Field(ge=lo, le=hi)]


def _direction(v: list[float]) -> list[float]:
    # its squared norm must neither underflow (a zero direction) nor overflow
    if max(abs(x) for x in v) < MIN_LENGTH:
        raise field_error("", f"got {v} (expected a direction with a component of at least {MIN_LENGTH:g} in size)")
    return v


Vec3 = Annotated[list[Coordinate], AfterValidator(_vec3)]
Direction = Annotated[list[Coordinate], AfterValidator(_vec3), AfterValidator(_nonzero), AfterValidator(_direction)]
Size3 = Annotated[list[float], AfterValidator(_vec3), AfterValidator(_positive3),
                  AfterValidator(lambda v: [QUANTITIES["length"](x) for x in v])]


TAGS: set[str] = set()  # union tags, stripped from pydantic locs to give user paths


def tag_of(key: str) -> str:
    t = f"<{key}>"
    TAGS.add(t)
    return t


# Error type of each union (no error context: it would make the type unhashable) -> its choices.
ONE_OF: dict[str, list[str]] = {}


def one_of(what: str, labels: list[str]) -> str:
    ONE_OF[f"one_of_{what}"] = labels
    return f"one_of_{what}"


def keyed(choices: Sequence[tuple[str | tuple[str, ...], type]], default: type | None = None, what: str = "") -> Any:
    """A union picked by which key a mapping has: ``choices`` pairs the trigger key(s) with the
    model. Exactly one choice's keys may appear; with none, ``default`` is used if given. Errors
    come from the chosen model only, so they name the user's keys rather than every branch."""
    triggers: dict[str, str] = {}
    by_type: dict[type, str] = {}
    members = []
    labels = []
    for keys, model in choices:
        keys = (keys,) if isinstance(keys, str) else keys
        tag = tag_of(keys[0])
        for k in keys:
            triggers[k] = tag
        labels.append("/".join(keys))
        by_type[model] = tag
        members.append(Annotated[model, Tag(tag)])
    default_tag = by_type.get(default)
    first_tag = next(iter(by_type.values()))

    def pick(v: Any) -> str | None:
        if isinstance(v, BaseModel):  # serialising
            return by_type.get(type(v))
        if not isinstance(v, dict):
            return first_tag  # the model reports "expected a mapping"
        found = {triggers[k] for k in v if k in triggers}
        if len(found) == 1:
            return found.pop()
        return default_tag if not found else None

    return Annotated[
        Union[tuple(members)],  # noqa: UP007 - a runtime-built union
        Discriminator(
            pick,
            custom_error_type=one_of(what, labels),
            custom_error_message="expected exactly one of: " + ", ".join(labels),
        ),
    ]


class StrictModel(BaseModel):
    # Strict: a quoted "1" is not a number and 1.0 is not an int; an int is still accepted where a
    # float is expected. Not frozen, so the defaults that depend on other sections can be filled.
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


