"""Recipes: strict YAML loading with positions, the schema, ``--set`` overrides, and diagnostics.

A recipe is read in three steps, each reporting every problem it finds with ``file:line:col``:

1. YAML → a plain tree of dicts, lists and scalars, with the position of every key and value
   (``yamltree.Tree``). Scalars are resolved with the YAML 1.2 core schema (``1e-3`` is a float,
   ``yes``/``on`` are strings) and duplicate keys are errors.
2. ``--set key.path=value`` overrides are applied onto that tree; whatever they touch is reported
   under the override's own text instead of a file position.
3. The tree is validated against the pydantic models (``blocks``, ``sections``, ``tool_schema``,
   ``schema``: types, ranges, unknown keys), then a few checks that need several sections at once
   (``checks``: events against tools and duration, ...). ``loading`` runs the three steps,
   ``sweeps`` reads ``sweep:``, ``messages`` words pydantic's errors, ``reference`` is ``growcli tools``.

Paths in messages use the same dotted syntax as ``--set`` (``tools.0.spot.radius``), so a
reported path can be pasted into an override. Units and defaults are documented in
``docs/recipes.md``; ``tests/test_recipe.py`` keeps the two in step.
"""

from __future__ import annotations

# The package's public names, so that callers write ``from growcli import recipe as rc``.
from ..schema.blocks import (  # noqa: F401
    MESH_SUFFIXES,
    MIN_LENGTH,
    NAME_PATTERN,
    QUANTITIES,
    SCENE_EXTENT,
    Direction,
    Kernel,
    Name,
    Quantity,
    Size3,
    UnitFloat,
    Vec3,
)
from .loading import (  # noqa: F401
    RecipeFamily,
    load_family,
    load_recipe,
    setup_diagnostic,
)
from .reference import (  # noqa: F401
    describe_tools,
)
from .schema import (  # noqa: F401
    ATTRIBUTE_FORMATS,
    FORMATS,
    RULE_ACTIONS,
    Bounds,
    BoxCollider,
    Capsule,
    CapsuleCollider,
    Collider,
    Constraint,
    Contact,
    Event,
    HalfSpace,
    Limits,
    LineAttach,
    LineConstraint,
    Output,
    Pin,
    PinConstraint,
    PlaneAttach,
    PlaneCollider,
    PlaneConstraint,
    Preview,
    Production,
    Recipe,
    RuleFlower,
    RuleLimits,
    Rules,
    RuleSet,
    RuleSpawn,
    RuleSplit,
    Span,
    SphereCollider,
    Split,
    SplitEvent,
    StartEvent,
    StopEvent,
    ToolRef,
    event_action,
    use_tool_kinds,
    ring_entries,
)
from ..schema.sections import (  # noqa: F401
    MAX_STEPS,
    OPEN_SHAPES,
    SHAPES,
    TEXTURE_CHANNELS,
    AllRegion,
    ApexSel,
    Ball,
    BoundaryBand,
    BoundaryRegion,
    Box,
    BoxRegion,
    Cylinder,
    Disc,
    FileMesh,
    Frames,
    FramesCount,
    FramesEvery,
    Growth,
    HeightBand,
    HeightRegion,
    Icosphere,
    ImageProjection,
    MaskImage,
    MaskRegion,
    Material,
    Mesh,
    Near,
    NearRegion,
    Plasticity,
    PointSel,
    Rectangle,
    Region,
    Remesh,
    SectorBand,
    SectorRegion,
    Select,
    Selector,
    Solver,
    SphereRegion,
    GlobalTensorGrowth,
    TensorGrowth,
    Time,
    Triangle,
    UniformGrowth,
    VertexSel,
    VerticesRegion,
)
from .sweeps import (  # noqa: F401
    MAX_SWEEP_POINTS,
    SWEEP_BLOCKS,
    SWEEP_DISTRIBUTIONS,
    SweepPoint,
)
from ..schema.tool_parts import (  # noqa: F401
    FIELD_VALUES,
    NO_GROWTH,
    Activation,
    Around,
    BendTensor,
    Expression,
    Interpolate,
    Keys,
    Normalize,
    PaintedCurve,
    PaintedPoint,
    Procedural,
    TexChannel,
    Texture,
    TextureChannel,
    TextureChannels,
    ToolBody,
    Window,
)
from ..tools.curves import Curve  # noqa: F401
from ..tools.spots import Spot  # noqa: F401
from ..tools.surfaces import Surface  # noqa: F401
from .tool_schema import (  # noqa: F401
    TOOL_KINDS,
    tool_body,
    tool_kind,
)
from ..schema.yamltree import (  # noqa: F401
    MAX_NESTING,
    MAX_RECIPE_BYTES,
    Diagnostic,
    RecipeError,
)

__all__ = ["Diagnostic", "RecipeError", "Recipe", "load_recipe", "MESH_SUFFIXES"]
