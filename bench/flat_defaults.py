"""A new user's plain disc recipes on defaults, self-contact off and on.

Each recipe is a unit disc (edge 0.06) with one tool and every solver field at its default; it is
run twice through ``growcli run`` (``contact.enabled`` false, then true) and the table gives the
status, the steps that ended capped, cut or crossed, the largest intersecting-pair count over the
frames and the wall time::

    .venv/bin/python bench/flat_defaults.py
"""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
import time
from pathlib import Path

from growcli.cli import main

HEAD = "mesh: {shape: disc, radius: 1.0, edge: 0.06}\ntime: {duration: 2.0, step: 0.1, frames: {every: 0.5}}\n"
RECIPES = {
    "rim growth": "tools:\n  - surface: {name: rim, region: {boundary: {within: 0.2}}, growth: {d1: 1.3, d2: 1.3}}\n",
    "centre spot": "tools:\n  - spot: {name: s, at: {point: [0, 0, 0]}, radius: 0.5, growth: {d1: 1.6, d2: 1.6}}\n",
    "isotropic bend": "tools:\n  - surface: {name: all, region: {all: true}, bend: 1.0}\n",
    "bend along x": "tools:\n  - surface: {name: all, region: {all: true}, frame: [1, 0, 0], "
                    "bend: {along: 2.0, across: 0.0}}\n",
}


def main_() -> None:
    print("| recipe | contact | status | capped | cut | crossed | max pairs | wall (s) |")
    print("| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for name, tools in RECIPES.items():
        for contact in (False, True):
            with tempfile.TemporaryDirectory() as tmp:
                path = Path(tmp) / "disc.yaml"
                path.write_text(f"name: disc\nseed: 1\n{HEAD}{tools}output: {{formats: [ply]}}\n")
                t0 = time.perf_counter()
                with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
                    code = main(["run", str(path), "-o", tmp, "--quiet", "--set", f"contact.enabled={str(contact).lower()}"])
                wall = time.perf_counter() - t0
                m = json.loads((Path(tmp) / "disc" / "manifest.json").read_text())
                fr = m["frames"]
                status = m["status"] if code == 0 else f"exit {code}"
                print(f"| {name} | {'on' if contact else 'off'} | {status} | {sum(f['capped_steps'] for f in fr)} | "
                      f"{sum(f['cut_steps'] for f in fr)} | {sum(f.get('crossed_steps', 0) for f in fr)} | "
                      f"{max((f['intersections'] for f in fr), default=0)} | {wall:.0f} |", flush=True)


if __name__ == "__main__":
    main_()
