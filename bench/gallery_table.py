"""The cost table of docs/gallery.md from a `make gallery` run: one row per recipe, read from each
run's manifest and the wall times in outputs/gallery/timings.txt.

    .venv/bin/python bench/gallery_table.py [outputs/gallery]

Iterations, escapes and cut steps are summed over every step of the run (a frame's entry counts the
steps since the previous frame); intersections is the largest count over the frames.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path


def rows(root: Path):
    walls = {}
    for line in (root / "timings.txt").read_text().splitlines():
        m = re.match(r"(\S+): ([0-9.]+) s wall", line)
        if m:
            walls[m[1]] = float(m[2])
    for name, wall in walls.items():
        man = json.loads((root / name / "manifest.json").read_text())
        frames = man["frames"]
        t = man["parameters"]["time"]
        steps = round(t["duration"] / t["step"])
        mean_v = sum(f["vertices"] for f in frames) / len(frames)
        yield {
            "recipe": name, "wall": wall, "steps": steps, "mean_v": mean_v, "final_v": frames[-1]["vertices"],
            "per": wall / steps / (mean_v / 1000.0), "iters": sum(f["iterations"] for f in frames) / steps,
            "capped": sum(f.get("capped_steps", 0) for f in frames), "cut": sum(f.get("cut_steps", 0) for f in frames),
            "escapes": sum(f.get("escapes", 0) for f in frames),
            "inter": max((f.get("intersections") or 0) for f in frames), "status": man["status"],
        }


def main(argv: list[str]) -> int:
    root = Path(argv[0] if argv else "outputs/gallery")
    print("| recipe | wall (s) | steps | mean vertices | final vertices | s / step / 1k vertices | iterations / step "
          "| capped steps | cut steps | escapes | intersections | status |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    total = 0.0
    for r in rows(root):
        total += r["wall"]
        print(f"| `{r['recipe']}` | {r['wall']:.1f} | {r['steps']} | {r['mean_v']:.0f} | {r['final_v']} | {r['per']:.3f} "
              f"| {r['iters']:.0f} | {r['capped']} | {r['cut']} | {r['escapes']} | {r['inter']} | `{r['status']}` |")
    print(f"\ntotal wall: {total:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
