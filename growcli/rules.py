"""L-system-like rules acting on growth tools (issue 5; docs/rules.md).

A recipe's ``rules:`` block is a list of productions. Each spot carries a **symbol** (its recipe
name; split children inherit it; a ``set`` may change it). After every step, at the step's end time
``t``, every enabled spot is checked against the productions that match its symbol:

- **Conditions** (all given must hold, bounds inclusive up to rounding): ``age`` (``t`` minus the
  time the spot was created, or last reset by a ``spawn``), ``time`` (``t``), ``depth`` (splits since
  the recipe spot), ``height`` (the anchor's coordinate along ``axis``), ``tools`` (enabled spots now).
- **Firing once per eligibility.** A production fires on a spot when its conditions *become* true:
  at the spot's first check, or after a check where they were false. While they keep holding it does
  not fire again. So ``age: {min: 1}`` fires once per spot, and since a split's children are new spots
  (age 0) and a spawn resets the spot's age, periodic branching and periodic leaves emerge.
- **Stochastic choice.** When several productions become eligible on one spot at once, one fires,
  picked with probability proportional to ``weight``; the others are consumed for this eligibility.
- **Randomness** comes from the spot's own stream, ``streams.stream(seed, "rules", *lineage)``
  (growcli/streams.py), ``lineage`` = (index of the recipe spot in ``tools``, child index of every
  split since). One uniform draw per firing decision, one more for a split without ``divergence``
  (its phase). Adding a rule that fires on one branch therefore leaves every other branch's draws,
  and so its derivation, unchanged (the mechanics still couple them through the shape).
- **Actions**: ``split`` (children at azimuths ``φ₀ + (k − (N−1)/2)·angle`` in the anchor's tangent
  plane, ``spread`` away; ``φ₀`` is the spot's heading plus ``divergence``, or a random phase;
  children take ``φ₀`` as their heading), ``spawn`` (a hot curve laid round the apex as it is
  now: the :func:`growcli.tools.around_points` geodesic arc centred on heading + ``heading``, a closed
  ring at ``arc: 360``, or with ``across`` the normal section through the apex; then the heading
  turns by ``divergence`` and the spot's age restarts), ``leaf`` (a blade), ``flower`` (a whorl of
  petals round the apex, growcli/tools/petals.py; the spot then switches off), ``stop`` (the spot
  switches off) and ``set`` (growth parameters or symbol).
- **Budgets**: a split whose children would be deeper than ``limits.max_depth`` or make more than
  ``limits.max_tools`` enabled spots raises :class:`RuleLimitExceeded` (``on_limit: stop``: the run
  fails, exit 1) or is skipped and recorded as pruned (``on_limit: prune``).

Every firing is a JSON-able derivation record ``{"t", "tool", "symbol", "rule", "action",
"result", ...}`` (see :func:`format_record`).
"""

from __future__ import annotations

import math

import numpy as np

from . import recipe as rc
from .streams import stream

__all__ = ["RuleEngine", "RuleFailed", "RuleLimitExceeded", "choose", "conditions_hold", "flower_draws",
           "format_record", "split_azimuths", "tool_rng"]

_TOL = 1e-9  # relative tolerance on condition bounds (times are sums of float steps)
# a blade sits on its spot's own branch: at most this fraction of the way back from the tip to the
# spot's last fork (a tree's `distance: 0.4` on twigs ~0.3 long put blades below the fork)
OWN_BRANCH = 0.5


class RuleFailed(Exception):
    """A production that cannot be carried out (a leaf circle that does not fit): the run fails."""


class RuleLimitExceeded(RuleFailed):
    """A production would exceed ``rules.limits`` with ``on_limit: stop``."""


