"""The process exit codes of every growcli command (docs/batch.md, README)."""

from __future__ import annotations

from enum import IntEnum


class Exit(IntEnum):
    OK = 0
    FAILED = 1  # a run that failed (diverged, over a budget), or an internal error
    USAGE = 2  # a bad recipe, option or input file
    SOME_FAILED = 3  # growcli batch: some variants failed
