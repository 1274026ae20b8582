"""Run state on disk: checkpoints and the run manifest.

Mesh formats, frame and LOD names live in :mod:`growcli.output.meshfile`, atomic writes in
:mod:`growcli.output.atomic`. Checkpoints are zip archives with fixed timestamps, so the same
state gives the same bytes.
"""

from __future__ import annotations

import json
import math
import os
import platform
import re
import zipfile
from collections.abc import Mapping
from io import BytesIO
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StringConstraints, ValidationError, model_validator

from .atomic import atomic_write_bytes, atomic_write_json

__all__ = [
    "FINISHED",
    "FrameModel",
    "MANIFEST_VERSION",
    "Manifest",
    "ManifestModel",
    "load_checkpoint",
    "save_checkpoint",
    "validate_manifest",
    "versions",
]

#: Version of the manifest layout documented in ``docs/manifest.md``.
MANIFEST_VERSION = 1
_CHECKPOINT_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*")
_META_KEY = "__meta__"
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)  # earliest zip timestamp: fixed, so archives are reproducible


# --------------------------------------------------------------------------------------------------
# Checkpoints
# --------------------------------------------------------------------------------------------------


def save_checkpoint(path, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> None:
    """Save the full state of a run, atomically and reproducibly, as an ``.npz`` archive.

    Parameters
    ----------
    path : str or os.PathLike
    arrays : dict of str to ndarray
        Stored with their dtype and shape unchanged (the engine's float64 state stays float64), so
        :func:`load_checkpoint` gives them back bit for bit. Names: letters, digits, ``_ . -``;
        ``__meta__`` is reserved. Object arrays are refused.
    meta : dict
        JSON data (step index, tool state, ``Generator.bit_generator.state``, ...), stored in the
        archive as the UTF-8 JSON member ``__meta__`` (sorted keys; big integers are exact).

    Notes
    -----
    The archive is a plain uncompressed ``np.savez``-compatible zip whose members carry a fixed
    timestamp, in sorted name order, so the same state always gives the same bytes.
    """
    text = json.dumps(dict(meta), sort_keys=True, allow_nan=False, separators=(",", ":"))
    members: dict[str, np.ndarray] = {}
    for key in sorted(arrays):
        if not isinstance(key, str) or not _CHECKPOINT_KEY.fullmatch(key) or key == _META_KEY:
            expected = f"letters, digits, _ . - (and not {_META_KEY})"
            raise ValueError(f"checkpoint array name {key!r}: expected {expected}")
        arr = np.asarray(arrays[key])
        if arr.dtype.hasobject:
            raise ValueError(f"checkpoint array {key!r} has dtype {arr.dtype}: only plain arrays are stored")
        members[key] = arr
    members[_META_KEY] = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)

    buf = BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for key, arr in members.items():
            member = BytesIO()
            # C order whatever the input layout (ascontiguousarray would turn 0-d arrays into 1-d)
            np.lib.format.write_array(member, np.asarray(arr, order="C"), allow_pickle=False)
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_EPOCH)
            info.create_system = 3  # unix, whatever the host: same bytes everywhere
            info.external_attr = 0o644 << 16
            zf.writestr(info, member.getvalue())
    atomic_write_bytes(path, buf.getvalue())