#: Entropy word that keeps the leaf-count draws apart from the spots' own streams.
def leaf_count(seed: int, lineage: tuple[int, ...], production: int, lo: int, hi: int) -> int:
    """The number of blades leaf production ``production`` makes on the spot of ``lineage``: uniform
    in ``[lo, hi]``, from the run's ``leaf_count`` stream of the production and lineage
    (growcli/streams.py), a stream of its own (the spot's stream is not touched, so a cap changes no
    other draw; no state to save)."""
    return int(stream(seed, "leaf_count", production, *lineage).integers(lo, hi + 1))


def flower_draws(seed: int, lineage: tuple[int, ...], production: int, spec) -> tuple[int, float, float]:
    """``(petals, length, curl)`` of the flower production ``production`` makes on the spot of
    ``lineage``: each uniform in its recipe range (a plain number is itself), from the run's ``flower``
    stream of the production and lineage (growcli/streams.py): the spot's own stream is not touched,
    so a flower changes no other draw."""
    rng = stream(seed, "flower", production, *lineage)
    n = int(rng.integers(spec.petals.min, spec.petals.max + 1))

    # one draw per knob whether or not it is a range, so one knob's form shifts no other's
    length, curl = (v.min + float(rng.random()) * (v.max - v.min) for v in (spec.length, spec.curl))
    return n, length, curl


def tool_rng(seed: int, lineage: tuple[int, ...], state: dict | None = None) -> np.random.Generator:
    """A spot's random stream: ``default_rng(SeedSequence(seed, spawn_key=lineage))``, or the
    stream resumed at a saved ``bit_generator.state``."""
    rng = stream(seed, "rules", *lineage)
    if state is not None:
        rng.bit_generator.state = state
    return rng


def _within(b: rc.Bounds | None, x: float) -> bool:
    if b is None:
        return True
    tol = _TOL * max(1.0, abs(x))
    return (b.min is None or x >= b.min - tol) and (b.max is None or x <= b.max + tol)


def conditions_hold(p: rc.Production, age: float, t: float, depth: int, point: np.ndarray, tools: int,
                    clearance: float = math.inf, descendants: int = 0) -> bool:
    """Whether every condition of production ``p`` holds for a spot (pure).

    Parameters
    ----------
    p : recipe.Production
    age, t : float
        Time since the spot was created (or reset), and the current time.
    depth : int
        Generation: splits since the recipe spot.
    point : (3,) float64
        The spot's anchor position (for ``height``).
    tools : int
        Enabled spots now.
    clearance : float
        Distance from the anchor to the nearest other enabled spot's anchor (``inf``: none).
    descendants : int
        Enabled spots whose lineage extends the spot's (its laterals and their offspring).
    """
    if p.height is not None:
        axis = np.asarray(p.height.axis, dtype=np.float64)
        h = float(point @ (axis / np.linalg.norm(axis)))
        if not _within(rc.Bounds(min=p.height.min, max=p.height.max), h):
            return False
    if not _within(p.descendants, descendants):
        return False
    if p.clearance is not None:
        # no other spot: infinitely clear (meets any min, no max)
        ok = p.clearance.max is None if math.isinf(clearance) else _within(p.clearance, clearance)
        if not ok:
            return False
    return _within(p.age, age) and _within(p.time, t) and _within(p.depth, depth) and _within(p.tools, tools)


def choose(weights, u: float) -> int:
    """Index picked by a uniform ``u`` in [0, 1) with probability proportional to ``weights``."""
    c = np.cumsum(np.asarray(weights, dtype=np.float64))
    return int(min(np.searchsorted(c, u * c[-1], side="right"), len(c) - 1))


def split_azimuths(into: int, angle: float | None, phase: float) -> np.ndarray:
    """Children azimuths (degrees): ``phase + (k − (into−1)/2) · angle``, ``angle`` default ``360/into``."""
    a = 360.0 / into if angle is None else angle
    return phase + (np.arange(into) - (into - 1) / 2.0) * a


