"""The process exit codes of every growcli command (docs/batch.md, README), the two ways a run stops
short (:class:`SetupError`, exit 2; :class:`RunFailed`, exit 1), and the words for an
operating-system fault."""

from __future__ import annotations

import errno
import os
from enum import IntEnum
from typing import TypeGuard


class Exit(IntEnum):
    OK = 0
    FAILED = 1  # a run that failed (diverged, over a budget), or an internal error
    USAGE = 2  # a bad recipe, option or input file
    SOME_FAILED = 3  # growcli batch: some variants failed
    SYSTEM = 4  # the operating system refused: disk full, read-only file system, no permission, ...


class RunFailed(Exception):
    """A run that cannot go on (diverged, over a budget): exit 1 with the reason."""


class SetupError(Exception):
    """A recipe that validated but does not fit its mesh (exit 2)."""


# The faults a user can act on, in their words (the rest keep the system's own message).
_FAULTS = {
    errno.ENOSPC: "the disk is full",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.EROFS: "the file system is read-only",
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.EMFILE: "too many open files",
    errno.EIO: "an input/output error",
}


# An OSError with one of these is the user's path being wrong (exit 2); any other, the system refusing (4).
_USER_PATH = {errno.ENOENT, errno.ENOTDIR, errno.EISDIR, errno.ENAMETOOLONG, errno.EEXIST, errno.ELOOP,
              errno.ENXIO, errno.ENODEV, errno.EINVAL, errno.ENOTEMPTY}


def os_error_exit(e: OSError) -> Exit:
    """The exit code of an OSError met at an input or output path: 2 when the path is wrong
    (missing, not a folder, a folder, too long), 4 when the system refused (full, read-only,
    forbidden, and anything not known to be the path's fault)."""
    return Exit.USAGE if e.errno in _USER_PATH else Exit.SYSTEM


def is_system_fault(e: BaseException) -> TypeGuard[OSError]:
    """Whether ``e`` is the operating system refusing (exit 4), not a missing file or a bug."""
    return isinstance(e, OSError) and e.errno in _FAULTS


def system_fault(e: OSError) -> str:
    """One line for an operating-system error: what happened, to which file, and its errno name
    (``the disk is full (ENOSPC) writing out/x.ply``)."""
    code = e.errno if e.errno is not None else -1
    name = errno.errorcode.get(code, "")
    what = _FAULTS.get(code) or (e.strerror or str(e) or type(e).__name__)
    where = "" if e.filename is None else f" at {os.fsdecode(e.filename)}"
    return f"{what}{f' ({name})' if name else ''}{where}"
