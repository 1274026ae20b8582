"""Atomic file writes: a reader sees the previous complete file or the new one, never a part.

The bytes go to a temporary file in the destination's folder, which is fsynced and then renamed over
the destination (``os.replace``). A failure (full disk, exception, kill) leaves the previous file
untouched and no temporary file behind, except after a kill, which leaves a hidden
``.NAME.*.tmp*`` file, never a half-written output. Parent folders are created as needed.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

__all__ = ["atomic_write", "atomic_write_bytes", "atomic_write_json", "before_writes", "is_temp", "remove_temps"]


def _file_mode() -> int:
    """Mode for new files, ``0o666`` less the umask (``mkstemp`` alone would give ``0o600``)."""
    try:  # read the umask without changing it (os.umask would, briefly, for every thread)
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (not possible on every platform: best effort)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# atomic_write's temporary name: "." + the final name + mkstemp's 8 random characters + ".tmp" +
# the final suffix; matched exactly, so cleaning up never removes a file growcli did not make.
_TEMP = re.compile(r"^\.(?P<name>.+)\.[A-Za-z0-9_]{8}\.tmp(?P<suffix>\.[^.]*)?$")


def is_temp(path) -> bool:
    """Whether ``path`` is a temporary file left by an :func:`atomic_write` that was killed."""
    m = _TEMP.match(Path(path).name)
    return m is not None and Path(m["name"]).suffix == (m["suffix"] or "")


def remove_temps(folder) -> list[Path]:
    """Delete the temporary files killed :func:`atomic_write` calls left under ``folder``.

    Returns
    -------
    list of Path
        The files removed.
    """
    gone = [p for p in sorted(Path(folder).rglob(".*")) if p.is_file() and not p.is_symlink() and is_temp(p)]
    for p in gone:
        p.unlink()
    return gone


_WATCHERS: list[Callable[[Path], None]] = []


@contextlib.contextmanager
def before_writes(callback: Callable[[Path], None]) -> Iterator[None]:
    """While the context lasts, ``callback(path)`` is told of every :func:`atomic_write` before it
    starts: how a run lists in its manifest every file it writes (growcli/output/runfolder.py), whichever
    writer writes it. An exception from ``callback`` stops the write."""
    _WATCHERS.append(callback)
    try:
        yield
    finally:
        _WATCHERS.remove(callback)


def atomic_write(path, write: Callable[[Path], None]) -> None:
    """Produce the file ``path`` atomically with ``write(tmp)``, which writes to the path ``tmp``.

    ``tmp`` is a new empty file in the same folder, with the same suffix as ``path`` (so writers
    that pick a format from the extension, such as OpenImageIO, pick the right one). After
    ``write`` returns, ``tmp`` is fsynced and renamed to ``path``. If anything raises, ``tmp`` is
    removed and ``path`` is left as it was.

    Parameters
    ----------
    path : str or os.PathLike
        Destination; its folder is created if missing.
    write : callable
        ``write(tmp: Path) -> None``.
    """
    path = Path(path)
    for watch in list(_WATCHERS):
        watch(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    tmp = Path(tmp_name)
    try:
        os.fchmod(fd, _file_mode())
        os.close(fd)
        fd = -1
        write(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        os.fsync(fd)
        os.close(fd)
        fd = -1
        os.replace(tmp, path)
    except BaseException as e:
        if fd >= 0:
            os.close(fd)
        tmp.unlink(missing_ok=True)
        if isinstance(e, OSError) and e.errno is not None and e.filename is None:
            e.filename = str(path)  # a write or an fsync met the full disk: say where
        raise
    _fsync_dir(path.parent)


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_write`)."""
    data = bytes(data)

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            f.write(data)

    atomic_write(path, write)


def atomic_write_json(path, obj) -> None:
    """Write ``obj`` as strict JSON (sorted keys, indent 2, trailing newline) atomically.

    Raises
    ------
    ValueError
        If ``obj`` holds NaN or infinity, which JSON cannot represent.
    TypeError
        If ``obj`` holds something JSON cannot represent.
    """
    text = json.dumps(obj, sort_keys=True, indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    atomic_write_bytes(path, text.encode("utf-8"))
