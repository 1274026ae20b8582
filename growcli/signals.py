"""SIGINT and SIGTERM as interrupts: what a terminal's Ctrl-C and a render-farm scheduler's
pre-emption send. Both stop a command with :class:`Interrupted` and exit code ``128 + signum``
(130, 143).

One handler serves a process from start-up to exit (:class:`Signals`, installed by
:func:`growcli.cli.main` before anything heavy is imported). It raises :class:`Interrupted` at once,
except while a caller defers signals (:class:`StopRequests`): all of ``growcli run``, which stops at
its safe points (before it writes, after setup, at the end of a step, between the final files:
never inside a library's code); a second signal raises at once.
Once a run has completed (:meth:`Signals.complete`) a signal no longer undoes it: the command ends
with the run's own exit code.
Called in-process (a test, an embedding tool), the handler lasts only as long as the command, and a
signal it took is handed on to the handler it puts back when the command ends: Ctrl-C to pytest
still stops pytest, after the run has stopped at its safe point.
"""

from __future__ import annotations

import signal
import threading

__all__ = ["Interrupted", "Signals", "StopRequests", "interrupt_behind"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """A command stopped by a signal; ``exit_code`` is ``128 + signum``."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


def exit_code(exc: KeyboardInterrupt) -> int:
    """130 for a plain Ctrl-C, ``128 + signum`` for an :class:`Interrupted`."""
    return getattr(exc, "exit_code", 128 + int(signal.SIGINT))


def interrupt_behind(exc: BaseException) -> KeyboardInterrupt | None:
    """The interrupt ``exc`` stands for, or None. A signal handler that raises while a compiled
    kernel returns leaves CPython to report ``SystemError: ... returned a result with an exception
    set``, with the interrupt as its context: that is an interrupt, not an internal error."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


_CURRENT: list[Signals] = []  # the installed handler, innermost last


class Signals:
    """SIGINT and SIGTERM for as long as the context lasts (main thread only; elsewhere a no-op).

    Attributes
    ----------
    pending : int or None
        The first signal noted while deferred (None before any).
    completed : int or None
        The exit code of a command whose work completed (:meth:`complete`): signals after it are
        noted, never raised.
    received : int or None
        The first signal the handler took, deferred or raised (None before any): :meth:`restore`
        hands it on to the handler it puts back.
    """

    def __init__(self, deferred: bool = False):
        self.pending: int | None = None
        self.completed: int | None = None
        self.received: int | None = None
        self._defer = int(deferred)
        self._old: dict[int, object] = {}

    def __enter__(self) -> Signals:
        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                self._old[s] = signal.signal(s, self._handle)
        _CURRENT.append(self)
        return self

    def __exit__(self, *exc) -> None:
        self.restore()

    def restore(self) -> None:
        """Put back the handlers found on entry, then hand a signal taken meanwhile on to the one
        put back (its own action: KeyboardInterrupt, a caller's handler, the default that ends
        the process; nothing when it was ignored), as if growcli had never held it."""
        if self in _CURRENT:
            _CURRENT.remove(self)
        old, self._old = self._old, {}
        for s, h in old.items():
            signal.signal(s, h)  # type: ignore[arg-type]
        signum, self.received = self.received, None
        if signum in old and old[signum] not in (signal.SIG_IGN, None):
            signal.raise_signal(signum)

    def _handle(self, signum, frame) -> None:
        self.received = self.received or int(signum)
        if self.completed is not None or (self._defer and self.pending is None):
            self.pending = self.pending or int(signum)
            return
        raise Interrupted(signum)

    def start(self) -> None:
        """End the start-up deferral: a signal noted before now is raised here."""
        self._defer = 0
        self.check()

    def check(self) -> None:
        """Raise :class:`Interrupted` for a noted signal (a safe point)."""
        if self.pending is not None and self.completed is None:
            raise Interrupted(self.pending)

    def complete(self, code: int) -> None:
        """The command's work is done with exit ``code``: a signal from now on changes nothing."""
        self.completed = int(code)


class StopRequests:
    """Defer SIGINT and SIGTERM to the caller's safe points while the context lasts; gives the
    process's :class:`Signals` (one installed for the context when there is none)."""

    def __enter__(self) -> Signals:
        self._own = None if _CURRENT else Signals().__enter__()
        self.signals = _CURRENT[-1]
        self.signals._defer += 1
        return self.signals

    def __exit__(self, *exc) -> None:
        self.signals._defer -= 1
        if self._own is not None:
            self._own.restore()
