"""Schema: the mesh, material, time, solver, remesh, engine-level growth, selectors, regions and
activation sections (the tool models build on the last three).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import (
    create_model,
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)

from .blocks import (
    MESH_SUFFIXES,
    QUANTITIES,
    Angle,
    Coordinate,
    Direction,
    Factor,
    Index,
    Length,
    Pace,
    Modulus,
    NonNegPressure,
    Pressure,
    Ratio,
    Size3,
    TimeSpan,
    Tolerance,
    ForceTolerance,
    UnitFloat,
    Vec3,
    count,
    field_error,
    omit_defaults,
    keyed,
    StrictModel,
    one_of,
    tag_of,
)
from . import blocks as _blocks
from ..mechanics import objective as _engine
from ..mechanics import registry as _terms
from ..primitives import mesh_size
from ..paint.textures import image_problem
from .yamltree import describe

# --------------------------------------------------------------------------------------------
# Mesh
# --------------------------------------------------------------------------------------------

SHAPES = ("icosphere", "disc", "rectangle", "cylinder", "triangle")


class PrimitiveMesh(StrictModel):
    shape: str  # narrowed to a Literal by each shape; declared here so it is dumped first
    edge: Length = Field(description="target edge length of the initial mesh")

    def _extents(self) -> dict[str, float]:
        """The sizes ``edge`` may not exceed (the limits of growcli.primitives)."""
        raise NotImplementedError

    def vertex_count(self) -> int:
        """The initial mesh's vertex count (exact, computed without building it)."""
        sizes = self.model_dump(exclude={"shape", "edge"})
        return mesh_size(self.shape, self.edge, **sizes)[0]

    @model_validator(mode="after")
    def _edge_fits(self):
        for what, size in self._extents().items():
            if self.edge > size:
                raise field_error(
                    "edge",
                    f"edge {self.edge:g} is larger than the {self.shape}'s {what} ({size:g}) (expected edge <= {what})",
                )
        return self


class Icosphere(PrimitiveMesh):
    shape: Literal["icosphere"]
    radius: Length = 1.0

    def _extents(self):
        return {"diameter": 2 * self.radius}


class Disc(PrimitiveMesh):
    shape: Literal["disc"]
    radius: Length = 1.0

    def _extents(self):
        return {"diameter": 2 * self.radius}


class Rectangle(PrimitiveMesh):
    shape: Literal["rectangle"]
    width: Length = 1.0
    height: Length = 1.0

    def _extents(self):
        return {"smaller side": min(self.width, self.height)}


class Cylinder(PrimitiveMesh):
    """An open tube along +z from z=0 to z=height."""

    shape: Literal["cylinder"]
    radius: Length = 1.0
    height: Length = 1.0

    def _extents(self):
        return {"height": self.height, "diameter": 2 * self.radius}


class Triangle(PrimitiveMesh):
    """An equilateral triangle of side ``size``."""

    shape: Literal["triangle"]
    size: Length = 1.0

    def _extents(self):
        return {"size": self.size}


def _is_file(p: Path, what: str) -> bool:
    """``p.is_file()``, with a path the system cannot even look up (a name too long, a loop of
    links) reported at the field, errno and path named."""
    try:
        return p.is_file()
    except OSError as e:
        from ..exitcodes import system_fault

        raise field_error("", f"{what}: {system_fault(e)}") from None


def _recipe_file(v: Any, info: ValidationInfo) -> Path:
    """A file named in a recipe, resolved against the recipe's folder (not checked to exist)."""
    if not isinstance(v, str) or not v:
        raise field_error("", f"got {describe(v)} (expected a file path)")
    p = Path((info.context or {}).get("base_dir", ".")) / v
    try:
        return p.resolve()
    except RuntimeError:  # what Python before 3.13 raises for a symlink loop
        raise field_error("", f"cannot resolve {str(p)!r}: a symlink loop") from None
    except OSError as e:
        raise field_error("", f"cannot resolve {str(p)!r}: {e.strerror or e}") from None


