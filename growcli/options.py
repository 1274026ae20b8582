"""Typed options of one run, as ``growcli run`` parses them and ``growcli batch`` gives them to its
workers (:func:`growcli.run.run_recipe`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class RunOptions:
    output: str = "outputs"  # results go to <output>/<recipe name>/
    frames: tuple[int, ...] | None = None  # the 1-based frames to write; None: all
    quiet: bool = False  # no progress output
    log_format: Literal["text", "json"] = "text"  # progress as text or one JSON event per line
    resume: bool = False  # continue from the folder's checkpoint
    explain: bool = False  # print the rules' derivation on stdout
    strict: bool = False  # a run that ends with warnings (capped solves, intersections) exits 1
