"""Growth tools (paper §4; docs/model.md): a recipe's ``growth``, ``tools`` and ``events`` as a growth field.

:class:`ToolSet` (:mod:`.toolset`) sums the log metric of every tool kind of the registry
(:mod:`.registry`): spots (:mod:`.spots`), curves (:mod:`.curves`), surface tools
(:mod:`.surfaces`) and the blades rules spawn (:mod:`.leaves`), each a :class:`~.base.ToolKind`
declaring its recipe body model beside its behaviour. Kernels and activation curves are in
:mod:`.kernels`; selectors and regions in :mod:`growcli.selectors`. The recipe side of every field is
documented in docs/recipes.md.
"""

from __future__ import annotations

from ..selectors import region_mask, selector_point
from .base import GrowthContext, SetupContext, ToolKind
from .curves import (
    MIN_NORMALIZED_RATE,
    LiveCurve,
    around_points,
    normalized_tangent_rate,
    polyline_curvature,
    sample_texture,
)
from .kernels import (
    KERNELS,
    activation_integral,
    effective_radius,
    kernel_weight,
    mean_intensity,
)
from .registry import KIND, KINDS
from .spots import LiveSpot
from .surfaces import LiveSurface
from .toolset import ToolSet

__all__ = [
    "KERNELS",
    "KIND",
    "KINDS",
    "MIN_NORMALIZED_RATE",
    "GrowthContext",
    "LiveCurve",
    "LiveSpot",
    "LiveSurface",
    "SetupContext",
    "ToolKind",
    "ToolSet",
    "activation_integral",
    "around_points",
    "effective_radius",
    "kernel_weight",
    "mean_intensity",
    "normalized_tangent_rate",
    "polyline_curvature",
    "region_mask",
    "sample_texture",
    "selector_point",
]
