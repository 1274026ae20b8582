"""The interface every tool kind implements, and the contexts :class:`~growcli.tools.ToolSet` hands it.

A tool kind (spot, curve, surface, leaf) is one :class:`ToolKind` subclass in its own module, which
also declares the kind's recipe body model (``schema``, on ``growcli.schema.tool_parts.ToolBody``),
and one line in ``growcli/tools/registry.py``; the recipe's ``tools:`` list is assembled from the
registry (``growcli/recipe/tool_schema.py``). The kind turns a recipe tool into a *live* tool on the
initial surface (:meth:`ToolKind.setup`), adds its tools' growth to the log metric of each interval
and their ``bend`` to its rest-curvature rate (:meth:`ToolKind.contribute`), and writes and reads its
live tools in the checkpoint state (:meth:`ToolKind.state`, :meth:`ToolKind.restore`); optionally it
moves what it holds before a step, overrides growth after the rigid masks, multiplies the stiffness
and ties vertex pairs for self-contact. Live tools are plain dataclasses with at least ``name`` and
``enabled``; :mod:`growcli.rules` edits the spots' in place.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .. import growth
from ..geodesic import HeatSolver
from ..mesh import vertex_normals
from ..surface import Surface

CANDIDATES = 16  # nearest vertices whose faces are searched for a closest point during the run


def point_normals(V: np.ndarray, F: np.ndarray, face: np.ndarray, bary: np.ndarray,
                  VN: np.ndarray | None = None) -> np.ndarray:
    """``(p, 3)`` unit normals at surface points: barycentric blend of the vertex normals."""
    VN = vertex_normals(V, F) if VN is None else VN
    N = np.einsum("pi,pij->pj", bary, VN[F[face]])
    return N / np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-300)


def point_frame(surface: Surface, anchor: int, VN: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(position (3,), unit normal (3,))`` of the surface point ``anchor``, normals from ``VN : (n, 3)``."""
    f, b = surface.anchor_face[anchor], surface.anchor_bary[anchor]
    P = b @ surface.V[surface.F[f]]
    n = b @ VN[surface.F[f]]
    return P, n / max(np.linalg.norm(n), 1e-300)


def not_supported(where: str, what: str):
    raise NotImplementedError(f"{where}: {what} not supported yet")


@dataclass
class SetupContext:
    """What :meth:`ToolKind.setup` may read and extend on the initial mesh.

    ``fields`` is the new surface's per-vertex fields (:mod:`growcli.fields`), to add to; ``add``
    appends surface points ``(faces (p,), barycentrics (p, 3))`` to the anchors and returns their
    indices.
    """

    recipe: Any  # recipe.Recipe
    V: np.ndarray
    F: np.ndarray
    fields: dict[str, np.ndarray]
    add: Callable[[Any, Any], list[int]]


@dataclass
class GrowthContext:
    """One interval ``[t, t + dt]`` of :meth:`ToolSet.growth_field`.

    ``logM : (n, 3, 3)`` and ``dK : (n, 3, 3)`` (the rate of the rest second fundamental form,
    1/length per unit time: ``bend · I`` for an isotropic ``bend``, :func:`growcli.growth.bend_tensor`
    for ``{along, across}``) are the sums the kinds add to, in registry order, each tool through :meth:`add` with the
    per-vertex weight of its growth; ``frame : (n, 3)`` the painted frame (or None); ``rigid : (n,)``
    the largest mask of the enabled rigid tools, applied after every kind has contributed.
    :meth:`heat` is one heat-method factorisation shared by all.
    """

    surface: Surface
    t: float
    dt: float
    N: np.ndarray
    logM: np.ndarray
    frame: np.ndarray | None
    rigid: np.ndarray
    dK: np.ndarray
    _solver: HeatSolver | None = field(default=None, repr=False)
    _frames: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def V(self) -> np.ndarray:
        return self.surface.V

    @property
    def F(self) -> np.ndarray:
        return self.surface.F

    def add(self, idx: np.ndarray, logM: np.ndarray, weight: np.ndarray, bend: Any,
            direction: np.ndarray | None = None, angle: Any = 0.0) -> None:
        """Add one tool's growth at vertices ``idx : (q,)``: its weighted log metric ``logM : (q, 3, 3)``
        and its ``bend`` rate times the same ``weight : (q,)`` (kernel, mask, intensity, activation).

        ``bend`` is a number (isotropic) or has ``along``/``across`` rates in the frame of the tool's
        growth: ``direction : (q, 3)`` turned by ``angle`` (radians, float or (q,)), as ``log_tensor``'s.
        """
        self.logM[idx] += logM
        along = getattr(bend, "along", None)
        if along is None:
            if bend:
                self.dK[idx] += (bend * weight)[:, None, None] * np.eye(3)
            return
        if along or bend.across:
            assert direction is not None, "a bend tensor needs the tool's frame"
            self.dK[idx] += growth.bend_tensor(along, bend.across, angle, direction, self.N[idx], weight)

    def painted_frame(self, name: str) -> np.ndarray:
        """``(n, 3)`` the painted frame field ``name`` (:mod:`growcli.fields`) projected into the
        current tangent planes, computed once per interval."""
        if name not in self._frames:
            N = self.N
            if name in self.surface.fields:
                fd = np.asarray(self.surface.fields[name], dtype=np.float64)
            else:  # a surface built without ToolSet.from_recipe's frame fields
                fd = growth.axis_frames(N)
            fd = fd - np.einsum("ij,ij->i", fd, N)[:, None] * N
            norm = np.linalg.norm(fd, axis=1, keepdims=True)
            # a direction that fell onto the normal (the surface turned by 90° in one step) restarts
            self._frames[name] = np.where(norm > 1e-6, fd / np.where(norm > 1e-6, norm, 1.0), growth.axis_frames(N))
        return self._frames[name]

    def painted_frames(self) -> dict[str, np.ndarray]:
        """The painted frames read in this interval, by field name."""
        return dict(self._frames)

    def heat(self) -> HeatSolver:
        if self._solver is None:
            self._solver = HeatSolver(self.V, self.F)
        return self._solver


