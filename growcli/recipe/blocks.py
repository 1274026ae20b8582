"""Schema building blocks: constrained scalar types, key-picked unions and the strict base model.
"""

from __future__ import annotations

from collections.abc import Sequence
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

from .yamltree import _describe

# --------------------------------------------------------------------------------------------
# Schema building blocks
# --------------------------------------------------------------------------------------------

NAME_PATTERN = r"^[A-Za-z0-9_.-]+$"
MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off", ".glb", ".gltf")

Name = Annotated[str, StringConstraints(pattern=NAME_PATTERN)]
PosFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]
UnitFloat = Annotated[float, Field(ge=0, le=1)]
PosInt = Annotated[int, Field(ge=1)]
Kernel = Literal["gaussian", "smooth", "linear", "constant"]


def _omit_defaults(out: Any, model: BaseModel, **defaults: Any) -> Any:
    """A model's dump without the optional keys still at their given defaults: keys added after
    recipes were first resolved stay out of resolved recipes (and manifests) that do not use them."""
    if isinstance(out, dict):
        for key, default in defaults.items():
            if getattr(model, key) == default:
                out.pop(key, None)
    return out


def _check(field: str, message: str) -> PydanticCustomError:
    """A relation between fields of one model, reported at ``field`` (dotted, relative)."""
    return PydanticCustomError("check", "{message}", {"field": field, "message": message})


def _vec3(v: list[float]) -> list[float]:
    if len(v) != 3:
        raise _check("", f"got {len(v)} numbers (expected 3: [x, y, z])")
    return v


def _nonzero(v: list[float]) -> list[float]:
    if not any(v):
        raise _check("", "got [0, 0, 0] (expected a non-zero direction)")
    return v


def _positive3(v: list[float]) -> list[float]:
    if min(v) <= 0:
        raise _check("", f"got {v} (expected three sizes > 0)")
    return v


def _run_stem(v: str) -> str:
    # The run's folder, its files and its set-aside copy are named after it, so it must be a plain
    # file stem: "." or ".." would resolve to -o itself or its parent, and "x.previous" is where the
    # earlier run of "x" is kept.
    if v.startswith(".") or v.endswith(".previous") or len(v) > RUN_NAME_MAX:
        raise _check("", f"got {_describe(v)} (expected a file stem of at most {RUN_NAME_MAX} characters "
                         "that does not start with '.' nor end in '.previous')")
    return v


RUN_NAME_MAX = 64
RunName = Annotated[Name, AfterValidator(_run_stem)]
Vec3 = Annotated[list[float], AfterValidator(_vec3)]
Direction = Annotated[list[float], AfterValidator(_vec3), AfterValidator(_nonzero)]
Size3 = Annotated[list[float], AfterValidator(_vec3), AfterValidator(_positive3)]


_TAGS: set[str] = set()  # union tags, stripped from pydantic locs to give user paths


def _tag(key: str) -> str:
    t = f"<{key}>"
    _TAGS.add(t)
    return t


# Error type of each union (no error context: it would make the type unhashable) -> its choices.
_ONE_OF: dict[str, list[str]] = {}


def _one_of(what: str, labels: list[str]) -> str:
    _ONE_OF[f"one_of_{what}"] = labels
    return f"one_of_{what}"


def _keyed(choices: Sequence[tuple[str | tuple[str, ...], type]], default: type | None = None, what: str = "") -> Any:
    """A union picked by which key a mapping has: ``choices`` pairs the trigger key(s) with the
    model. Exactly one choice's keys may appear; with none, ``default`` is used if given. Errors
    come from the chosen model only, so they name the user's keys rather than every branch."""
    triggers: dict[str, str] = {}
    by_type: dict[type, str] = {}
    members = []
    labels = []
    for keys, model in choices:
        keys = (keys,) if isinstance(keys, str) else keys
        tag = _tag(keys[0])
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
            custom_error_type=_one_of(what, labels),
            custom_error_message="expected exactly one of: " + ", ".join(labels),
        ),
    ]


class _Model(BaseModel):
    # Strict: a quoted "1" is not a number and 1.0 is not an int; an int is still accepted where a
    # float is expected. Not frozen, so the defaults that depend on other sections can be filled.
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


