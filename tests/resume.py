"""A `growcli run` stopped right after its first checkpoint, as a process killed there would be."""

from __future__ import annotations

from growcli.output import state as io
from growcli.cli import main


def interrupted_after_first_checkpoint(recipe, out, monkeypatch) -> None:
    """Run ``recipe`` into ``out``; Ctrl-C lands just after the first checkpoint is on disk (exit 130)."""
    real = io.save_checkpoint

    def killed_after_first_checkpoint(*a, **k):
        real(*a, **k)
        raise KeyboardInterrupt

    monkeypatch.setattr(io, "save_checkpoint", killed_after_first_checkpoint)
    assert main(["run", str(recipe), "-o", str(out), "--quiet"]) == 130  # the CLI reports the interrupt
    monkeypatch.setattr(io, "save_checkpoint", real)