class FileMesh(StrictModel):
    file: Path = Field(description="mesh file, relative to the recipe's folder")
    edge: Length

    @field_validator("file", mode="before")
    @classmethod
    def _resolve(cls, v: Any, info: ValidationInfo) -> Path:
        p = _recipe_file(v, info)
        if p.suffix.lower() not in MESH_SUFFIXES:
            suffix = p.suffix or "(no suffix)"
            raise field_error("", f"unsupported mesh format {suffix!r} (expected one of: {', '.join(MESH_SUFFIXES)})")
        if not _is_file(p, "mesh file"):
            raise field_error("", f"mesh file not found: {p}")
        return p


class _UnknownShape(StrictModel):
    # Chosen when `shape` is present but not a known shape: reports just that, at mesh.shape.
    model_config = ConfigDict(extra="allow", strict=True)
    shape: Literal[SHAPES]  # type: ignore[valid-type]


def _pick_mesh(v: Any) -> str | None:
    if isinstance(v, BaseModel):  # serialising
        return tag_of(getattr(v, "shape", "file"))
    if not isinstance(v, dict):
        return tag_of("icosphere")
    if "shape" in v and "file" in v:
        return None
    if "shape" in v:
        return tag_of(v["shape"]) if v["shape"] in SHAPES else tag_of("shape")
    return tag_of("file") if "file" in v else None


Mesh = Annotated[
    Union[  # noqa: UP007 - tagged members
        Annotated[Icosphere, Tag(tag_of("icosphere"))],
        Annotated[Disc, Tag(tag_of("disc"))],
        Annotated[Rectangle, Tag(tag_of("rectangle"))],
        Annotated[Cylinder, Tag(tag_of("cylinder"))],
        Annotated[Triangle, Tag(tag_of("triangle"))],
        Annotated[FileMesh, Tag(tag_of("file"))],
        Annotated[_UnknownShape, Tag(tag_of("shape"))],
    ],
    Discriminator(
        _pick_mesh,
        custom_error_type=one_of("mesh", ["shape", "file"]),
        custom_error_message="expected exactly one of: shape, file",
    ),
]
OPEN_SHAPES = ("disc", "rectangle", "cylinder", "triangle")

# --------------------------------------------------------------------------------------------
# Material, time, solver, remesh, engine-level growth
# --------------------------------------------------------------------------------------------


class Plasticity(StrictModel):
    threshold: Ratio
    rate: UnitFloat


def block_model(dc: type) -> type[StrictModel]:
    """The recipe model of an energy term's block (growcli/mechanics/term.py): one field per field
    of the engine dataclass ``dc``, typed by the name in its ``metadata["recipe"]`` (a type of
    growcli/schema/blocks.py), with the dataclass's default. The engine owns the block; the recipe
    only reads it."""
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(dc):
        kind = getattr(_blocks, f.metadata.get("recipe", ""), None)
        if kind is None:
            raise TypeError(f"{dc.__name__}.{f.name}: metadata['recipe'] must name a type of growcli/schema/blocks.py")
        if f.default is dataclasses.MISSING:
            fields[f.name] = (kind, ...)
        elif isinstance(f.default, tuple):  # a vector: a list in the recipe
            fields[f.name] = (kind, Field(default_factory=lambda d=f.default: list(d)))
        else:
            fields[f.name] = (kind, f.default)
    return create_model(dc.__name__, __base__=StrictModel, __doc__=dc.__doc__, __module__=__name__, **fields)


def engine_block(dc: type, model: StrictModel):
    """The engine dataclass ``dc`` of a validated block model (lists become tuples)."""
    return dc(**{f.name: tuple(v) if isinstance(v := getattr(model, f.name), list) else v
                 for f in dataclasses.fields(dc)})


#: the terms' recipe blocks, ``material.<key>``: ``{key: (engine dataclass, recipe model)}``
BLOCKS = {key: (dc, block_model(dc)) for key, dc in _terms.blocks().items()}
_D = _engine.Material()  # the engine's defaults, which the schema's are


