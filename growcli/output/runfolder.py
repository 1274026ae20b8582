"""A run folder is owned: one process at a time writes into it, and a rerun moves or deletes only
the files an earlier run wrote.

* :class:`FolderLock` is an advisory ``fcntl.flock`` on ``DIR/<name>/.growcli.lock``, taken before
  anything in the folder is read, moved or written and held for the run's life; the file says who
  holds it (pid, host), so a second run or ``--resume`` is refused naming the holder.
* :func:`owned_files` is what a manifest says its run wrote (its ``files`` list; for an older
  manifest, the paths it names), each resolved inside the folder: a manifest is input too, and a
  path in it that leads outside (``../../victim/x``) is refused, never followed.
* :func:`set_aside` moves an earlier run's files to ``DIR/<name>.previous/`` and refuses when the
  folder (or the ``.previous`` one it would replace) holds anything else: a user's notes, a batch.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import socket
from pathlib import Path

from .atomic import is_temp

LOCK = ".growcli.lock"
MANIFEST = "manifest.json"
CHECKPOINT = "checkpoint.npz"
PREVIOUS = ".previous"


class FolderRefused(Exception):
    """The folder cannot be used as asked (held by another process, or holding files no run of
    this recipe wrote): exit 2 with the message."""


def inside(root: Path, rel: str, what: str) -> Path:
    """``root / rel`` when it resolves inside ``root`` (symbolic links followed); raises
    :class:`FolderRefused` naming ``what`` otherwise."""
    if not isinstance(rel, str) or not rel or os.path.isabs(rel):
        raise FolderRefused(f"{what}: {rel!r} is not a path inside {root}: refusing to follow it")
    base = Path(os.path.realpath(root))
    p = Path(os.path.realpath(base / rel))
    if p != base and base not in p.parents:
        raise FolderRefused(f"{what}: {rel!r} leads outside {root}: refusing to follow it")
    return root / rel


class FolderLock:
    """Hold ``folder/.growcli.lock`` (creating the folder) while the context lasts.

    Raises :class:`FolderRefused` at once when another process holds it. On release the lock file
    is removed, and the folder too when this lock made it and it is left empty (a run refused at
    setup leaves nothing behind)."""

    def __init__(self, folder: Path, what: str = "growcli run"):
        self.folder, self.what = Path(folder), what
        self.made: list[Path] = []
        self.fd = -1

    def __enter__(self) -> FolderLock:
        folder = self.folder
        if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
            raise FolderRefused(f"{folder} exists and is not a folder: refusing to write into it; choose another -o")
        for p in [p for p in (folder, *folder.parents) if not p.exists()][::-1]:  # outermost first
            try:
                p.mkdir()
                self.made.append(p)
            except FileExistsError:
                pass
        path = folder / LOCK
        while True:  # the file may be removed by its holder between our open and our flock
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                os.close(fd)
                if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
                    raise
                raise FolderRefused(f"{folder} is in use by {holder(path)}: refusing to write into it; "
                                    "wait for it to finish or choose another -o") from None
            try:
                same = os.stat(path, follow_symlinks=False).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "command": self.what}).encode())
        self.fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self.fd < 0:
            return
        try:
            (self.folder / LOCK).unlink(missing_ok=True)  # still ours: removed before the lock is let go
            for p in reversed(self.made):  # the folders this lock made, left empty
                try:
                    p.rmdir()
                except OSError:
                    break
        finally:
            os.close(self.fd)
            self.fd = -1


def holder(path: Path) -> str:
    """Who holds the lock file ``path``, in words."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return f"{data.get('command', 'growcli')} (pid {int(data['pid'])} on host {data['host']})"
    except (OSError, ValueError, KeyError, TypeError):
        return "another growcli process"


def _load(folder: Path) -> dict | None:
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def owned_files(folder: Path, manifest: dict) -> set[str]:
    """Relative POSIX paths of the files the run of ``manifest`` wrote in ``folder`` (the manifest
    and checkpoint included), each checked to resolve inside ``folder``."""
    names: set[str] = {MANIFEST, CHECKPOINT}
    listed = manifest.get("files")
    if isinstance(listed, list):
        names.update(x for x in listed if isinstance(x, str))
    else:  # a manifest from before the list: the paths it names
        extra = manifest.get("extra") if isinstance(manifest.get("extra"), dict) else {}
        for fr in manifest.get("frames") or []:
            if isinstance(fr, dict):
                names.update(x for x in [fr.get("path"), *(fr.get("files") or [])] if isinstance(x, str))
        for x in [manifest.get("final"), *(extra.get("outputs") or []), *(extra.get("lods") or []), extra.get("preview")]:
            if isinstance(x, str):
                names.add(x)
    for rel in names:
        inside(folder, rel, f"{folder / MANIFEST}: files")
    return {Path(os.path.normpath(rel)).as_posix() for rel in names}