def load_checkpoint(path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a checkpoint written by :func:`save_checkpoint`.

    Returns
    -------
    arrays : dict of str to ndarray
        Bit-identical to what was saved.
    meta : dict

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file is not a growcli checkpoint.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such checkpoint")
    if not zipfile.is_zipfile(path):  # np.load would try to unpickle anything else
        raise ValueError(f"{path}: not a growcli checkpoint (not an npz archive)")
    try:
        with np.load(path, allow_pickle=False) as z:
            names = z.files
            if _META_KEY not in names:
                raise ValueError(f"{path}: not a growcli checkpoint (no {_META_KEY} member)")
            arrays = {k: z[k] for k in names if k != _META_KEY}
            meta = json.loads(z[_META_KEY].tobytes().decode("utf-8"))
    except (OSError, zipfile.BadZipFile, EOFError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable growcli checkpoint: {exc}") from exc
    return arrays, meta


# --------------------------------------------------------------------------------------------------
# Manifest
# --------------------------------------------------------------------------------------------------


def versions() -> dict[str, str]:
    """Versions of growcli, Python and every library that shapes a run's results, and the platform.

    Returns
    -------
    dict of str to str
        Keys ``growcli, python, numpy, scipy, numba, trimesh, fast_simplification, OpenImageIO,
        platform``; ``"not installed"`` for a missing library.
    """
    from importlib.metadata import PackageNotFoundError, version

    from .. import __version__

    out = {"growcli": __version__, "python": platform.python_version()}
    for key, dist in (
        ("numpy", "numpy"),
        ("scipy", "scipy"),
        ("numba", "numba"),
        ("trimesh", "trimesh"),
        ("fast_simplification", "fast-simplification"),
        ("OpenImageIO", "OpenImageIO"),
    ):
        try:
            out[key] = version(dist)
        except PackageNotFoundError:
            out[key] = "not installed"
    out["platform"] = f"{platform.system()}-{platform.machine()}"
    return out


_Status = Literal["running", "done", "done_with_warnings", "failed", "interrupted"]
# A run that ended normally: plain, or with warnings (extra.warnings says what, e.g. frames whose
# mesh self-intersects).
FINISHED = ("done", "done_with_warnings")
# A path relative to the manifest's folder, with POSIX separators.
_RelPath = Annotated[str, StringConstraints(pattern=r"^[^/\\][^\\]*$")]


class FrameModel(BaseModel):
    """One written frame. Keys beyond these are extra data the run chose to record."""

    model_config = ConfigDict(extra="allow", strict=True)

    index: int = Field(ge=1)
    time: float
    path: _RelPath
    vertices: int = Field(ge=0)
    faces: int = Field(ge=0)
    energy: float | None
    iterations: int = Field(ge=0)
    stop: str
    seconds: float = Field(ge=0)


def _text(s: str) -> str:
    """``s`` as valid UTF-8 text: a file name or argument that is not UTF-8 reaches Python with
    surrogate escapes, which JSON cannot carry; each undecodable byte becomes U+FFFD (the recipe
    itself stays identified by its SHA-256)."""
    return s.encode("utf-8", "surrogateescape").decode("utf-8", "replace")


class ManifestModel(BaseModel):
    """Schema of ``manifest.json`` (documented field by field in ``docs/manifest.md``)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    manifest_version: Literal[1]
    name: str = Field(min_length=1)
    status: _Status
    reason: str | None
    recipe_path: _RelPath
    recipe_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    seed: int = Field(ge=0)
    parameters: dict[str, Any]
    versions: dict[str, str]
    command: list[str]
    final: _RelPath | None
    frames: list[FrameModel]
    extra: dict[str, Any]
    # every file the run wrote in its folder, listed before it is written: what a rerun may move
    # (growcli/output/runfolder.py); absent in manifests from before the list
    files: list[_RelPath] = Field(default_factory=list)

    @model_validator(mode="after")
    def _consistent(self):
        indices = [f.index for f in self.frames]
        if any(b <= a for a, b in zip(indices, indices[1:])):
            raise ValueError("frames must be in strictly increasing index order")
        if self.status in FINISHED and self.final is None:
            raise ValueError("a done run must name its final mesh")
        if self.status in ("failed", "interrupted") and not self.reason:
            raise ValueError(f"a{'n' * (self.status == 'interrupted')} {self.status} run must give a reason")
        if self.status not in ("failed", "interrupted") and self.reason is not None:
            raise ValueError(f"reason is only set on a failed or interrupted run (status is {self.status})")
        return self


def validate_manifest(obj) -> list[str]:
    """Check a loaded ``manifest.json`` against :class:`ManifestModel`.

    Returns
    -------
    list of str
        One ``field.path: what is wrong`` message per problem; empty if the manifest is valid.
    """
    try:
        ManifestModel.model_validate(obj)
    except ValidationError as exc:
        errors = []
        for e in exc.errors():
            where = ".".join(str(p) for p in e["loc"]) or "manifest"
            errors.append(f"{where}: {e['msg']}")
        return errors
    return []


_FRAME_KEYS = frozenset(FrameModel.model_fields)


class Manifest:
    """``manifest.json`` of one run, rewritten atomically at every change so it is valid JSON at
    every moment.

    Paths given to it (``recipe_path``, frame ``path``, ``final`` and any ``os.PathLike`` inside
    ``extra`` data) are read the way ``open`` reads them (relative to the current folder) and
    stored relative to the manifest's folder, with ``/`` separators, so a run folder can be moved.
    Non-finite numbers (a diverged energy) are stored as ``null``; numpy scalars and arrays become
    JSON numbers and lists.

    Parameters
    ----------
    path : str or os.PathLike
        Where ``manifest.json`` goes; written at once with status ``running``.
    name : str
        Run name.
    recipe_path : str or os.PathLike
    recipe_sha256 : str
        SHA-256 (hex) of the recipe file's bytes.
    seed : int
    parameters : dict
        The fully resolved recipe (every default filled in).
    versions : dict of str to str
        Usually :func:`versions`.
    command : list of str
        The command line, e.g. ``["growcli", "run", "recipes/demo.yaml", "--seed", "3"]``.
    """

    def __init__(self, path, *, name, recipe_path, recipe_sha256, seed, parameters: dict, versions: dict,
                 command: list[str]):  # fmt: skip
        self.path = Path(path)
        self._data: dict[str, Any] = {
            "manifest_version": MANIFEST_VERSION,
            "name": name,
            "status": "running",
            "reason": None,
            "recipe_path": self._rel(recipe_path),
            "recipe_sha256": recipe_sha256,
            "seed": seed,
            "parameters": self._json(parameters),
            "versions": self._json(versions),
            "command": [_text(str(c)) for c in command],
            "final": None,
            "frames": [],
            "extra": {},
            "files": [],
        }
        self._write()

    # -- reading ---------------------------------------------------------------------------------

    @classmethod
    def load(cls, path) -> Manifest:
        """Open an existing manifest (for ``--resume``); later calls keep appending to it.

        Raises
        ------
        FileNotFoundError
            If there is no file at ``path``.
        ValueError
            If it is not JSON or does not match the schema (all problems listed).
        """
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ValueError(f"{path}: not a JSON manifest: {exc}") from exc
        errors = validate_manifest(data)
        if errors:
            raise ValueError(f"{path}: invalid manifest:\n  " + "\n  ".join(errors))
        self = cls.__new__(cls)
        self.path, self._data = path, data
        return self

    @property
    def status(self) -> str:
        """``running``, ``done``, ``done_with_warnings``, ``failed`` or ``interrupted``."""
        return self._data["status"]

    @property
    def frames(self) -> list[dict[str, Any]]:
        """The frame entries, in index order (copies)."""
        return json.loads(json.dumps(self._data["frames"]))

    def as_dict(self) -> dict[str, Any]:
        """The whole manifest as JSON data (a copy)."""
        return json.loads(json.dumps(self._data))

    # -- changes ---------------------------------------------------------------------------------

    def add_frame(self, *, index, time, path, vertices, faces, energy, iterations, stop, seconds, **extra):
        """Record a written frame and rewrite the manifest.

        Frames stay sorted by index; a frame whose index is already recorded (a resumed run
        redoing it) replaces the old entry. Keyword arguments beyond the documented ones are stored
        in the frame entry as they are (after JSON conversion). The status becomes ``running``.
        """
        clash = _FRAME_KEYS & extra.keys()
        if clash:  # cannot happen through keywords, but a **dict could carry them twice
            raise ValueError(f"extra frame keys clash with standard ones: {sorted(clash)}")
        entry = {
            "index": int(index),
            "time": self._number(time),
            "path": self._rel(path),
            "vertices": int(vertices),
            "faces": int(faces),
            "energy": self._number(energy),
            "iterations": int(iterations),
            "stop": str(stop),
            "seconds": self._number(seconds),
        }
        entry.update(self._json(extra))
        frames = [f for f in self._data["frames"] if f["index"] != entry["index"]]
        frames.append(entry)
        frames.sort(key=lambda f: f["index"])
        self._data.update(frames=frames, status="running", reason=None, final=None)
        self._write()

    def finish(self, final, *, extra: dict | None = None, warnings: list[str] | None = None) -> None:
        """Mark the run ``done`` with its final mesh path; ``extra`` (LOD and preview paths,
        totals, ...) is merged into the manifest's ``extra`` object. With ``warnings`` the status is
        ``done_with_warnings`` and they are stored in ``extra.warnings``."""
        extra = dict(extra or {})
        if warnings:
            extra["warnings"] = list(warnings)
        self._data["extra"].update(self._json(extra))
        self._data.update(status="done_with_warnings" if warnings else "done", reason=None, final=self._rel(final))
        self._write()

    def interrupt(self, reason: str) -> None:
        """Mark the run ``interrupted`` (stopped by a signal, resumable): ``reason`` says by what."""
        reason = str(reason).strip()
        if not reason:
            raise ValueError("an interrupted run needs a reason")
        self._data.update(status="interrupted", reason=reason, final=None)
        self._write()

    def resume(self) -> None:
        """Mark a run that ``--resume`` continues ``running`` again."""
        self._data.update(status="running", reason=None, final=None)
        self._write()

    def fail(self, reason: str, *, extra: dict | None = None) -> None:
        """Mark the run ``failed`` with a reason; frames already recorded are kept, and ``extra``
        (what the run learnt before failing, e.g. its derivation) is merged into ``extra``."""
        reason = str(reason).strip()
        if not reason:
            raise ValueError("a failed run needs a reason")
        self._data["extra"].update(self._json(dict(extra or {})))
        self._data.update(status="failed", reason=reason, final=None)
        self._write()

    def claim(self, path) -> None:
        """List ``path`` in ``files`` (rewriting the manifest) when it is a new file inside the
        manifest's folder: called before the file is written (:func:`growcli.output.atomic.before_writes`),
        so the list is never short of a file on disk."""
        p = os.path.abspath(path)
        base = os.path.abspath(self.path.parent)
        if p == os.path.abspath(self.path) or not p.startswith(base + os.sep):
            return
        rel = self._rel(p)
        files = self._data.setdefault("files", [])
        if rel not in files:
            files.append(rel)
            files.sort()
            self._write()

    # -- helpers ---------------------------------------------------------------------------------

    def _write(self) -> None:
        errors = validate_manifest(self._data)
        if errors:  # a bug in the caller: refuse to write a manifest that breaks its own schema
            raise ValueError("manifest would be invalid:\n  " + "\n  ".join(errors))
        atomic_write_json(self.path, self._data)

    def _rel(self, p) -> str:
        base = os.path.abspath(self.path.parent)
        return _text(Path(os.path.relpath(os.path.abspath(p), base)).as_posix())

    @staticmethod
    def _number(x) -> float | None:
        x = float(x)
        return x if math.isfinite(x) else None

    def _json(self, obj):
        """JSON-ready copy of ``obj`` (see the class notes)."""
        if isinstance(obj, Mapping):
            return {str(k): self._json(v) for k, v in obj.items()}
        if isinstance(obj, (list, tuple)):
            return [self._json(v) for v in obj]
        if isinstance(obj, np.ndarray):
            return self._json(obj.tolist())
        if isinstance(obj, os.PathLike):
            return self._rel(obj)
        if isinstance(obj, (bool, np.bool_)):
            return bool(obj)
        if isinstance(obj, (int, np.integer)):
            return int(obj)
        if isinstance(obj, (float, np.floating)):
            return self._number(obj)
        if isinstance(obj, str):
            return _text(obj)
        if obj is None:
            return obj
        raise TypeError(f"cannot store {type(obj).__name__} {obj!r} in the manifest")
