"""A run's state between steps, and its checkpoint: what ``--resume`` continues from.

A checkpoint (``checkpoint.npz`` in the run folder, written by :func:`growcli.output.state.save_checkpoint`)
holds the surface's arrays and, as JSON, the step, the random generator's state, the live tools,
the event and rule records, the solver totals since the last frame and the warnings: everything
:class:`RunState` holds, so a resumed run ends byte-identical to an uninterrupted one.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import recipe as rc
from .exitcodes import SetupError
from .output import runfolder
from .output import state as io
from .output import atomic
from .streams import Streams
from .surface import Surface

CHECKPOINT = runfolder.CHECKPOINT


@dataclass
class Totals:
    """Solver totals since the last frame (kept in the checkpoint: a run may stop between frames)."""

    iterations: int = 0
    seconds: float = 0.0
    stop: str = ""
    energy: float = float("nan")
    capped: int = 0  # steps whose solve ended on the iteration cap: not equilibria
    stalled: int = 0  # steps whose line search found no lower energy before the tolerances: not equilibria either
    escapes: int = 0  # saddles the solves left (growcli/mechanics/stability.py)
    lowest_curvature: float | None = None  # the last step's stability test (None: none ran)
    cut_steps: int = 0  # steps redone with their growth split after a failed solve (growcli/simulate.py)
    crossed_steps: int = 0  # steps kept although their solves added intersecting pairs (contact on)

    def add(self, rep) -> None:
        """Count one step's :class:`growcli.simulate.StepReport`."""
        self.iterations += rep.solve.iterations
        self.seconds += rep.seconds
        self.stop, self.energy = rep.solve.stop, rep.solve.energy
        self.capped += rep.solve.stop == "max_iterations"
        self.stalled += rep.solve.stop == "stalled"
        self.escapes, self.lowest_curvature = self.escapes + rep.solve.escapes, rep.solve.lowest_curvature
        self.cut_steps += rep.cuts > 0
        self.crossed_steps += rep.crossed > 0

    def as_json(self) -> dict:
        d = asdict(self)
        d["energy"] = d["energy"] if math.isfinite(d["energy"]) else None
        return d

    @classmethod
    def from_json(cls, d: dict | None) -> Totals:
        if not d:
            return cls()
        return cls(iterations=int(d["iterations"]), seconds=float(d["seconds"]), stop=str(d["stop"]),
                   energy=float("nan") if d["energy"] is None else float(d["energy"]), capped=int(d.get("capped", 0)),
                   stalled=int(d.get("stalled", 0)), escapes=int(d.get("escapes", 0)),
                   lowest_curvature=d.get("lowest_curvature"), cut_steps=int(d.get("cut_steps", 0)),
                   crossed_steps=int(d.get("crossed_steps", 0)))


@dataclass
class RunState:
    """Everything a run carries from one step to the next (and its checkpoint holds)."""

    surf: Surface
    tools: Any  # growcli.tools.ToolSet
    rng: Streams  # the run's named random streams (growcli/streams.py)
    step: int = 0  # the last step done
    since: Totals = field(default_factory=Totals)  # solver totals since the last frame
    events: list[dict] = field(default_factory=list)  # the events' records (``events`` in the manifest)
    rules: list[dict] = field(default_factory=list)  # the rules' derivation (growcli/rules.py)
    warnings: list[str] = field(default_factory=list)  # frames that self-intersect or did not reach equilibrium


def save_state(out_dir: Path, st: RunState) -> None:
    """Write ``st`` as the run folder's checkpoint (atomically: a kill leaves the previous one)."""
    io.save_checkpoint(out_dir / CHECKPOINT, _checkpoint_arrays(st.surf),
                       {"step": st.step, "rng": st.rng.state(), "tools": st.tools.state(),
                        "events": st.events, "derivation": st.rules, "since": st.since.as_json(),
                        "warnings": st.warnings})