class ToolKind(ABC):
    """One kind of growth tool. Subclasses set ``name`` and ``state_key`` and implement the four
    abstract methods; the other hooks are optional contributions (none by default)."""

    name: ClassVar[str]  # the recipe key (``spot``) and the prefix of error paths
    state_key: ClassVar[str]  # the key of its live tools in the checkpoint state (``spots``)
    needs_frame: ClassVar[bool] = False  # its tools read the painted frame ``frame_dir``
    #: the events that may target its tools by name; ``stop``/``start`` set the live tool's ``enabled``,
    #: which its :meth:`contribute` and other hooks must honour
    events: ClassVar[tuple[str, ...]] = ("stop", "start")
    #: its recipe body model (a ``growcli.schema.tool_parts.ToolBody``), the ``tools:`` entry ``{name: ...}``;
    #: None for a kind whose tools no recipe lists (blades: rules make them)
    schema: ClassVar[type | None] = None

    def check(self, spec: Any, where: str) -> None:
        """Refuse a recipe tool this kind cannot run (``NotImplementedError`` with its path)."""

    def before_step(self, tools: Any, live: list, surface: Surface) -> None:
        """Move what its tools hold onto the surface about to grow (anchors, attached vertices), in place."""

    def finish(self, tools: Any, live: list, ctx: GrowthContext) -> None:
        """Change ``ctx.logM`` / ``ctx.dK`` in place after every kind has contributed and the rigid
        masks have cancelled growth (a part that grows by its own rule only)."""

    def stiffness(self, tools: Any, live: list, surface: Surface) -> np.ndarray | None:
        """``(n,)`` multiplier of Young's modulus its tools ask for (``None``: 1 everywhere); the
        kinds' multipliers are multiplied."""
        return None

    def ties(self, tools: Any, live: list, surface: Surface) -> np.ndarray | None:
        """``(k, 2) int64`` vertex pairs its tools join, that self-contact must not push apart (``None``: none)."""
        return None

    @abstractmethod
    def setup(self, index: int, body: Any, where: str, ctx: SetupContext) -> Any:
        """The live tool of recipe tool ``index`` (``body`` its schema model), resolved on the
        initial mesh; may add fields and anchors through ``ctx``. Raises ValueError with ``where``."""

    @abstractmethod
    def contribute(self, tools: Any, live: list, ctx: GrowthContext) -> None:
        """Add the growth of the live tools ``live`` over the interval to ``ctx`` (through
        :meth:`GrowthContext.add`); ``tools`` is the :class:`~growcli.tools.ToolSet` (its ``specs``,
        ``paths``, ``spot_spec``)."""

    @abstractmethod
    def state(self, live: Any) -> dict:
        """A live tool as JSON."""

    @abstractmethod
    def restore(self, state: dict, names: set[str]) -> Any:
        """The live tool :meth:`state` wrote; ``names`` are the recipe's tool names."""
