"""The tool set: a recipe's ``growth``, ``tools`` and ``events`` as a growth field (paper §4).

:class:`ToolSet` turns them into the growth field the engine's :func:`growcli.simulate.step` takes,
one interval ``[t, t + dt]`` at a time: the per-vertex log metric ``logM : (n, 3, 3)`` and the rate
of the rest second fundamental form ``dK : (n, 3, 3)`` (each tool's ``bend`` times the weight of its
growth, :meth:`growcli.tools.base.GrowthContext.add`). The
recipe's global ``growth`` comes first; then each tool kind of the registry
(:mod:`growcli.tools.registry`) adds its tools' weighted log metrics (:mod:`growcli.growth`) and
bends; rigid regions then cancel all of it.

``frame_dir`` is the painted tangent direction of surfaces and of the global tensor growth: on the
initial mesh :func:`growcli.growth.axis_frames` of the vertex normals (``+z`` projected: the
meridians of a sphere or of a cylinder around ``z``, ``+x`` on a flat sheet in ``z = 0``), then
carried with the surface: each :meth:`ToolSet.growth_field` re-projects it into the current tangent
planes. A surface (or the global growth) with its own ``frame`` axis has its own field,
``frame_dir:<tool>`` (:func:`growcli.fields.frame_field`).

Events (``split``, ``stop``, ``start``) fire once each, in time order (list order at equal times).
A split replaces a spot by ``into`` spots named ``<name>.1 …``, with the parent's parameters, placed
``spread`` away from its anchor in its tangent plane at azimuths ``φ + 2πk/N + j_k`` from
:func:`growcli.growth.tangent_frames` of the anchor's normal (``φ`` uniform
in ``[0, 2π)``, jitter ``j_k`` uniform in ``±π/(2N)``, drawn from the run's generator), each anchored at
the closest surface point.

Rules (:mod:`growcli.rules`) drive spots through :meth:`ToolSet.split_spot` (given azimuths),
:meth:`ToolSet.spawn_curve` (a leaf curve around a spot's apex, built like ``around``) and per-spot
``params`` overrides (:meth:`ToolSet.spot_spec`); every spot carries its birth time, lineage,
heading and symbol in the state, so a resumed run goes on with the same tools.
"""

from __future__ import annotations

import numpy as np

from typing import Any

from .. import growth
from ..fields import FRAME_DIR, GROWTH, frame_field
from ..geodesic import closest_points
from ..mesh import vertex_normals
from ..schema.sections import GlobalTensorGrowth, TensorGrowth, UniformGrowth
from ..surface import Surface
from .base import CANDIDATES, GrowthContext, SetupContext, point_normals
from .curves import Curve, LiveCurve, across_vertex_points, around_vertex_points
from .leaves import LiveLeaf
from .registry import KIND, KINDS, kind_of, tool_body, tool_kind
from .spots import LiveSpot, Spot
from .surfaces import LiveSurface

_TOL = 1e-9  # relative tolerance on event times


