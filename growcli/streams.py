"""Random streams: every draw of a run comes from a stream named after its consumer.

``stream(seed, name, *path)`` is ``default_rng(SeedSequence(entropy=seed, spawn_key=(key(name),
*path)))``: ``key`` is a SHA-256 of the name (stable across machines and Python runs, unlike
``hash``), ``path`` numbers sub-streams (a spot's lineage, a sweep sample). Streams with different
names or paths are independent, so adding or removing draws in one consumer never shifts another's.

The consumers and their names: the run's symmetry-breaking perturbation (``perturbation``), the
solver's stability test (``stability``), the tools' events (``events``), the rules (``rules``, one
sub-stream per spot lineage), a tracked tip's tropism wander (``wander``, per lineage), a leaf
production's blade count (``leaf_count``, per production and lineage), a flower's petal count, length and curl
(``flower``, per production and lineage), the recipe's noise fields (``noise``, keyed by tool), sweep samples
(``sweep``) and batch variant seeds (``variant``). :class:`Streams` holds a run's persistent streams
and their state for the checkpoint.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

__all__ = ["Streams", "key", "seed_sequence", "stream"]


def key(name: str) -> int:
    """A stable 32-bit key of ``name`` (the first bytes of its SHA-256)."""
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:4], "little")


def seed_sequence(seed: int | tuple[int, ...], name: str, *path: int) -> np.random.SeedSequence:
    """The seed sequence of stream ``name`` (sub-stream ``path``) of ``seed`` (an int, or a tuple of
    ints such as a batch's recipe hash and seed)."""
    entropy = tuple(int(s) for s in seed) if isinstance(seed, tuple) else int(seed)
    return np.random.SeedSequence(entropy=entropy, spawn_key=(key(name), *(int(p) for p in path)))


def stream(seed: int | tuple[int, ...], name: str, *path: int) -> np.random.Generator:
    """A generator of stream ``name`` (sub-stream ``path``) of ``seed``."""
    return np.random.default_rng(seed_sequence(seed, name, *path))


class Streams:
    """A run's named streams of one seed, each created on first use and advancing as it is drawn
    from; :meth:`state` / :meth:`restore` carry them through a checkpoint."""

    def __init__(self, seed: int):
        self.seed = int(seed)
        self._live: dict[str, np.random.Generator] = {}

    def __call__(self, name: str) -> np.random.Generator:
        g = self._live.get(name)
        if g is None:
            g = self._live[name] = stream(self.seed, name)
        return g

    def state(self) -> dict[str, Any]:
        """The state of every stream used so far, by name (JSON-serialisable)."""
        return {name: g.bit_generator.state for name, g in sorted(self._live.items())}

    def restore(self, state: dict[str, Any]) -> None:
        """Set the streams to ``state`` (of :meth:`state`); a stream it does not name starts afresh."""
        if not isinstance(state, dict) or not all(isinstance(s, dict) and "state" in s for s in state.values()):
            raise ValueError("the checkpoint's random streams are not named streams (an older growcli's?)")
        self._live = {}
        for name, s in state.items():
            self(name).bit_generator.state = s