def manifest_matches(manifest: dict, recipe: rc.Recipe) -> bool:
    """Whether a run folder's manifest (as a dict) was written for this recipe file and these
    resolved parameters: the condition to resume it (``--resume``, and ``growcli batch``)."""
    return (manifest.get("recipe_sha256") == recipe.sha256
            and manifest.get("parameters") == json.loads(json.dumps(recipe.resolved())))


def resumable(recipe: rc.Recipe, out_dir: Path, manifest_path: Path) -> bool:
    """Whether ``--resume`` continues a checkpoint; False when there is none to continue (no run
    started, or one stopped before its first checkpoint, whose own files are then removed): the
    run starts afresh, as the uninterrupted one did. Raises :class:`SetupError` for a folder that
    holds a run this one cannot continue."""
    if not manifest_path.is_file():
        return False
    if (out_dir / CHECKPOINT).is_file():
        return True
    try:
        data = json.loads(manifest_path.read_text(encoding="utf-8"))
    except ValueError:
        return True  # resume says what is wrong
    if not isinstance(data, dict) or not manifest_matches(data, recipe) or data.get("status") in io.FINISHED:
        return True  # resume says what is wrong
    runfolder.remove_owned(out_dir, runfolder.check_run_folder(out_dir, recipe.name))
    return False


def resume(recipe: rc.Recipe, out_dir: Path, manifest_path: Path) -> tuple[RunState, io.Manifest]:
    """The state of the run folder's checkpoint, and its manifest marked running again; raises
    :class:`SetupError` for a folder this recipe cannot continue."""
    from .tools.toolset import ToolSet

    try:
        manifest = io.Manifest.load(manifest_path)
        data = manifest.as_dict()
        if data["status"] in io.FINISHED:  # before the checkpoint: output.final_only removes it at the end
            raise SetupError(f"--resume: {out_dir} is already complete")
        arrays, meta = io.load_checkpoint(out_dir / CHECKPOINT)
    except (FileNotFoundError, ValueError) as e:
        raise SetupError(f"--resume: {e}") from e
    if not manifest_matches(data, recipe):
        raise SetupError("--resume: the recipe or its overrides changed since the run started")
    atomic.remove_temps(out_dir)  # the killed write's, so the folder ends as an uninterrupted run's
    surf = _surface_from_checkpoint(arrays)
    tools = ToolSet.restore(recipe, meta["tools"])
    rng = Streams(recipe.seed)
    try:
        rng.restore(meta["rng"])
    except ValueError as e:
        raise SetupError(f"--resume: {e}") from e
    manifest.resume()
    st = RunState(surf=surf, tools=tools, rng=rng, step=int(meta["step"]), since=Totals.from_json(meta.get("since")),
                  events=list(meta["events"]),
                  rules=list(meta.get("derivation", [])), warnings=list(meta.get("warnings", [])))
    return st, manifest


def _checkpoint_arrays(surf: Surface) -> dict[str, np.ndarray]:
    arrays = {"V": surf.V, "F": surf.F, "rest_len": surf.rest_len, "rest_H": surf.rest_H,
              "rest_b": surf.rest_form(), "anchor_face": surf.anchor_face, "anchor_bary": surf.anchor_bary}
    for k, v in surf.fields.items():
        arrays["field." + k.replace(":", "..")] = np.asarray(v)
    return arrays


def _surface_from_checkpoint(arrays: dict[str, np.ndarray]) -> Surface:
    fields = {k[len("field."):].replace("..", ":"): v for k, v in arrays.items() if k.startswith("field.")}
    # a checkpoint written before the rest form existed: None, its isotropic b̄ = H̄ ā
    return Surface(V=arrays["V"], F=arrays["F"], rest_len=arrays["rest_len"], rest_H=arrays["rest_H"],
                   rest_b=arrays.get("rest_b"), fields=fields, anchor_face=arrays["anchor_face"],
                   anchor_bary=arrays["anchor_bary"])
