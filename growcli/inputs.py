"""Input files read with a byte budget: a device or FIFO (``/dev/zero``, ``/dev/urandom``, a pipe
that never ends) stops at the budget while it is read, never after it has filled memory."""

from __future__ import annotations

__all__ = ["read_bounded"]

_CHUNK = 1 << 16


def read_bounded(path, limit: int) -> bytes:
    """The bytes of ``path``, at most ``limit + 1`` of them: a result longer than ``limit`` says
    the file is over budget (its true size is not known, nor needed).

    Raises
    ------
    OSError
        As ``open`` and ``read`` do (a missing file, a folder, no permission).
    """
    parts: list[bytes] = []
    n = 0
    with open(path, "rb") as f:
        while n <= limit:
            chunk = f.read(min(_CHUNK, limit + 1 - n))
            if not chunk:
                break
            parts.append(chunk)
            n += len(chunk)
    return b"".join(parts)