def _strays(folder: Path, owned: set[str]) -> list[str]:
    """What ``folder`` holds beyond ``owned``, the lock and killed writes' temporaries."""
    keep_dirs = {p.as_posix() for rel in owned for p in Path(rel).parents if p != Path(".")}
    out = []
    for dirpath, dirnames, filenames in os.walk(folder):
        base = Path(dirpath).relative_to(folder)
        for d in list(dirnames):
            rel = (base / d).as_posix()
            if (Path(dirpath) / d).is_symlink() or rel not in keep_dirs:
                out.append(rel + "/")
                dirnames.remove(d)
        for f in filenames:
            rel = (base / f).as_posix()
            if rel == LOCK or rel in owned and not (Path(dirpath) / f).is_symlink() or is_temp(rel):
                continue
            out.append(rel)
    return sorted(out)


def check_run_folder(folder: Path, name: str) -> set[str]:
    """The files of the earlier run of ``name`` in ``folder``; raises :class:`FolderRefused` when
    the folder is not one, or holds anything that run did not write."""
    m = _load(folder)
    if m is None or m.get("name") != name:
        raise FolderRefused(f"{folder} is not an earlier growcli run of {name!r} (no manifest.json naming it): "
                            "refusing to move or delete it; choose another -o")
    owned = owned_files(folder, m)
    strays = _strays(folder, owned)
    if strays:
        shown = ", ".join(strays[:5]) + (f" and {len(strays) - 5} more" if len(strays) > 5 else "")
        raise FolderRefused(f"{folder} holds files no earlier run of {name!r} wrote ({shown}): refusing to move "
                            "or delete them; move them away or choose another -o")
    return owned


def remove_owned(folder: Path, owned: set[str]) -> None:
    """Delete ``owned`` files under ``folder`` and the folders they leave empty (never ``folder``)."""
    for rel in sorted(owned, reverse=True):
        p = folder / rel
        if p.is_file() and not p.is_symlink():
            p.unlink()
        for d in Path(rel).parents:
            if d == Path("."):
                break
            try:
                (folder / d).rmdir()
            except OSError:
                break


def clear(folder: Path, name: str) -> None:
    """Delete the files of an unfinished run of ``name`` in ``folder`` (a batch's partial attempt),
    and killed writes' temporaries; refuses (:class:`FolderRefused`) when it holds anything else."""
    with FolderLock(folder, "growcli batch (clearing a partial attempt)"):
        if any(p.name != LOCK and not is_temp(p.name) for p in folder.iterdir()):
            remove_owned(folder, check_run_folder(folder, name))
        for dirpath, _, filenames in os.walk(folder):
            for f in filenames:
                if is_temp(f):
                    (Path(dirpath) / f).unlink()


def set_aside(folder: Path, name: str) -> None:
    """Move the earlier run of ``name`` in ``folder`` (held locked by the caller) to
    ``<folder>.previous/``, deleting the run kept there before; temporaries of killed writes are
    removed. Refuses (:class:`FolderRefused`) before touching anything when either folder holds
    a file no run of ``name`` wrote."""
    if not any(p.name != LOCK and not is_temp(p.name) for p in folder.iterdir()):
        for p in folder.iterdir():
            if is_temp(p.name):
                p.unlink()
        return
    owned = check_run_folder(folder, name)
    prev = folder.with_name(folder.name + PREVIOUS)
    old: set[str] = set()
    if prev.exists() or prev.is_symlink():
        if prev.is_symlink() or not prev.is_dir():
            raise FolderRefused(f"{prev} is not an earlier growcli run of {name!r}: refusing to delete it; "
                                "choose another -o")
        old = check_run_folder(prev, name)
    with FolderLock(prev, "growcli run (setting an earlier run aside)"):
        remove_owned(prev, old)
        for dirpath, _, filenames in os.walk(prev):
            for f in filenames:
                if is_temp(f):
                    (Path(dirpath) / f).unlink()
        # the manifest last: until it moves, the folder still says which files are the run's
        for rel in sorted(owned - {MANIFEST}) + [MANIFEST]:
            src = folder / rel
            if not src.is_file():
                continue
            dst = prev / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
        remove_owned(folder, owned)  # the folders the moves left empty
        for dirpath, _, filenames in os.walk(folder):
            for f in filenames:
                if is_temp(f):
                    (Path(dirpath) / f).unlink()