def _clearance(points: dict[int, np.ndarray], spot, point: np.ndarray) -> float:
    """Distance from ``point`` (``spot``'s anchor) to the nearest other enabled spot's anchor.

    points : {id(spot): (3,) float64}, the anchors of the enabled spots.
    """
    others = [q for k, q in points.items() if k != id(spot)]
    if not others:
        return math.inf
    return float(np.min(np.linalg.norm(np.array(others) - point, axis=1)))


def _descendants(tools, spot) -> int:
    """Enabled spots whose lineage extends ``spot``'s (made by its splits, laterals included)."""
    k = len(spot.lineage)
    return sum(1 for s in tools.spots if s.enabled and len(s.lineage) > k and s.lineage[:k] == spot.lineage)


def _symbol(spot) -> str:
    return spot.symbol or spot.root


class RuleEngine:
    """Applies a recipe's productions to a :class:`growcli.tools.ToolSet` after every step.

    Holds no state of its own: per-spot state (the eligibility set and the random stream) lives in
    ``spot.rule_state``, so it is saved and restored with the ToolSet.
    """

    def __init__(self, recipe: rc.Recipe):
        self.recipe = recipe
        self.rules: rc.Rules = recipe.rules
        self.seed = int(recipe.seed)
        self.limits = self.rules.limits
        self._by_symbol: dict[str, list[int]] = {}
        for i, p in enumerate(self.rules.productions):
            self._by_symbol.setdefault(p.match, []).append(i)

    def apply(self, tools, surface, t: float) -> list[dict]:
        """Check every enabled spot at time ``t`` (list order) and fire what became eligible.

        Children made now are checked from the next call on. Mutates ``tools`` and the anchors of
        ``surface`` (splits, leaves). Returns the derivation records of this call.

        Raises
        ------
        RuleLimitExceeded
            A split over a budget with ``on_limit: stop`` (the records so far are in ``.records``).
        """
        records: list[dict] = []
        # Anchors of the enabled spots, made once per state of the tool set (a firing changes it):
        # per spot it made `clearance` quadratic in the number of spots.
        points: dict[int, np.ndarray] | None = None
        for spot in list(tools.spots):
            if not spot.enabled or spot not in tools.spots:
                continue
            ids = self._by_symbol.get(_symbol(spot), [])
            if not ids:
                continue
            point, _ = tools.spot_point(surface, spot)
            n_tools = sum(1 for s in tools.spots if s.enabled)
            age = t - spot.born
            prods = [self.rules.productions[i] for i in ids]
            gap = math.inf
            if any(p.clearance is not None for p in prods):
                if points is None:
                    points = {id(s): tools.spot_point(surface, s)[0] for s in tools.spots if s.enabled}
                gap = _clearance(points, spot, point)
            below = _descendants(tools, spot) if any(p.descendants is not None for p in prods) else 0
            holding = {i for i in ids
                       if conditions_hold(self.rules.productions[i], age, t, spot.depth, point, n_tools, gap, below)
                       and not self._leaves_done(spot, i)}
            fresh = sorted(holding - set(spot.rule_state.get("holding", [])))
            spot.rule_state["holding"] = sorted(holding)
            if not fresh:
                continue
            rng = tool_rng(self.seed, spot.lineage, spot.rule_state.get("rng"))
            u = float(rng.random())
            i = fresh[choose([self.rules.productions[j].weight for j in fresh], u)]
            points = None
            try:
                rec = self._fire(tools, surface, spot, i, t, rng, n_tools)
            except RuleFailed as e:
                e.records = records  # type: ignore[attr-defined]
                raise
            finally:
                spot.rule_state["rng"] = rng.bit_generator.state
            if len(fresh) > 1:
                rec["among"] = [f"rules.productions.{j}" for j in fresh]
            records.append(rec)
        return records

    def _leaves_done(self, spot, i: int) -> bool:
        """Whether leaf production ``i`` has made its ``count`` of blades on ``spot`` (it no longer holds)."""
        lf = self.rules.productions[i].leaf
        if lf is None or lf.count is None:
            return False
        made = int(spot.rule_state.get("blades", {}).get(str(i), 0))
        return made >= leaf_count(self.seed, spot.lineage, i, lf.count.min, lf.count.max)

    def _fire(self, tools, surface, spot, i: int, t: float, rng: np.random.Generator, n_tools: int) -> dict:
        p = self.rules.productions[i]
        action = p.action
        # t rounded: step sums like 6 * 0.2 = 1.2000000000000002 would show in the derivation
        # where the spot is: the end of its branch (kept in the spot states, not in the derivation, whose
        # entries must not depend on the shape: see the lineage independence in docs/rules.md)
        at = [round(float(x), 9) for x in tools.spot_point(surface, spot)[0]]
        rec = {"t": round(float(t), 12), "tool": spot.name, "symbol": _symbol(spot), "lineage": list(spot.lineage),
               "rule": f"rules.productions.{i}", "action": action}
        if action == "split":
            sp = p.split
            phase = (spot.heading + sp.divergence if sp.divergence is not None
                     else float(rng.uniform(0.0, 360.0)))
            over = None
            if spot.depth + 1 > self.limits.max_depth:
                over = (f"rules.limits.max_depth = {self.limits.max_depth}: splitting {spot.name!r} (depth "
                        f"{spot.depth}) at t={t:g} would make depth {spot.depth + 1}")
            elif n_tools - (0 if sp.keep else 1) + sp.into > self.limits.max_tools:
                over = (f"rules.limits.max_tools = {self.limits.max_tools}: splitting {spot.name!r} at t={t:g} "
                        f"would make {n_tools - (0 if sp.keep else 1) + sp.into} tools")
            if over is not None:
                if self.limits.on_limit == "stop":
                    raise RuleLimitExceeded(f"rule budget exceeded: {over} (rule rules.productions.{i})")
                rec.update(result="pruned", reason=over)
                return rec
            az = split_azimuths(sp.into, sp.angle, phase)
            # children indices continue after earlier laterals, so names and lineages stay unique
            made = int(spot.rule_state.get("made", 0))
            out = tools.split_spot(surface, spot, np.radians(az), sp.spread, t, heading=phase % 360.0, keep=sp.keep,
                                   first=made)
            spot.rule_state["made"] = made + sp.into
            forks = [*spot.rule_state.get("forks", []), at]
            for c in tools.spots:
                if c.name in out["children"]:
                    c.rule_state["forks"] = forks
            if sp.keep:  # the spot goes on as a fresh internode, turned like a leaf's apex
                spot.heading = phase % 360.0
                spot.born = float(t)
            rec.update(result=", ".join(out["children"]), children=out["children"],
                       azimuths=[round(float(a) % 360.0, 9) for a in az])
        elif action == "spawn":
            sw = p.spawn
            heading = (spot.heading + sw.heading) % 360.0
            spec = {"name": sw.name, "radius": sw.radius, "kernel": sw.kernel, "d_tangent": sw.d_tangent,
                    "d_normal": sw.d_normal,
                    "normalize": None if sw.normalize is None else sw.normalize.model_dump(),
                    "activation": {"start": float(t), "duration": sw.duration}}
            try:
                out = tools.spawn_curve(surface, spot, spec, sw.distance, sw.arc, heading, sw.plane,
                                        f"rules.productions.{i}.spawn", across=sw.across)
            except ValueError as e:
                raise RuleFailed(f"rules.productions.{i}.spawn on {spot.name!r} at t={t:g}: {e}") from e
            spot.heading = (spot.heading + sw.divergence) % 360.0
            spot.born = float(t)  # the apex continues as a fresh segment: its age restarts
            rec.update(result=out["curve"], curve=out["curve"], heading=round(heading, 9))
        elif action == "leaf":
            from .tools import leaves

            lf = p.leaf
            # a jitter draws one more number from the spot's stream
            jitter = float(rng.uniform(-lf.jitter, lf.jitter)) if lf.jitter else 0.0
            heading = (spot.heading + lf.heading + jitter) % 360.0
            clear = float(self.recipe.contact.distance)
            gap = lf.gap if lf.gap is not None else clear
            forks = spot.rule_state.get("forks")
            if forks:  # a split's child: its own branch runs from its last fork to its tip
                own = float(np.linalg.norm(np.subtract(at, forks[-1])))
                lf = lf.model_copy(update={"distance": min(lf.distance, OWN_BRANCH * own)})
            try:
                out = leaves.spawn(tools, surface, spot, lf, heading, gap, clear, t, f"rules.productions.{i}.leaf")
            except ValueError as e:
                raise RuleFailed(f"rules.productions.{i}.leaf on {spot.name!r} at t={t:g}: {e}") from e
            spot.heading = (spot.heading + lf.divergence) % 360.0
            spot.born = float(t)  # the apex continues as a fresh internode: its age restarts
            if out["leaf"] is None:
                rec.update(result="blocked", reason=out["reason"], heading=round(heading, 9))
            else:  # the heading where it went (turned away from what was in the way, if anything)
                rec.update(result=out["leaf"], leaf=out["leaf"], heading=round(out["heading"], 9))
                blades = spot.rule_state.setdefault("blades", {})  # per production, for `count`
                blades[str(i)] = int(blades.get(str(i), 0)) + 1
        elif action == "flower":
            from .tools import petals

            fl = p.flower
            count, length, curl = flower_draws(self.seed, spot.lineage, i, fl)
            clear = float(self.recipe.contact.distance)
            gap = fl.gap if fl.gap is not None else clear
            try:
                out = petals.bloom(tools, surface, spot, fl, count, length, curl, gap, clear, t,
                                   f"rules.productions.{i}.flower")
            except ValueError as e:
                raise RuleFailed(f"rules.productions.{i}.flower on {spot.name!r} at t={t:g}: {e}") from e
            spot.enabled = False  # the tip ends in its flower
            spot.rule_state["end"] = at
            rec.update(result=", ".join(out["petals"]) or "blocked", petals=out["petals"],
                       length=round(length, 9), curl=round(curl, 9))
            if out["blocked"]:
                rec["reason"] = f"{len(out['blocked'])} of {count} petals blocked: {out['blocked'][0]}"
        elif action == "stop":
            spot.enabled = False
            spot.rule_state["end"] = at
            rec.update(result="stopped")
        else:  # set
            st = p.set
            changes = {}
            if st.growth is not None:
                changes["growth"] = st.growth.model_dump()
            if st.radius is not None:
                changes["radius"] = st.radius
            if st.twist is not None:
                changes["twist"] = st.twist
            spot.params = {**spot.params, **changes}
            if st.symbol is not None:
                spot.symbol = st.symbol
            shown = {**changes, **({"symbol": st.symbol} if st.symbol is not None else {})}
            rec.update(result=", ".join(f"{k}={v}" for k, v in shown.items()), set=shown)
        return rec


def format_record(rec: dict) -> str:
    """One derivation line: ``t=1.2 tip.1 [tip] rules.productions.0 split -> tip.1.1, tip.1.2``."""
    extra = ""
    if "azimuths" in rec:
        extra = " (azimuths " + ", ".join(f"{a:.1f}" for a in rec["azimuths"]) + " deg)"
    if rec.get("reason"):
        extra = f" ({rec['reason']})"
    if "among" in rec:
        extra += f" chosen among {', '.join(rec['among'])}"
    t = rec["t"]
    ts = f"{t:.6g}" if math.isfinite(t) else str(t)
    return f"t={ts} {rec['tool']} [{rec['symbol']}] {rec['rule']} {rec['action']} -> {rec['result']}{extra}"