class ToolSet:
    """The growth tools of a recipe, their anchors and their event-driven state.

    Build with :meth:`from_recipe` (on the initial surface), or :meth:`restore` from :meth:`state`.
    Per-vertex data (masks, the painted frame) lives in ``Surface.fields`` and anchors in
    ``Surface.anchor_face/anchor_bary``, so remeshing carries them; the ToolSet itself holds only
    indices, names and flags: ``live[kind]`` the live tools of each kind (:attr:`spots`,
    :attr:`curves`, :attr:`surfaces`), which :mod:`growcli.rules` edits.
    """

    STATE_VERSION = 1

    def __init__(self, recipe: Any, live: dict[str, list], fired: set[int], last: tuple[float, float] | None):
        self.recipe = recipe
        self.specs = {tool_body(t).name: tool_body(t) for t in recipe.tools}  # name -> recipe tool model
        self.paths = {tool_body(t).name: f"tools.{i}.{tool_kind(t)}" for i, t in enumerate(recipe.tools)}
        self.live = {k.name: list(live.get(k.name, [])) for k in KINDS}
        self._spot_specs: dict[str, Spot] = {}  # cache of spot_spec
        self.fired = set(fired)
        self.last = last
        for name, spec in self.specs.items():
            kind_of(spec).check(spec, self.paths[name])
        for c in self.curves:  # leaves spawned by rules (validated as recipe curves; no recipe path)
            if c.spec is not None:
                self.specs[c.name] = Curve.model_validate(c.spec)
        # events in firing order: time, then list order
        self._events = sorted(range(len(recipe.events)), key=lambda i: (recipe.events[i].at, i))

    @property
    def spots(self) -> list[LiveSpot]:
        return self.live["spot"]

    @property
    def curves(self) -> list[LiveCurve]:
        return self.live["curve"]

    @property
    def surfaces(self) -> list[LiveSurface]:
        return self.live["surface"]

    @property
    def leaves(self) -> list[LiveLeaf]:
        """The blades rules spawned (growcli/tools/leaves.py)."""
        return self.live["leaf"]

    # ---- construction ----------------------------------------------------------------------

    @classmethod
    def from_recipe(cls, recipe: Any, surface: Surface) -> tuple["ToolSet", Surface]:
        """Resolve every tool on the **initial** surface.

        Spot and curve anchors are appended to ``surface.anchor_face/anchor_bary`` (after any already
        there); surface regions become ``mask:<name>`` fields; ``frame_dir`` is added when a surface
        tool or a tensor ``growth`` needs a painted direction.

        Returns
        -------
        ToolSet, Surface
            The new surface shares ``V``, ``F`` and the reference state with ``surface``.

        Raises
        ------
        ValueError
            A selector or region that does not fit the mesh (vertex out of range, boundary band on a
            closed mesh, ``around`` circle larger than the surface), message prefixed with the field path.
        NotImplementedError
            A recipe field this module does not implement, with its path.
        """
        V, F = surface.V, surface.F
        faces = [np.asarray(surface.anchor_face, dtype=np.int64)]
        barys = [np.asarray(surface.anchor_bary, dtype=np.float64).reshape(-1, 3)]
        count = len(faces[0])
        fields = dict(surface.fields)
        live: dict[str, list] = {k.name: [] for k in KINDS}

        def add(f, b) -> list[int]:
            nonlocal count
            f = np.atleast_1d(np.asarray(f, dtype=np.int64))
            b = np.asarray(b, dtype=np.float64).reshape(-1, 3)
            faces.append(f)
            barys.append(b)
            ids = list(range(count, count + len(f)))
            count += len(f)
            return ids

        ctx = SetupContext(recipe, V, F, fields, add)
        need_frame = isinstance(recipe.growth, TensorGrowth)
        for i, entry in enumerate(recipe.tools):
            kind = KIND[tool_kind(entry)]
            live[kind.name].append(kind.setup(i, tool_body(entry), f"tools.{i}.{kind.name}", ctx))
            need_frame = need_frame or kind.needs_frame
        if need_frame and FRAME_DIR not in fields:
            fields[FRAME_DIR] = growth.axis_frames(vertex_normals(V, F))
        g = recipe.growth
        if isinstance(g, GlobalTensorGrowth) and g.frame is not None:
            fields[frame_field(None)] = growth.axis_frames(vertex_normals(V, F), g.frame)
        out = surface.with_(fields=fields, anchor_face=np.concatenate(faces), anchor_bary=np.concatenate(barys))
        return cls(recipe, live, set(), None), out

    # ---- state -----------------------------------------------------------------------------

    def state(self) -> dict:
        """JSON-able state: live tools (split children included), flags, fired events, last interval."""
        return {
            "version": self.STATE_VERSION,
            **{k.state_key: [k.state(x) for x in self.live[k.name]] for k in KINDS},
            "fired": sorted(self.fired),
            "last": None if self.last is None else [float(self.last[0]), float(self.last[1])],
        }

    @classmethod
    def restore(cls, recipe: Any, state: dict) -> "ToolSet":
        """The ToolSet :meth:`state` described, for the same recipe (the surface comes from the checkpoint)."""
        if state.get("version") != cls.STATE_VERSION:
            raise ValueError(f"tool state version {state.get('version')!r} (expected {cls.STATE_VERSION})")
        names = {tool_body(t).name for t in recipe.tools}
        live = {k.name: [k.restore(x, names) for x in state.get(k.state_key, [])] for k in KINDS}
        last = None if state["last"] is None else (float(state["last"][0]), float(state["last"][1]))
        return cls(recipe, live, {int(i) for i in state["fired"]}, last)

    # ---- growth field ----------------------------------------------------------------------

    def growth_field(self, surface: Surface, t: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """The growth field for ``[t, t + dt]``, per unit time: ``(logM (n, 3, 3), dK (n, 3, 3))``, the
        log metric and the rate of the rest second fundamental form (:func:`growcli.growth.grow_rest_form`;
        :func:`growcli.growth.mean_bend_rate` gives the rest mean curvature's).

        Intensities are averaged exactly over the interval (module notes). Also re-projects the
        painted frames (``frame_dir`` and each ``frame_dir:<tool>``) into the current tangent planes
        and stores them back (the frames are carried as the surface turns), and remembers the
        interval for :meth:`fields`.
        """
        for kind in KINDS:  # what the tools hold moves with the surface (tracked apexes, blades' bases)
            kind.before_step(self, self.live[kind.name], surface)
        logM, dK, frames = self._compute(surface, t, dt)
        surface.fields.update(frames)
        self.last = (float(t), float(dt))
        return logM, dK

    def log_metric(self, surface: Surface, t: float, dt: float) -> np.ndarray:
        """The log metric of :meth:`growth_field` alone (with the same side effects)."""
        return self.growth_field(surface, t, dt)[0]

    def _compute(self, surface: Surface, t: float, dt: float) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        V, F = surface.V, surface.F
        n = len(V)
        N = vertex_normals(V, F)
        logM = np.zeros((n, 3, 3))
        ctx = GrowthContext(surface, t, dt, N, logM, None, np.zeros(n), np.zeros((n, 3, 3)))
        g = self.recipe.growth
        if (FRAME_DIR in surface.fields or isinstance(g, TensorGrowth)
                or any(k.needs_frame and self.live[k.name] for k in KINDS)):
            ctx.frame = ctx.painted_frame(FRAME_DIR)
        if isinstance(g, UniformGrowth):
            logM += growth.uniform_log_tensor(N, g.uniform)
        elif isinstance(g, TensorGrowth):
            own = isinstance(g, GlobalTensorGrowth) and g.frame is not None
            logM += growth.log_tensor(g.d1, g.d2, np.radians(g.angle),
                                      ctx.painted_frame(frame_field(None)) if own else ctx.frame, N)
        for kind in KINDS:
            kind.contribute(self, self.live[kind.name], ctx)
        dK = ctx.dK
        if ctx.rigid.any():
            logM *= (1.0 - ctx.rigid)[:, None, None]
            dK *= (1.0 - ctx.rigid)[:, None, None]
        for kind in KINDS:  # parts that grow by their own rule only (blades)
            kind.finish(self, self.live[kind.name], ctx)
        return logM, dK, ctx.painted_frames()

    def fields(self, surface: Surface) -> dict[str, np.ndarray]:
        """Per-vertex output attributes on ``surface``.

        ``growth``: mean linear growth rate ``exp(tr(logM) / 4) − 1`` per unit time (``√(d1 d2) − 1``
        for one tool at full weight) of the last interval given to :meth:`growth_field` (zeros before).
        """
        if self.last is None:
            return {GROWTH: np.zeros(len(surface.V))}
        logM, _, _ = self._compute(surface, *self.last)
        return {GROWTH: np.exp(np.trace(logM, axis1=1, axis2=2) / 4.0) - 1.0}

    def stiffness(self, surface: Surface) -> np.ndarray | None:
        """``(n,)`` multiplier of Young's modulus, the product of every kind's
        (:meth:`~growcli.tools.base.ToolKind.stiffness`: the surface tools' ``1 + mask · (stiffness − 1)``);
        ``None`` when every multiplier is 1."""
        out = None
        for kind in KINDS:
            m = kind.stiffness(self, self.live[kind.name], surface)
            if m is not None:
                out = m if out is None else out * m
        return out

    def ties(self, surface: Surface) -> np.ndarray | None:
        """``(k, 2) int64`` vertex pairs the tools join (a blade's base row welded to its stem), which
        self-contact does not push apart: :data:`growcli.simulate.Ties`. ``None``: no kind ties any."""
        pairs = [p for kind in KINDS if (p := kind.ties(self, self.live[kind.name], surface)) is not None]
        return None if not pairs else pairs[0] if len(pairs) == 1 else np.concatenate(pairs)

    # ---- events ----------------------------------------------------------------------------

    def _find(self, name: str, action: str, where: str):
        """The live tool named ``name`` of any kind, and that its kind takes event ``action``."""
        for kind in KINDS:
            for item in self.live[kind.name]:
                if item.name == name:
                    if action not in kind.events:
                        raise ValueError(f"{where}: a {kind.name} takes no {action} event")
                    return item
        raise ValueError(f"{where}: no tool named {name!r} exists now")

    def apply_events(self, surface: Surface, t0: float, t1: float, rng: np.random.Generator) -> list[dict]:
        """Fire the events due by ``t1`` (``at <= t1``, up to rounding) not fired yet, in time order.

        For a loop that calls it once per step with ``(t, t + dt]`` this fires exactly the events
        with ``t0 < at <= t1`` (and those at 0 on the first call). Splits append their children's
        anchors to ``surface.anchor_face/anchor_bary`` **in place** and draw from ``rng``.

        Returns
        -------
        list of dict
            One JSON-able record per event: ``{"t", "event", "tool", ...}`` (splits add
            ``children``, ``anchors`` and ``points``).
        """
        records = []
        tol = _TOL * max(1.0, abs(t1))
        for i in self._events:
            ev = self.recipe.events[i]
            if i in self.fired or ev.at > t1 + tol:
                continue
            self.fired.add(i)
            action = ev.action
            body = getattr(ev, action)
            item = self._find(body.tool, action, f"events.{i}.{action}.tool")
            rec = {"t": float(ev.at), "event": action, "tool": body.tool}
            if action in ("stop", "start"):
                item.enabled = action == "start"
            elif action == "split":
                rec.update(self._split(surface, item, body.into, body.spread, rng, float(ev.at)))
            records.append(rec)
        return records

    def _split(self, surface: Surface, spot: LiveSpot, into: int, spread: float, rng: np.random.Generator,
               t: float = 0.0) -> dict:
        phase = rng.uniform(0.0, 2.0 * np.pi)
        jitter = rng.uniform(-0.5, 0.5, into) * (np.pi / into)
        phi = phase + 2.0 * np.pi * np.arange(into) / into + jitter
        return self.split_spot(surface, spot, phi, spread, t)

    def split_spot(self, surface: Surface, spot: LiveSpot, phi: np.ndarray, spread: float, t: float,
                   heading: float | None = None, keep: bool = False, first: int = 0) -> dict:
        """Replace ``spot`` by one child per azimuth ``phi`` (radians from the anchor's
        :func:`growcli.growth.tangent_frames` direction), ``spread`` away from its anchor.

        Children are named ``<name>.1 …``, keep the parent's symbol, parameters and enabled flag,
        extend its lineage by their index, are born at ``t`` and take ``heading`` (degrees; default
        the parent's). Appends their anchors to ``surface`` in place; returns the split's record.
        With ``keep`` the parent stays (lateral branches: the children follow it in the list), and
        ``first`` offsets the children's indices (names ``<name>.<first + 1>`` …, lineage
        ``(…, first + k)``), so successive laterals of one spot stay distinct.
        """
        V, F = surface.V, surface.F
        into = len(phi)
        f0, b0 = surface.anchor_face[spot.anchor], surface.anchor_bary[spot.anchor]
        P = b0 @ V[F[f0]]
        n = point_normals(V, F, np.array([f0]), b0[None])[0]
        e1 = growth.tangent_frames(n[None])[0]
        e2 = np.cross(n, e1)
        Q = P + spread * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
        faces, barys = closest_points(V, F, Q, candidates=CANDIDATES)
        base = len(surface.anchor_face)
        surface.anchor_face = np.concatenate([surface.anchor_face, faces])
        surface.anchor_bary = np.concatenate([surface.anchor_bary, barys])
        children = [LiveSpot(f"{spot.name}.{first + k + 1}", spot.root, base + k, spot.enabled, float(t),
                             (*spot.lineage, first + k), spot.heading if heading is None else float(heading),
                             spot.symbol, dict(spot.params)) for k in range(into)]
        at = self.spots.index(spot)
        self.spots[at + 1 if keep else at:at + 1] = children
        pts = np.einsum("pi,pij->pj", barys, V[F[faces]])
        return {"children": [c.name for c in children], "anchors": [c.anchor for c in children],
                "points": pts.tolist()}

    # ---- rules (growcli/rules.py) ------------------------------------------------------------

    def spot_spec(self, spot: LiveSpot) -> Spot:
        """The spot parameters ``spot`` grows with: its root's, with ``spot.params`` overriding
        (``growth``, ``radius``, ``twist``: what a rule's ``set`` changes)."""
        if not spot.params:
            return self.specs[spot.root]
        key = f"{spot.root}|{sorted(spot.params.items())!r}"
        spec = self._spot_specs.get(key)
        if spec is None:
            base = self.specs[spot.root].model_dump()
            spec = self._spot_specs[key] = Spot.model_validate({**base, **spot.params})
        return spec

    def spot_point(self, surface: Surface, spot: LiveSpot) -> tuple[np.ndarray, np.ndarray]:
        """``(position (3,), unit normal (3,))`` of a spot's anchor on ``surface``."""
        f, b = surface.anchor_face[spot.anchor], surface.anchor_bary[spot.anchor]
        P = b @ surface.V[surface.F[f]]
        return P, point_normals(surface.V, surface.F, np.array([f]), b[None])[0]

    def spawn_curve(self, surface: Surface, spot: LiveSpot, spec: dict, distance: float, arc: float,
                    heading: float, plane: str, where: str = "spawn", across: bool = False) -> dict:
        """Add a hot curve around the apex vertex nearest ``spot``'s anchor, as :func:`around_points`
        builds one (geodesic circle of radius ``distance``, ``arc`` degrees centred on ``heading``;
        ``arc >= 360``: the closed ring), or with ``across`` the open curve across it (its normal
        section along ``heading``, ``distance`` either side; it has no ``arc``).

        ``spec`` holds the curve's growth fields (``recipe.Curve`` minus ``name``, ``points``,
        ``around``, ``closed``); the curve is named ``<spot>.<spec name><k>`` and its spec is kept in
        the state. Appends its anchors to ``surface`` in place; returns the record.

        Raises
        ------
        ValueError
            The circle does not fit on the mesh.
        """
        V, F = surface.V, surface.F
        f0, b0 = surface.anchor_face[spot.anchor], surface.anchor_bary[spot.anchor]
        apex = int(F[f0, int(np.argmax(b0))])
        closed = arc >= 360.0 and not across
        if across:
            faces, barys = across_vertex_points(apex, distance, heading, plane, V, F, where)
        else:
            faces, barys = around_vertex_points(apex, distance, arc, heading, plane, closed, V, F, where)
        base = spec.get("name", "curve")
        taken = {c.name for c in self.curves}
        k = 1
        while f"{spot.name}.{base}{k}" in taken:
            k += 1
        name = f"{spot.name}.{base}{k}"
        nrm = vertex_normals(V, F)[apex]
        around = {"apex": [float(x) for x in nrm], "distance": float(distance), "heading": float(heading),
                  "plane": plane, "across": bool(across), **({} if across else {"arc": float(arc)})}
        full = {**spec, "name": name, "closed": closed, "around": around}
        self.specs[name] = Curve.model_validate(full)
        first = len(surface.anchor_face)
        surface.anchor_face = np.concatenate([surface.anchor_face, faces])
        surface.anchor_bary = np.concatenate([surface.anchor_bary, barys])
        curve = LiveCurve(name, list(range(first, first + len(faces))), True, self.specs[name].model_dump(mode="json"))
        self.curves.append(curve)
        return {"curve": name, "anchors": len(faces)}
