"""A growcli command in a child process that holds at a known point until a signal reaches it, so
a test's signal always lands mid-run (never after the run finished, never before it started).

The child (``python tests/held.py ARGS``, with ``HELD_AT`` in its environment) runs
``growcli.cli.main(ARGS)``. When a file whose path ends in ``HELD_AT`` (``frames/pipe.0001.ply``,
``v0000/checkpoint.npz``) has been written (the atomic writer's final ``os.replace``), it prints
``held: PATH`` on stderr and waits for SIGINT or SIGTERM; the handler growcli installed then runs
as usual, and the command goes on to its next safe point. Batch workers are spawned processes that
import this file as their main module, so they hold the same way.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

HERE = Path(__file__).resolve()
WAIT = 300.0  # seconds a held child waits for its signal before it goes on regardless


def _hold_after_writing(suffix: str) -> None:
    real_replace = os.replace
    held = []

    def replace(src, dst, *a, **k):
        real_replace(src, dst, *a, **k)
        if held or not os.fspath(dst).endswith(os.sep + suffix):
            return
        held.append(dst)
        arrived = threading.Event()
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

        def note(signum, frame):
            for s, h in previous.items():
                signal.signal(s, h)
            arrived.set()
            h = previous[signum]
            if callable(h):
                h(signum, frame)  # growcli's own handler: deferred to its safe point, or raised

        for s in previous:
            signal.signal(s, note)
        print(f"held: {os.fspath(dst)}", file=sys.stderr, flush=True)
        arrived.wait(WAIT)  # a lock wait: the handler runs as soon as the signal lands

    os.replace = replace


if os.environ.get("HELD_AT"):
    _hold_after_writing(os.environ["HELD_AT"])


def start(*args: str, at: str, **popen) -> subprocess.Popen:
    """``growcli ARGS`` in a child that holds after writing ``at``; returns once it holds.

    stdout and stderr are pipes of bytes (``communicate()`` gives the rest); the stderr printed
    before the hold is kept as ``proc.before``."""
    env = {**os.environ, "HELD_AT": at, **popen.pop("env", {})}
    proc = subprocess.Popen([sys.executable, str(HERE), *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, bufsize=0, **popen)
    lines = []
    while not (line := proc.stderr.readline()).startswith(b"held: "):
        if not line:  # the child ended without holding
            out, err = proc.communicate(timeout=60)
            raise AssertionError(f"exit {proc.returncode} before writing {at}:\n{b''.join(lines).decode()}"
                                 f"{err.decode()}")
        lines.append(line)
    proc.before = b"".join(lines).decode()
    return proc


if __name__ == "__main__":
    from growcli.cli import main

    sys.exit(main())
