"""growcli/streams.py: named streams of one seed are independent, stable and checkpointable."""

from __future__ import annotations

import json

import numpy as np
import pytest

from growcli.streams import Streams, key, stream


def test_streams_are_keyed_by_name_and_path_and_stable():
    a = stream(7, "perturbation").random(4)
    assert a.tobytes() == stream(7, "perturbation").random(4).tobytes()
    assert a.tobytes() != stream(7, "stability").random(4).tobytes()
    assert a.tobytes() != stream(8, "perturbation").random(4).tobytes()
    assert stream(7, "rules", 0, 1).random() != stream(7, "rules", 1, 0).random()
    assert stream((1, 2), "variant").random() != stream((2, 1), "variant").random()
    assert key("perturbation") == 0x44857839  # a SHA-256 of the name, not Python's salted hash


def test_draws_in_one_stream_leave_the_others_alone():
    busy, idle = Streams(5), Streams(5)
    busy("stability").standard_normal(1000)
    assert busy("perturbation").random(3).tobytes() == idle("perturbation").random(3).tobytes()


def test_state_round_trips_through_json_and_refuses_a_bare_generator_state():
    s = Streams(11)
    s("events").random(5)
    s("perturbation").random(2)
    back = Streams(11)
    back.restore(json.loads(json.dumps(s.state())))
    for name in ("events", "perturbation", "stability"):  # "stability" not drawn yet: starts afresh in both
        assert back(name).random(3).tobytes() == s(name).random(3).tobytes()
    with pytest.raises(ValueError, match="named streams"):
        Streams(1).restore(np.random.default_rng(1).bit_generator.state)


def test_only_the_streams_module_builds_generators():
    """One seeded-stream helper (docs/architecture.md, "Random streams"): no other module of the
    package seeds a generator of its own, so every draw has a named, independent stream."""
    import re
    from pathlib import Path

    pkg = Path(__file__).resolve().parents[1] / "growcli"
    builds = re.compile(r"\b(SeedSequence|default_rng|RandomState)\s*\(")
    found = [f"{p.relative_to(pkg)}:{i}" for p in sorted(pkg.rglob("*.py")) if p.name != "streams.py"
             for i, line in enumerate(p.read_text().splitlines(), 1)
             if builds.search(line.split("#")[0]) and not line.lstrip().startswith(("\"", "'", "``"))]
    assert not found, found
