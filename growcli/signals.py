"""SIGINT and SIGTERM as interrupts: what a terminal's Ctrl-C and a render-farm scheduler's
pre-emption send. Both stop a command with :class:`Interrupted` and exit code ``128 + signum``
(130, 143); ``growcli run`` first lets the step under way finish and checkpoints it (:class:`StopRequests`)."""

from __future__ import annotations

import signal
import threading

__all__ = ["Interrupted", "StopRequests", "interrupt_behind", "sigterm_interrupts"]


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


class _Handlers:
    """Install handlers for some signals while the context lasts (main thread only), then restore."""

    signals: tuple[int, ...] = ()

    def __enter__(self):
        self._old: dict[int, object] = {}
        if threading.current_thread() is threading.main_thread():
            for s in self.signals:
                self._old[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)

    def _handle(self, signum, frame):
        raise Interrupted(signum)


class sigterm_interrupts(_Handlers):
    """SIGTERM raises :class:`Interrupted` at once, as SIGINT raises ``KeyboardInterrupt``."""

    signals = (signal.SIGTERM,)


class StopRequests(_Handlers):
    """SIGINT and SIGTERM ask a loop to stop at its next safe point: ``pending`` is the first
    signal's number (``None`` before any). A second signal raises :class:`Interrupted` at once."""

    signals = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.pending: int | None = None

    def _handle(self, signum, frame):
        if self.pending is not None:
            raise Interrupted(signum)
        self.pending = int(signum)
