"""What a batch folder holds (growcli/batch/__init__.py): the journal of finished attempts, each
file's size and SHA-256, the state a rerun finds each variant in, the summary and the contact sheet."""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .. import recipe as rc
from ..output import atomic
from ..output import state as io
from ..output.contact_sheet import Tile, write_contact_sheet
from .plan import Plan, Variant

RECORDS = "batch.jsonl"
SUMMARY = "batch_summary.json"
LOCK = ".batch.lock"
CONTACT_SHEET = "contact_sheet.png"


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def file_records(folder: Path) -> dict[str, dict[str, Any]]:
    """Size and SHA-256 of every file under ``folder`` (relative POSIX paths, sorted)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() and not atomic.is_temp(p):
            out[p.relative_to(folder).as_posix()] = {"size": p.stat().st_size, "sha256": sha256_file(p)}
    return out


def verify_files(folder: Path, files: dict[str, dict[str, Any]]) -> str:
    """Why the files recorded for ``folder`` do not match what is there ('' when they all do)."""
    for rel, want in files.items():
        p = folder / rel
        if not p.is_file():
            return f"{rel} is missing"
        if p.stat().st_size != want["size"]:
            return f"{rel} has {p.stat().st_size} bytes, {want['size']} recorded"
        if sha256_file(p) != want["sha256"]:
            return f"{rel} does not match its recorded SHA-256"
    return ""


def append_record(path: Path, record: dict[str, Any]) -> None:
    """Append one JSON line with a single ``write`` on an O_APPEND descriptor, then fsync: a
    reader sees whole lines only (an interrupted write leaves at most a torn last line, which
    :func:`read_records` skips)."""
    line = (json.dumps(record, sort_keys=True, allow_nan=False, ensure_ascii=False) + "\n").encode("utf-8")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        # A torn line from an earlier crash would swallow this one: start on a fresh line.
        if os.fstat(fd).st_size > 0:
            with open(path, "rb") as f:
                f.seek(-1, os.SEEK_END)
                if f.read(1) != b"\n":
                    line = b"\n" + line
        os.write(fd, line)
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def batch_lock(root: Path):
    """An exclusive lock on the batch folder, held across processes (shards) on one file system."""
    fd = os.open(root / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def read_records(path: Path) -> dict[int, dict[str, Any]]:
    """The latest record of each variant in ``batch.jsonl`` (unreadable lines are skipped)."""
    latest: dict[int, dict[str, Any]] = {}
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        return latest
    for line in text.splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(rec, dict) and isinstance(rec.get("index"), int):
            latest[rec["index"]] = rec
    return latest


def manifest_status(folder: Path) -> dict[str, Any] | None:
    try:
        return json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def variant_state(plan: Plan, v: Variant, recipes: Mapping[int, rc.Recipe], records: dict[int, dict]) -> tuple[str, str]:
    """(state, detail): ``done`` (verified), ``adopt`` (a finished run without a record),
    ``corrupt`` (finished but its files changed, or a run of other parameters), ``partial``,
    ``failed`` or ``missing``. ``recipes`` is read only for a folder that holds a finished run."""
    folder = plan.root / v.folder
    m = manifest_status(folder)
    rec = records.get(v.index)
    if m is None:
        if rec is not None and rec.get("status") == "failed":
            return "failed", rec.get("reason") or ""
        return ("partial", "no manifest") if folder.exists() else ("missing", "")
    if m.get("status") in io.FINISHED:
        if not compatible(m, recipes[v.index]):
            return "corrupt", "it holds a finished run of other parameters or another seed"
        if rec is not None and rec.get("status") == "done" and rec.get("seed") == v.seed:
            problem = verify_files(folder, rec.get("files", {}))
            return ("corrupt", problem) if problem else ("done", "")
        return "adopt", "finished run without a batch record"
    if m.get("status") == "failed":
        return "failed", m.get("reason") or ""
    return "partial", "interrupted run"


def compatible(manifest: dict, recipe: rc.Recipe) -> bool:
    from ..checkpoint import manifest_matches  # the engine is imported in the workers only

    return manifest_matches(manifest, recipe)


def summarise(plan: Plan, records: dict[int, dict], started: float, ran: int, workers: int,
              scheduler: str) -> dict:  # fmt: skip
    variants = []
    failed = []
    for v in plan.variants:
        rec = records.get(v.index)
        status = rec["status"] if rec is not None and rec.get("seed") == v.seed else "missing"
        variants.append({"index": v.index, "folder": v.folder, "seed": v.seed, "status": status})
        if status == "failed":
            failed.append({"index": v.index, "folder": v.folder, "reason": rec.get("reason")})
    seconds = time.time() - started
    return {
        "name": plan.name, "recipe": str(plan.recipe_path), "recipe_sha256": plan.sha256,
        "batch_seed": plan.batch_seed, "points": plan.points, "replicas": plan.replicas,
        "total": len(plan.variants), "selected": len(plan.selected),
        "done": sum(x["status"] == "done" for x in variants), "failed": failed,
        "missing": [x["index"] for x in variants if x["status"] == "missing"],
        "this_run": {"ran": ran, "seconds": round(seconds, 3), "workers": workers, "scheduler": scheduler,
                     "variants_per_minute": round(60.0 * ran / seconds, 3) if ran and seconds > 0 else None},
        "variants": variants,
    }


def contact_sheet(plan: Plan, path: Path, tile: int = 128, use_font: bool = True) -> Path:
    """Every variant's preview in a grid (:func:`growcli.output.contact_sheet.write_contact_sheet`), labelled
    ``v0017`` and its seed; missing or failed variants are dark tiles."""
    tiles = [Tile(v.index, v.folder, v.seed, plan.root / v.folder, manifest_status(plan.root / v.folder))
             for v in plan.variants]
    return write_contact_sheet(tiles, path, tile, use_font)
