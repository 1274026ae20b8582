"""Schema: constraints, colliders, contact, events, limits, output, rules and the whole
:class:`Recipe`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import (
    Discriminator,
    Field,
    PrivateAttr,
    Tag,
    model_serializer,
    model_validator,
)

from ..schema.blocks import (
    Angle,
    BoundValue,
    Direction,
    FaceFraction,
    Factor,
    Instant,
    Kernel,
    MIN_ARC,
    SCENE_EXTENT,
    Length,
    Name,
    RunName,
    Scale,
    Seconds,
    StiffnessRatio,
    TimeSpan,
    Vec3,
    Weight,
    count,
    field_error,
    keyed,
    StrictModel,
    omit_defaults,
    one_of,
    tag_of,
)
from ..fields import OUTPUT_ATTRIBUTES
from ..output.meshfile import ATTRIBUTE_FORMATS, FORMATS, IMAGE_FORMATS, FileInfo
from ..schema.sections import (
    Ball,
    Box,
    Growth,
    HeightBand,
    Material,
    Mesh,
    Remesh,
    Select,
    Solver,
    TensorGrowth,
    Time,
    PrimitiveMesh,
)
from ..schema.tool_parts import ArcOrAcross, Normalize
from ..tools import registry
from . import tool_schema
from .tool_schema import Tool, tool_body

# --------------------------------------------------------------------------------------------
# Constraints, colliders, contact, events, limits, output
# --------------------------------------------------------------------------------------------


class Pin(StrictModel):
    select: Select


class PlaneAttach(StrictModel):
    select: Select
    normal: Direction


class LineAttach(StrictModel):
    select: Select
    direction: Direction


class PinConstraint(StrictModel):
    pin: Pin


class PlaneConstraint(StrictModel):
    plane: PlaneAttach


class LineConstraint(StrictModel):
    line: LineAttach


Constraint = keyed([("pin", PinConstraint), ("plane", PlaneConstraint), ("line", LineConstraint)], what="constraint")


class HalfSpace(StrictModel):
    point: Vec3
    normal: Direction


class Capsule(StrictModel):
    a: Vec3
    b: Vec3
    radius: Length

    @model_validator(mode="after")
    def _has_an_axis(self):
        if self.a == self.b:  # the collider's axis direction would be 0/0 (use a sphere)
            raise field_error("b", f"b is a ({self.a}): a capsule needs two distinct end points (a sphere has one)")
        return self


class PlaneCollider(StrictModel):
    plane: HalfSpace


class SphereCollider(StrictModel):
    sphere: Ball


class BoxCollider(StrictModel):
    box: Box


class CapsuleCollider(StrictModel):
    capsule: Capsule


Collider = keyed(
    [("plane", PlaneCollider), ("sphere", SphereCollider), ("box", BoxCollider), ("capsule", CapsuleCollider)],
    what="collider",
)


MAX_RINGS = 64  # contact.rings; limits.max_ring_entries bounds their cost on the actual mesh
MAX_SPLIT = 16  # children of one split
MAX_RULE_DEPTH = 64
MAX_RULE_TOOLS = 256
MAX_VERTICES = 100_000_000


class Contact(StrictModel):
    """Self-contact: folds repel instead of passing through each other."""

    enabled: bool = False
    distance: Length | None = None  # default: half of mesh.edge
    stiffness: StiffnessRatio = 10.0  # relative to young · thickness / edge
    rings: count(0, MAX_RINGS) = 3


class Split(StrictModel):
    tool: Name
    into: count(2, MAX_SPLIT)
    spread: Length


class ToolRef(StrictModel):
    tool: Name


class SplitEvent(StrictModel):
    at: Instant
    split: Split
    action: ClassVar[str] = "split"  # the event's key (not a field)


class StopEvent(StrictModel):
    at: Instant
    stop: ToolRef
    action: ClassVar[str] = "stop"


class StartEvent(StrictModel):
    at: Instant
    start: ToolRef
    action: ClassVar[str] = "start"


Event = keyed([("split", SplitEvent), ("stop", StopEvent), ("start", StartEvent)], what="event")


def event_action(ev: SplitEvent | StopEvent | StartEvent) -> str:
    return ev.action


def ring_entries(n_vertices: int, rings: int) -> int:
    """The work of building self-contact's table of near neighbours (each vertex with every vertex
    within ``rings`` edges of it), in entries made over the ``rings`` expansions: a ``j``-ring holds
    ``1 + 3 j (j + 1)`` vertices on a regular triangle mesh, at most ``n_vertices``. Measured on a
    36,002-vertex icosphere: the last table within 0.2 % of its estimate at k = 3 and 8, 24 bytes
    per entry of it at the peak, 0.08 µs per entry made."""
    return n_vertices * (1 + sum(min(n_vertices, 1 + 3 * j * (j + 1)) for j in range(1, rings + 1)))


RING_ENTRIES = 50_000_000  # default limits.max_ring_entries: about 4 s and at most 1.2 GB to build


class Limits(StrictModel):
    max_vertices: count(1, MAX_VERTICES) = 200_000
    max_seconds: Seconds = 3600.0
    # a frame whose mesh self-intersects: a warning (status done_with_warnings), accepted, or a failure
    intersections: Literal["warn", "allow", "fail"] = "warn"
    max_ring_entries: count(1, 50 * RING_ENTRIES) = RING_ENTRIES  # self-contact's neighbour table (ring_entries)

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        return omit_defaults(handler(self), self, max_ring_entries=RING_ENTRIES)




class Preview(StrictModel):
    enabled: bool = True
    format: Literal[IMAGE_FORMATS] = "png"  # type: ignore[valid-type]
    size: Annotated[int, Field(ge=16, le=8192)] = 512
    every_frame: bool = False


def _pick_preview(v: Any) -> str | None:
    if isinstance(v, bool):
        return tag_of("bool")
    return tag_of("preview") if isinstance(v, (dict, Preview)) else None


class Output(StrictModel):
    formats: Annotated[list[Literal[FORMATS]], Field(min_length=1)] = ["ply"]  # type: ignore[valid-type]
    attributes: list[Literal[OUTPUT_ATTRIBUTES]] = []  # type: ignore[valid-type]
    # kept faces: the LOD builder keeps at least one
    lod: list[FaceFraction] = []
    lod_names: Literal["engine", "percent"] = "engine"  # NAME_LOD1.glb (+ NAME.lodgroup.glb) or NAME.lod25pct.glb
    final_only: bool = False  # the final asset only: no frames/, the checkpoint removed at success
    pivot: Literal["base", "centroid", "origin"] | None = None  # None: base with rules, origin otherwise
    # metres per recipe length unit (docs/manifest.md, "Axes and units"): GLB is scaled to metres,
    # USD records it as metersPerUnit, the other formats as a comment
    meters_per_unit: Scale = FileInfo.meters_per_unit
    preview: Annotated[
        Union[Annotated[bool, Tag(tag_of("bool"))], Annotated[Preview, Tag(tag_of("preview"))]],  # noqa: UP007 - tagged members
        Discriminator(
            _pick_preview,
            custom_error_type=one_of("preview", []),
            custom_error_message="expected true, false or a mapping",
        ),
    ] = Field(default_factory=lambda: Preview(enabled=False))

    @model_validator(mode="after")
    def _lists(self):
        if isinstance(self.preview, bool):  # shorthand: `preview: true` is `preview: {}`
            self.preview = Preview(enabled=self.preview)
        for name in ("formats", "attributes", "lod"):
            items = getattr(self, name)
            for j, x in enumerate(items):
                if x in items[:j]:
                    raise field_error(f"{name}.{j}", f"{x!r} is listed twice (expected each value once)")
        if self.attributes and not set(self.formats) & set(ATTRIBUTE_FORMATS):
            raise field_error(
                "attributes",
                f"attributes are written only to {' and '.join(ATTRIBUTE_FORMATS)}"
                f" (formats has {', '.join(self.formats)})",
            )
        return self


# --------------------------------------------------------------------------------------------
# Rules (issue 5): L-system-like productions acting on spots; semantics in growcli/rules.py
# --------------------------------------------------------------------------------------------


class Bounds(StrictModel):
    """A condition ``min <= value <= max`` (either side optional, not both)."""

    min: BoundValue | None = None
    max: BoundValue | None = None

    @model_validator(mode="after")
    def _order(self):
        if self.min is None and self.max is None:
            raise field_error("", "a condition needs min, max or both")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise field_error("max", f"max {self.max:g} is below min {self.min:g} (expected min <= max)")
        return self


class RuleSplit(StrictModel):
    into: count(1, MAX_SPLIT)
    angle: Annotated[float, Field(gt=0, le=180)] | None = None  # None: 360 / into, evenly around
    spread: Length
    divergence: Angle | None = None  # None: a random phase from the tool's stream
    keep: bool = False  # the spot stays and the children are laterals beside it

    @model_validator(mode="after")
    def _fits(self):
        if self.into < 2 and not self.keep:
            raise field_error("into", "a split into 1 only moves the spot (expected into >= 2, or keep: true for a "
                                 "lateral branch)")
        if self.angle is not None and self.angle * self.into > 360 * (1 + 1e-9):
            raise field_error("angle", f"{self.into} children {self.angle:g} deg apart go past a full turn"
                                  f" (expected angle <= {360 / self.into:g})")
        return self


class RuleSpawn(ArcOrAcross):
    name: Name = "leaf"
    distance: Length
    arc: Annotated[float, Field(ge=MIN_ARC, le=360)] = 180.0
    heading: Angle = 0.0
    divergence: Angle = 0.0
    plane: Literal["normal", "vertical"] = "normal"
    # the small curve across the apex (its normal section along the heading), not an arc around it
    across: bool = False
    radius: Length
    kernel: Kernel = "gaussian"
    d_tangent: Factor = 1.0
    d_normal: Factor = 1.0
    normalize: Normalize | None = None
    duration: TimeSpan | None = None  # None: the leaf curve grows until the end of the run


class RuleSet(StrictModel):
    growth: TensorGrowth | None = None
    radius: Length | None = None
    twist: Angle | None = None
    symbol: Name | None = None

    @model_validator(mode="after")
    def _some(self):
        if self.growth is None and self.radius is None and self.twist is None and self.symbol is None:
            raise field_error("", "set needs at least one of: growth, radius, twist, symbol")
        return self


class LeafCount(StrictModel):
    """How many blades one leaf production makes on a spot: drawn per spot in ``[min, max]``
    (growcli/rules.py ``leaf_count``)."""

    min: count(0, 10_000)
    max: count(0, 10_000)

    @model_validator(mode="after")
    def _order(self):
        if self.min > self.max:
            raise field_error("max", f"max {self.max} is below min {self.min} (expected min <= max)")
        return self


BladeTriangles = count(50, 5000)  # named here: RuleLeaf's own ``count`` field shadows the function


class RuleLeaf(StrictModel):
    """A leaf blade (growcli/tools/leaves.py): a thin sheet beside the apex, tied to the stem, that grows."""

    name: Name = "leaf"
    distance: Length  # geodesic distance from the apex to the blade's stem anchor
    heading: Angle = 0.0  # offset from the spot's heading (degrees)
    jitter: Annotated[float, Field(ge=0, le=180)] = 0.0  # random heading offset in [-jitter, jitter]
    divergence: Angle = 0.0  # the spot's heading turns by this after each leaf (137.5: spiral)
    angle: Annotated[float, Field(gt=0, le=150)] = 55.0  # between the stem axis and the blade
    length: Length  # of the blade when it appears
    width: Length
    gap: Length | None = None  # base row off the stem surface; default: the contact distance
    petiole: Annotated[float, Field(ge=0, le=SCENE_EXTENT)] = 0.0  # length of a narrow stalk between stem and blade
    droop: Annotated[float, Field(ge=-90, le=90)] = 0.0  # degrees the midline arches down, base to tip
    growth: Factor = 1.5  # isotropic length factor per unit time
    duration: TimeSpan | None = None  # None: the blade grows until the end of the run
    count: LeafCount | None = None  # None: no cap; else the production stops after that many blades per spot
    triangles: BladeTriangles | None = None  # about this many triangles at every size (None: at the remesh edge)
    margin: Factor = 1.0  # extra length factor per unit time at the margin, over growth (> 1 ruffles it)
    margin_from: TimeSpan | None = None  # after this long only the margin grows (None: lamina and margin together)
    rib: StiffnessRatio = 1.0  # Young's modulus multiplier on the midrib (a stiffer vein the lamina buckles round)
    thickness: Length | None = None  # the blade's own thickness (None: material.thickness)


MAX_PETALS = 24
MAX_CURL = 40.0  # 1/length per unit time: a petal 0.1 long rolls two turns in a unit at 40


class Span(StrictModel):
    """A knob drawn per flower, uniform in ``[min, max]`` (growcli/rules.py ``flower_draws``); a plain
    number ``x`` is ``{min: x, max: x}``."""

    min: Annotated[float, Field(ge=-SCENE_EXTENT, le=SCENE_EXTENT)]  # each knob checks its own range too
    max: Annotated[float, Field(ge=-SCENE_EXTENT, le=SCENE_EXTENT)]

    @model_validator(mode="before")
    @classmethod
    def _number(cls, v):
        return {"min": v, "max": v} if isinstance(v, (int, float)) and not isinstance(v, bool) else v

    @model_validator(mode="after")
    def _order(self):
        if self.min > self.max:
            raise field_error("max", f"max {self.max:g} is below min {self.min:g} (expected min <= max)")
        return self


class PetalCount(LeafCount):
    """How many petals a flower has: drawn per flower in ``[min, max]``, 1 to 24."""

    min: count(1, MAX_PETALS)
    max: count(1, MAX_PETALS)



def _span_within(name: str, v: Span, lo: float, hi: float, lo_open: bool = False):
    for x in (v.min, v.max):
        if x < lo or x > hi or (lo_open and x <= lo):
            raise field_error(name, f"{x:g} is out of range (expected {'>' if lo_open else '>='} {lo:g} and "
                                    f"<= {hi:g})")


class RuleFlower(StrictModel):
    """A flower that ends the tip (growcli/tools/petals.py): a whorl of petals round the apex, each a
    blade (growcli/tools/leaves.py) with an obovate outline and a rest curvature along it."""

    name: Name = "petal"
    petals: PetalCount  # how many, drawn per flower
    distance: Length  # geodesic distance from the apex to each petal's anchor (the receptacle's radius)
    heading: Angle = 0.0  # the first petal's offset from the spot's heading; the others evenly round
    angle: Annotated[float, Field(gt=0, le=150)] = 40.0  # between the stem axis and a petal at birth
    length: Span  # of a petal when it appears (a number, or {min, max}: drawn per flower)
    width: Length
    claw: Annotated[float, Field(ge=0, le=SCENE_EXTENT)] = 0.0  # a narrow stalk between receptacle and petal
    outline: Literal["obovate", "lanceolate"] = "obovate"
    curl: Span = Span(min=0.0, max=0.0)  # rest-curvature rate along the petal (1/length per unit time; > 0 out and back)
    gap: Length | None = None  # base row off the stem surface; default: the contact distance
    growth: Factor = 1.5  # isotropic length factor per unit time
    duration: TimeSpan | None = None  # of the growth and the curl; None: to the end of the run
    triangles: BladeTriangles | None = None
    margin: Factor = 1.0
    rib: StiffnessRatio = 1.0
    thickness: Length | None = None

    @model_validator(mode="after")
    def _ranges(self):
        _span_within("length", self.length, 0.0, SCENE_EXTENT, lo_open=True)
        _span_within("curl", self.curl, -MAX_CURL, MAX_CURL)
        return self


RULE_ACTIONS = ("split", "spawn", "stop", "set", "leaf", "flower")


class Production(StrictModel):
    match: Name
    age: Bounds | None = None
    time: Bounds | None = None
    depth: Bounds | None = None
    height: HeightBand | None = None
    tools: Bounds | None = None
    clearance: Bounds | None = None  # distance from the anchor to the nearest other enabled spot's
    descendants: Bounds | None = None  # enabled spots made by this one's splits (apical dominance)
    weight: Weight = 1.0
    split: RuleSplit | None = None
    spawn: RuleSpawn | None = None
    leaf: RuleLeaf | None = None
    flower: RuleFlower | None = None
    stop: Literal[True] | None = None
    set: RuleSet | None = None

    @model_validator(mode="after")
    def _one_action(self):
        given = [a for a in RULE_ACTIONS if getattr(self, a) is not None]
        if len(given) != 1:
            has = f" (has: {', '.join(given)})" if given else ""
            raise field_error("", f"a production needs exactly one action: {', '.join(RULE_ACTIONS)}{has}")
        return self

    @property
    def action(self) -> str:
        return next(a for a in RULE_ACTIONS if getattr(self, a) is not None)


class RuleLimits(StrictModel):
    max_depth: count(0, MAX_RULE_DEPTH) = 6
    max_tools: count(1, MAX_RULE_TOOLS) = 64
    on_limit: Literal["stop", "prune"] = "stop"


class Rules(StrictModel):
    limits: RuleLimits = Field(default_factory=RuleLimits)
    productions: Annotated[list[Production], Field(min_length=1)]



MIN_EDGES_PER_WAVELENGTH = 4  # a sine sampled by fewer edges aliases onto the lattice


class Recipe(StrictModel):
    """A validated recipe. Built by :func:`load_recipe`, which also sets ``source`` and
    ``sha256``; :meth:`resolved` gives every value with defaults filled in."""

    name: RunName
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    description: str | None = None
    mesh: Mesh
    material: Material = Field(default_factory=Material)
    time: Time
    solver: Solver = Field(default_factory=Solver)
    remesh: Remesh = Field(default_factory=Remesh)
    growth: Growth | None = None
    tools: list[Tool] = []
    constraints: list[Constraint] = []
    colliders: list[Collider] = []
    contact: Contact = Field(default_factory=Contact)
    events: list[Event] = []
    rules: Rules | None = None
    limits: Limits = Field(default_factory=Limits)
    output: Output = Field(default_factory=Output)

    _source: Path | None = PrivateAttr(default=None)
    _sha256: str | None = PrivateAttr(default=None)
    _overrides: tuple[str, ...] = PrivateAttr(default=())

    @model_validator(mode="after")
    def _mesh_within_budget(self):
        # Refused before anything is built: an edge far below the shape's size would allocate
        # gigabytes in the primitive builder before the per-step vertex budget could see it.
        if isinstance(self.mesh, PrimitiveMesh):
            n, cap = self.mesh.vertex_count(), self.limits.max_vertices
            if n > cap:
                raise field_error("mesh.edge", f"edge {self.mesh.edge:g} makes {n:,} vertices on this {self.mesh.shape}, "
                                          f"over limits.max_vertices = {cap:,} (raise it, e.g. --set limits.max_vertices={n})")
            c, cap = self.contact, self.limits.max_ring_entries
            if c.enabled and ring_entries(n, c.rings) > cap:
                e = ring_entries(n, c.rings)
                raise field_error("contact.rings", f"{c.rings} rings on the initial {n:,} vertices take about {e:,} "
                                              f"contact neighbour entries to build, over limits.max_ring_entries = {cap:,} "
                                              f"(fewer rings, a coarser mesh, or --set limits.max_ring_entries={e})")
        return self

    @model_validator(mode="after")
    def _lods_keep_a_mesh(self):
        # A share that leaves no triangles of the initial mesh is refused here, not after the run.
        from ..output.meshfile import lod_problem
        from ..primitives import mesh_size

        if isinstance(self.mesh, PrimitiveMesh):
            faces = mesh_size(self.mesh.shape, self.mesh.edge, **self.mesh.model_dump(exclude={"shape", "edge"}))[1]
            for j, ratio in enumerate(self.output.lod):
                problem = lod_problem(ratio, faces)
                if problem:
                    raise field_error(f"output.lod.{j}", f"on the initial {self.mesh.shape}: {problem}")
        return self

    @model_validator(mode="after")
    def _blades_within_budget(self):
        # A blade is a mesh too: one that could never fit is refused here, not by the memory it fills.
        from ..primitives import blade_size

        edge, cap = self.remesh.edge or self.mesh.edge, self.limits.max_vertices
        for i, p in enumerate(self.rules.productions if self.rules is not None else []):
            if p.leaf is None:
                continue
            n = (p.leaf.triangles + 2 if p.leaf.triangles is not None  # a triangulated disc: V <= F + 2
                 else blade_size(p.leaf.length, p.leaf.width, edge, p.leaf.petiole))
            if n > cap:
                raise field_error(f"rules.productions.{i}.leaf.length",
                             f"a blade of {p.leaf.length:g} x {p.leaf.width:g} at edge {edge:g} takes up to {n:,} "
                             f"vertices, over limits.max_vertices = {cap:,} (a smaller blade or a coarser remesh.edge)")
        return self

    @model_validator(mode="after")
    def _defaults(self):
        if self.remesh.edge is None:
            self.remesh.edge = self.mesh.edge
        if (ad := self.remesh.adaptive) is not None and ad.min_edge > self.remesh.edge:
            raise field_error("remesh.adaptive.min_edge",
                         f"{ad.min_edge:g} is above remesh.edge = {self.remesh.edge:g} (the coarsest, flat size)")
        if self.contact.distance is None:
            self.contact.distance = 0.5 * self.mesh.edge
        if self.output.pivot is None:  # a grown plant stands on its base; anything else stays where it grew
            self.output.pivot = "base" if self.rules is not None else "origin"
        return self

    @model_validator(mode="after")
    def _wavelength_resolved(self):
        # A wrinkle shorter than a few edges is not on the mesh: the bed would select lattice noise.
        f, edge = self.material.foundation, max(self.mesh.edge, self.remesh.edge or 0.0)
        if f is not None and f.wavelength < MIN_EDGES_PER_WAVELENGTH * edge:
            raise field_error("material.foundation.wavelength",
                         f"got {f.wavelength:g}, under {MIN_EDGES_PER_WAVELENGTH} edges of {edge:g} (expected a wavelength "
                         f"of at least {MIN_EDGES_PER_WAVELENGTH * edge:g}, or a finer mesh.edge)")
        return self

    @model_validator(mode="after")
    def _weight_held(self):
        # Under a weight a body that nothing holds falls for ever: refused rather than solved to the cap.
        g = self.material.gravity
        # A solid collider may be what the body rests on or hangs over (where it is, against the
        # body, is not checked); a plane holds only against a weight that pushes into it.
        if g is None or any(not isinstance(c, PlaneCollider) for c in self.colliders):
            return self
        from ..mechanics.gravity import line_blocks, unheld_part

        blocked: list = [c.plane.normal for c in self.colliders
                         if sum(a * b for a, b in zip(g.direction, c.plane.normal)) < 0]
        for c in self.constraints:
            if isinstance(c, PinConstraint):
                return self
            blocked += [c.plane.normal] if isinstance(c, PlaneConstraint) else line_blocks(c.line.direction)
        if self.material.foundation is not None:
            blocked.append(self.material.foundation.normal)
        free = unheld_part(g.direction, blocked)
        if float(free @ free) > 1e-12:
            raise field_error("material.gravity", "nothing holds the body against its weight: it would fall along "
                         f"{[round(float(x), 3) for x in free]} for ever (expected a pin, a collider to rest on, "
                         "or plane/line constraints, a foundation or a plane collider that block the weight's direction)")
        return self

    @property
    def source(self) -> Path | None:
        """The recipe file this was loaded from."""
        return self._source

    @property
    def sha256(self) -> str | None:
        """SHA-256 of the recipe file's bytes (overrides not included: see ``overrides``)."""
        return self._sha256

    @property
    def overrides(self) -> tuple[str, ...]:
        """The ``--set`` overrides applied, in order (``--seed N`` appears as ``seed=N``)."""
        return self._overrides

    def resolved(self) -> dict[str, Any]:
        """Every parameter, defaults filled in, as JSON-ready data (for the manifest). It
        validates back to an equal recipe."""
        return self.model_dump(mode="json")

    def tool_names(self) -> list[str]:
        return [tool_body(t).name for t in self.tools]


def use_tool_kinds() -> None:
    """Assemble the ``tools:`` list again from the kind registry (:data:`~growcli.recipe.tool_schema.TOOL_KINDS`
    and the ``Recipe.tools`` union); :func:`growcli.tools.registry.register` calls it."""
    tool_schema.Tool = tool_schema.assemble()
    Recipe.model_fields["tools"].annotation = list[tool_schema.Tool]  # type: ignore[name-defined]
    Recipe.model_rebuild(force=True)


registry.on_change(use_tool_kinds)