class _Material(StrictModel):
    """The fields of ``material`` besides the terms' blocks (:data:`BLOCKS`, added by :data:`Material`)."""

    young: Modulus = _D.young
    poisson: Annotated[float, Field(ge=0, lt=0.5)] = _D.poisson
    thickness: Length = _D.thickness
    bending: Literal[_engine.BENDING_FORMS] = _D.bending  # type: ignore[valid-type]
    pressure: Pressure = _D.pressure
    pressure_mode: Literal[_engine.PRESSURE_MODES] = _D.pressure_mode  # type: ignore[valid-type]
    compression_pressure: NonNegPressure = _D.compression_pressure
    plasticity: Plasticity | None = None
    curvature_plasticity: UnitFloat = 0.0

    @model_validator(mode="after")
    def _loads(self):
        # A pressure beyond the Young's modulus strains a shell by more than its radius over its
        # thickness: past any material, and a solve that cannot move (it stalls on its first step).
        for k in ("pressure", "compression_pressure"):
            p = getattr(self, k)
            if abs(p) > self.young:
                raise field_error(k, f"got {p:g}, more than young = {self.young:g} in size (expected |{k}| <= young)")
        gravity = getattr(self, "gravity", None)
        if gravity is not None and gravity.weight > self.young:  # the same bound, for the same reason
            raise field_error("gravity.weight", f"got {gravity.weight:g}, more than young = {self.young:g} "
                                           "(expected weight <= young)")
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return omit_defaults(handler(self), self, **{key: None for key in BLOCKS})

    def engine(self) -> _engine.Material:
        """The engine's material (the terms' blocks as their engine dataclasses)."""
        return _engine.Material(
            young=self.young, poisson=self.poisson, thickness=self.thickness, bending=self.bending,
            pressure=self.pressure, pressure_mode=self.pressure_mode, compression_pressure=self.compression_pressure,
            blocks={key: engine_block(dc, getattr(self, key)) for key, (dc, _) in BLOCKS.items()
                    if getattr(self, key) is not None})


#: ``material``: :class:`_Material` and one optional field per term block, ``material.<key>``
Material = create_model("Material", __base__=_Material, __module__=__name__,
                        **{key: (model | None, None) for key, (_, model) in BLOCKS.items()})


class FramesEvery(StrictModel):
    every: TimeSpan


class FramesCount(StrictModel):
    count: count(1, 1_000_000)


Frames = keyed([("every", FramesEvery), ("count", FramesCount)], what="frames")

STEP_TOL = 1e-9
MAX_STEPS = 1_000_000  # each step is a full solve: more is a typo, and would not fit in memory as frame lists


def _whole(x: float) -> int | None:
    """``x`` as an int if it is one up to rounding noise."""
    n = round(x)
    return n if abs(x - n) <= STEP_TOL * max(1.0, abs(x)) else None


class Time(StrictModel):
    duration: TimeSpan
    step: TimeSpan
    frames: Frames | None = None  # default: one frame at the end

    @model_validator(mode="after")
    def _steps(self):
        # Frame times on the step grid keep the time loop in integer steps: a resumed run and an
        # uninterrupted one write frames at exactly the same steps.
        if self.step > self.duration:
            raise field_error(
                "step", f"step {self.step:g} is longer than duration {self.duration:g} (expected step <= duration)"
            )
        n = _whole(self.duration / self.step)
        if n is None:
            raise field_error(
                "step",
                f"duration {self.duration:g} is not a whole number of steps of {self.step:g}"
                " (expected duration / step to be an integer)",
            )
        if n > MAX_STEPS:
            raise field_error("step", f"duration / step is {n:,} steps, more than {MAX_STEPS:,} (expected a larger step)")
        if self.frames is None:
            self.frames = FramesEvery(every=self.duration)
        if isinstance(self.frames, FramesEvery):
            every = self.frames.every
            if every > self.duration * (1 + STEP_TOL):
                raise field_error(
                    "frames.every",
                    f"every {every:g} is longer than duration {self.duration:g} (expected every <= duration)",
                )
            if _whole(every / self.step) is None:
                raise field_error(
                    "frames.every",
                    f"every {every:g} is not a whole number of steps of {self.step:g}"
                    " (expected a multiple of time.step)",
                )
        elif self.frames.count > n:
            raise field_error(
                "frames.count",
                f"count {self.frames.count} is more than the {n} steps (expected count <= duration / step)",
            )
        return self

    @property
    def n_steps(self) -> int:
        """Number of growth steps, ``duration / step``."""
        return round(self.duration / self.step)

    def frame_steps(self) -> tuple[int, ...]:
        """Step numbers (1-based, after that step) at which frames 1, 2, … are written."""
        n = self.n_steps
        if isinstance(self.frames, FramesCount):
            c = self.frames.count
            return tuple((2 * k * n + c) // (2 * c) for k in range(1, c + 1))  # nearest step, exact
        m = round(self.frames.every / self.step)
        return tuple(range(m, n + 1, m))

    def frame_times(self) -> tuple[float, ...]:
        return tuple(s * self.step for s in self.frame_steps())


class Solver(StrictModel):
    method: Literal["lbfgs", "ncg", "lbfgs_newton"] = "lbfgs"
    tolerance: Tolerance = 1e-9
    force_tolerance: ForceTolerance = 1e-6
    max_iterations: count(1, 1_000_000) = 5000
    substeps: count(1, 1000) = 4
    perturbation: UnitFloat = 1e-6


class AdaptiveRemesh(StrictModel):
    """A target edge length per vertex (growcli/remeshing/sizing.py): ``remesh.edge`` where flat and still, down
    to ``min_edge`` where curved (each edge turns the normal by at most ``turning``) or growing fast."""

    min_edge: Length
    turning: Annotated[float, Field(gt=0, le=90)] = 15.0  # degrees
    grading: Annotated[float, Field(gt=1, le=10)] = 1.5
    growth_rate: Pace | None = None
    until_buckled: bool = False  # the growth term only where the surface is still flat


class Remesh(StrictModel):
    enabled: bool = True
    edge: Length | None = None  # default: mesh.edge
    # Split above split_ratio·edge, collapse below collapse_ratio·edge; 1 in between keeps the
    # target inside the accepted band (so split_ratio > collapse_ratio always holds).
    split_ratio: Annotated[float, Field(gt=1, le=10)] = 4 / 3
    # 0.6, not Botsch & Kobbelt's 0.8: the halves of a split edge (2/3 h) must not be collapse
    # candidates, or splits and collapses undo each other and every collapse strains the rest state.
    collapse_ratio: Annotated[float, Field(gt=0, lt=1)] = 0.6
    every: count(1, 1_000_000) = 1
    adaptive: AdaptiveRemesh | None = None  # None: uniform, every edge near `edge`


class UniformGrowth(StrictModel):
    uniform: Factor


class TensorGrowth(StrictModel):
    d1: Factor
    d2: Factor
    angle: Angle = 0.0


class GlobalTensorGrowth(TensorGrowth):
    """The recipe-wide anisotropic ``growth``: ``angle`` from its ``frame`` axis projected into each
    tangent plane (None: the default painted frame, ``+z`` projected)."""

    frame: Direction | None = None

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return omit_defaults(handler(self), self, frame=None)


Growth = keyed(
    [("uniform", UniformGrowth), (("d1", "d2", "angle"), GlobalTensorGrowth)], default=GlobalTensorGrowth,
    what="growth",
)

# --------------------------------------------------------------------------------------------
# Selectors and regions
# --------------------------------------------------------------------------------------------


class PointSel(StrictModel):
    point: Vec3


class ApexSel(StrictModel):
    apex: Direction


class VertexSel(StrictModel):
    vertex: Index


_SELECTORS = [("point", PointSel), ("apex", ApexSel), ("vertex", VertexSel)]
Selector = keyed(_SELECTORS, what="selector")


class AllRegion(StrictModel):
    all: bool

    @model_validator(mode="after")
    def _true(self):
        if not self.all:
            raise field_error("all", "all: false selects nothing (expected true)")
        return self


class BoundaryBand(StrictModel):
    within: Length


class BoundaryRegion(StrictModel):
    boundary: BoundaryBand


class HeightBand(StrictModel):
    axis: Direction = [0.0, 0.0, 1.0]
    min: Coordinate | None = None
    max: Coordinate | None = None

    @model_validator(mode="after")
    def _order(self):
        if self.min is None and self.max is None:
            raise field_error("", "a height band needs min, max or both")
        if self.min is not None and self.max is not None and self.min >= self.max:
            raise field_error("max", f"max {self.max:g} is not above min {self.min:g} (expected min < max)")
        return self


class HeightRegion(StrictModel):
    height: HeightBand


class SectorBand(StrictModel):
    axis: Direction = [0.0, 0.0, 1.0]
    center: Angle = 0.0
    width: Annotated[float, Field(gt=0, le=360)]
    repeat: count(1, 360) = 1


class SectorRegion(StrictModel):
    sector: SectorBand


class Ball(StrictModel):
    center: Vec3
    radius: Length


class SphereRegion(StrictModel):
    sphere: Ball


class Box(StrictModel):
    center: Vec3
    size: Size3


class BoxRegion(StrictModel):
    box: Box


class VerticesRegion(StrictModel):
    vertices: Annotated[list[Index], Field(min_length=1)]


class Near(StrictModel):
    at: Selector
    radius: Length


class NearRegion(StrictModel):
    near: Near


TEXTURE_CHANNELS = ("r", "g", "b", "a")


def _size2(v: Any) -> Any:
    # one number: the same size along both texture directions
    return [v, v] if isinstance(v, (int, float)) and not isinstance(v, bool) else v


def _pair_positive(v: list[float]) -> list[float]:
    if min(v) <= 0:
        raise field_error("", f"got {v} (expected sizes > 0)")
    return v


class ImageProjection(StrictModel):
    """An image and how surface points find their texel: shared by textures and mask regions
    (growcli/paint/textures.py)."""

    file: Path = Field(description="image file, relative to the recipe's folder")
    projection: Literal["planar", "cylindrical", "spherical", "uv"] = "planar"
    axis: Direction = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    center: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    size: Annotated[
        list[float], BeforeValidator(_size2), Field(min_length=2, max_length=2), AfterValidator(_pair_positive),
        AfterValidator(lambda v: [QUANTITIES["length"](x) for x in v]),
    ] = Field(default_factory=lambda: [1.0, 1.0])
    offset: Annotated[list[Coordinate], Field(min_length=2, max_length=2)] = Field(default_factory=lambda: [0.0, 0.0])
    wrap: Literal["repeat", "clamp"] = "repeat"

    @field_validator("file", mode="before")
    @classmethod
    def _resolve(cls, v: Any, info: ValidationInfo) -> Path:
        p = _recipe_file(v, info)
        if not _is_file(p, "texture file"):
            raise field_error("", f"texture file not found: {p}")
        problem = image_problem(p)  # the header only: a decompression bomb is refused unread
        if problem is not None:
            raise field_error("", problem)
        return p


class MaskImage(ImageProjection):
    channel: Literal[TEXTURE_CHANNELS] = "r"  # type: ignore[valid-type]
    threshold: UnitFloat | None = None  # None: a soft mask (the channel value); else 1 where value >= threshold


class MaskRegion(StrictModel):
    mask: MaskImage


_REGIONS = [
    ("all", AllRegion),
    ("boundary", BoundaryRegion),
    ("height", HeightRegion),
    ("sector", SectorRegion),
    ("sphere", SphereRegion),
    ("box", BoxRegion),
    ("vertices", VerticesRegion),
    ("near", NearRegion),
    ("mask", MaskRegion),
]
Region = keyed(_REGIONS, what="region")
Select = keyed(_SELECTORS + _REGIONS, what="selection")

