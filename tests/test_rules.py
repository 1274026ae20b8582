"""L-system-like rules on growth tools (growcli.rules): schema, semantics, runs, budgets, resume."""

import json
from pathlib import Path

import numpy as np
import pytest

from growcli.output import state as io
from growcli.cli import main
from growcli.recipe import Production, load_recipe
from growcli.rules import choose, conditions_hold, split_azimuths, tool_rng
from resume import interrupted_after_first_checkpoint

ROOT = Path(__file__).resolve().parents[1]

# A tiny coral: a tip at the top of a sphere splits every 0.4 time units into 2 (weight 2) or 3.
CORAL = """\
name: coral
seed: {seed}
mesh: {{shape: icosphere, radius: 1.0, edge: 0.2}}
material: {{thickness: 0.03, pressure: 0.01}}
time: {{duration: 1.2, step: 0.2, frames: {{every: 0.6}}}}
tools:
  - spot: {{name: tip, at: {{apex: [0, 0, 1]}}, radius: 0.5, kernel: smooth, growth: {{d1: 2.2, d2: 2.2}}}}
# (on the shell whose crease cost saturated, before its tan(θ/2) mid-edge normal, two tips met 0.20
# apart: the crotch between them folded flat; now 0.34 and 0.43 on seeds 5 and 6)
rules:
  limits: {{max_depth: 2, max_tools: 9, on_limit: prune}}
  productions:
    - {{match: tip, age: {{min: 0.4}}, weight: 2, split: {{into: 2, spread: 0.35}}}}
    - {{match: tip, age: {{min: 0.4}}, weight: 1, split: {{into: 3, spread: 0.35}}}}
output: {{formats: [ply]}}
"""


def write(tmp_path, text, name="r.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def run(recipe, out, *extra):
    return main(["run", str(recipe), "-o", str(out), "--quiet", *extra])


def final_state(d: Path):
    """(manifest, tool state, anchor positions by live spot name) of a finished run folder."""
    m = json.loads((d / "manifest.json").read_text())
    arrays, meta = io.load_checkpoint(d / "checkpoint.npz")
    V, F = arrays["V"], arrays["F"]
    af, ab = arrays["anchor_face"], arrays["anchor_bary"]
    tips = {s["name"]: ab[s["anchor"]] @ V[F[af[s["anchor"]]]] for s in meta["tools"]["spots"] if s["enabled"]}
    return m, meta, tips


@pytest.fixture(scope="module")
def corals(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("coral")
    out = {}
    for key, seed in (("a", 5), ("a2", 5), ("b", 6)):
        r = write(tmp, CORAL.format(seed=seed), f"coral{key}.yaml")
        assert run(r, tmp / key) == 0
        out[key] = tmp / key / "coral"
    return out


# ---- pure parts ----------------------------------------------------------------------------


def test_choose_follows_the_weights():
    assert choose([1.0], 0.99) == 0
    assert choose([2.0, 1.0], 0.0) == 0 and choose([2.0, 1.0], 0.66) == 0 and choose([2.0, 1.0], 0.67) == 1
    u = np.random.default_rng(0).random(20000)
    picks = np.array([choose([3.0, 1.0], x) for x in u])
    assert abs((picks == 1).mean() - 0.25) < 0.01


def test_split_azimuths_are_centred_on_the_phase():
    assert np.allclose(split_azimuths(2, None, 10.0), [-80.0, 100.0])
    assert np.allclose(split_azimuths(3, 40.0, 0.0), [-40.0, 0.0, 40.0])


def test_conditions_are_inclusive_bounds():
    p = Production.model_validate({"match": "a", "age": {"min": 0.6}, "height": {"min": 0.5}, "tools": {"max": 4},
                                   "stop": True})
    up = np.array([0.0, 0.0, 1.0])
    assert conditions_hold(p, 0.1 + 0.2 + 0.3, 1.0, 0, up, 4)  # 0.6000000000000001 >= 0.6 up to rounding
    assert not conditions_hold(p, 0.5, 1.0, 0, up, 4)
    assert not conditions_hold(p, 0.7, 1.0, 0, 0.4 * up, 4)
    assert not conditions_hold(p, 0.7, 1.0, 0, up, 5)


def test_tool_streams_depend_on_seed_and_lineage_only():
    a = tool_rng(7, (0, 1)).random(4)
    assert np.array_equal(a, tool_rng(7, (0, 1)).random(4))
    assert not np.array_equal(a, tool_rng(7, (0, 0)).random(4))
    assert not np.array_equal(a, tool_rng(8, (0, 1)).random(4))
    r = tool_rng(7, (0, 1))
    r.random()
    assert np.array_equal(tool_rng(7, (0, 1), r.bit_generator.state).random(3), a[1:])  # resumed stream


# ---- runs ------------------------------------------------------------------------------------


def test_tips_equal_what_the_derivation_says(corals):
    for d in corals.values():
        m, _, tips = final_state(d)
        der = m["extra"]["derivation"]
        assert der and all(r["action"] == "split" for r in der)
        made = sum(len(r["children"]) - 1 for r in der if r["result"] != "pruned")
        assert len(tips) == 1 + made == m["extra"]["tips"]
        # every split replaced the tool it names by exactly the children it lists
        names = {"tip"}
        for r in der:
            assert r["tool"] in names
            if r["result"] != "pruned":
                names = (names - {r["tool"]}) | set(r["children"])
        assert names == set(tips)


def test_budget_prunes_and_records(corals):
    m, _, _ = final_state(corals["a"])
    pruned = [r for r in m["extra"]["derivation"] if r["result"] == "pruned"]
    assert pruned and all("max_depth" in r["reason"] or "max_tools" in r["reason"] for r in pruned)
    assert all(len(r["lineage"]) - 1 <= 2 for r in m["extra"]["derivation"])


def test_same_seed_same_plant_other_seed_other_plant(corals):
    a, a2, b = ((corals[k] / "coral.ply").read_bytes() for k in ("a", "a2", "b"))
    assert a == a2
    assert a != b
    da = json.loads((corals["a"] / "manifest.json").read_text())["extra"]["derivation"]
    db = json.loads((corals["b"] / "manifest.json").read_text())["extra"]["derivation"]
    assert da != db


def test_branch_tips_stay_apart(corals):
    """Distinct tips' anchors end at least 0.5 spot radius (0.25) apart: branches do not merge."""
    for d in corals.values():
        _, _, tips = final_state(d)
        P = np.array(list(tips.values()))
        D = np.linalg.norm(P[:, None] - P[None], axis=2)
        D[np.diag_indices(len(P))] = np.inf
        assert D.min() > 0.5 * 0.5, D.min()


def test_lineage_independence(tmp_path):
    """A rule that fires only on branch B leaves branch A's derivation entries identical."""
    base = """\
name: two
seed: 11
mesh: {shape: icosphere, radius: 1.0, edge: 0.3}
material: {thickness: 0.03, pressure: 0.01}
time: {duration: 0.8, step: 0.2}
tools:
  - spot: {name: A, at: {apex: [0, 0, 1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
  - spot: {name: B, at: {apex: [0, 0, -1]}, radius: 0.5, growth: {d1: 1.5, d2: 1.5}}
rules:
  productions:
    - {match: A, age: {min: 0.2}, split: {into: 2, spread: 0.3}}
    - {match: A, depth: {min: 1, max: 1}, weight: 1, split: {into: 2, spread: 0.2}}
    - {match: A, depth: {min: 1, max: 1}, weight: 2, split: {into: 3, spread: 0.2}}
"""
    extra = "    - {match: B, depth: {max: 0}, age: {min: 0.2}, split: {into: 3, spread: 0.3}}\n"
    assert run(write(tmp_path, base, "a.yaml"), tmp_path / "a") == 0
    assert run(write(tmp_path, base + extra, "b.yaml"), tmp_path / "b") == 0
    da = json.loads((tmp_path / "a" / "two" / "manifest.json").read_text())["extra"]["derivation"]
    db = json.loads((tmp_path / "b" / "two" / "manifest.json").read_text())["extra"]["derivation"]
    only_a = [r for r in db if r["symbol"] == "A"]
    assert any(r["symbol"] == "B" for r in db) and not any(r["symbol"] == "B" for r in da)
    assert len(da) >= 3 and only_a == da  # times, choices, random phases, children: all unchanged


@pytest.mark.parametrize(
    "limit, words",
    [("max_tools: 2", "rules.limits.max_tools = 2"), ("max_depth: 0", "rules.limits.max_depth = 0")],
)
def test_budget_stops_runaway_growth(tmp_path, capsys, limit, words):
    text = CORAL.format(seed=1).replace("max_depth: 2, max_tools: 9, on_limit: prune", limit)
    assert run(write(tmp_path, text), tmp_path / "o", "--explain") == 1
    m = json.loads((tmp_path / "o" / "coral" / "manifest.json").read_text())
    assert m["status"] == "failed" and "rule budget exceeded" in m["reason"] and words in m["reason"]
    cap = capsys.readouterr()
    assert words in cap.err
    # the derivation up to the failure is kept, and matches what --explain printed
    assert "derivation" in m["extra"]
    assert len(cap.out.strip().splitlines()) == len(m["extra"]["derivation"])


def test_explain_prints_the_derivation(tmp_path, capsys):
    text = CORAL.format(seed=5).replace("duration: 1.2", "duration: 0.6")
    assert run(write(tmp_path, text), tmp_path / "o", "--explain") == 0
    out = capsys.readouterr().out.splitlines()
    der = json.loads((tmp_path / "o" / "coral" / "manifest.json").read_text())["extra"]["derivation"]
    assert len(out) == len(der) >= 1
    assert out[0].startswith("t=0.4 tip [tip] rules.productions.") and " split -> tip.1, tip.2" in out[0]


LEAVES = """\
name: coral
mesh: {shape: icosphere, radius: 0.6, edge: 0.12}
time: {duration: 1.2, step: 0.2, frames: {every: 0.6}}
tools:
  - spot: {name: apex, at: {apex: [0, 0, 1]}, radius: 0.4, growth: {d1: 1.8, d2: 1.4}}
rules:
  productions:
    - {match: apex, age: {min: 0.4}, spawn: {distance: 0.25, arc: 120, divergence: 180, radius: 0.08, d_normal: 2}}
    - {match: apex, time: {min: 0.8}, set: {growth: {d1: 1.3, d2: 1.3}}}
"""


@pytest.mark.parametrize("text", [CORAL.format(seed=5), LEAVES], ids=["splits", "leaves"])
def test_resume_keeps_the_derivation(tmp_path, monkeypatch, text):
    """Killed after the first frame and resumed: the same mesh bytes, derivation and tips (the
    tool state carries lineages, random streams, leaf curves and set parameters)."""
    r = write(tmp_path, text)
    assert run(r, tmp_path / "full") == 0
    interrupted_after_first_checkpoint(r, tmp_path / "k", monkeypatch)
    assert run(r, tmp_path / "k", "--resume") == 0
    full, part = tmp_path / "full" / "coral", tmp_path / "k" / "coral"
    assert (full / "coral.ply").read_bytes() == (part / "coral.ply").read_bytes()
    mf, mp = (json.loads((d / "manifest.json").read_text())["extra"] for d in (full, part))
    assert mp["derivation"] == mf["derivation"] and mp["tips"] == mf["tips"]


def test_spawn_set_and_stop(tmp_path):
    """A stem apex that spawns alternating leaves, changes its growth, then stops."""
    text = """\
name: stem
seed: 2
mesh: {shape: icosphere, radius: 0.6, edge: 0.12}
time: {duration: 1.2, step: 0.2}
tools:
  - spot: {name: apex, at: {apex: [0, 0, 1]}, radius: 0.4, growth: {d1: 2.0, d2: 1.4}}
rules:
  productions:
    - {match: apex, age: {min: 0.4}, spawn: {distance: 0.25, arc: 150, divergence: 180, radius: 0.08, d_normal: 2}}
    - {match: apex, time: {min: 0.6}, set: {growth: {d1: 1.2, d2: 1.2}, symbol: old}}
    - {match: old, time: {min: 1.0}, stop: true}
"""
    assert run(write(tmp_path, text), tmp_path / "o") == 0
    m, meta, tips = final_state(tmp_path / "o" / "stem")
    der = m["extra"]["derivation"]
    assert [(round(r["t"], 6), r["action"]) for r in der] == [(0.4, "spawn"), (0.6, "set"), (1.0, "stop")]
    assert der[0]["curve"] == "apex.leaf1" and der[0]["heading"] == 0.0
    curves = {c["name"]: c for c in meta["tools"]["curves"]}
    assert curves["apex.leaf1"]["spec"]["d_normal"] == 2.0 and curves["apex.leaf1"]["spec"]["activation"]["start"] == 0.4
    spot = meta["tools"]["spots"][0]
    assert spot["symbol"] == "old" and spot["params"]["growth"]["d1"] == 1.2 and not spot["enabled"]
    assert spot["heading"] == 180.0 and tips == {} and m["extra"]["tips"] == 0


def test_leaves_alternate(tmp_path):
    """Periodic spawning (the spawn resets the apex's age) with divergence 180: alternate headings."""
    text = """\
name: alt
mesh: {shape: icosphere, radius: 0.6, edge: 0.12}
time: {duration: 1.2, step: 0.2}
tools:
  - spot: {name: apex, at: {apex: [0, 0, 1]}, radius: 0.4, growth: {d1: 1.8, d2: 1.4}}
rules:
  productions:
    - {match: apex, age: {min: 0.4}, spawn: {distance: 0.25, arc: 120, divergence: 180, radius: 0.08, d_normal: 2}}
"""
    assert run(write(tmp_path, text), tmp_path / "o") == 0
    der = json.loads((tmp_path / "o" / "alt" / "manifest.json").read_text())["extra"]["derivation"]
    assert [round(r["t"], 6) for r in der] == [0.4, 0.8, 1.2]
    assert [r["heading"] for r in der] == [0.0, 180.0, 0.0]
    assert [r["curve"] for r in der] == ["apex.leaf1", "apex.leaf2", "apex.leaf3"]


def test_spawned_ring_is_laid_round_the_apex_where_it_is_then(tmp_path):
    """A 360-degree spawn at a time is a closed ring round the tracked apex of the grown tube, not
    round where the apex was at the start: its anchors sit on the tube at the apex's height band,
    all round the axis."""
    text = """\
name: tube
mesh: {shape: triangle, size: 2.0, edge: 0.1}
material: {thickness: 0.01, pressure: 0.005}
time: {duration: 1.6, step: 0.2}
constraints:
  - pin: {select: {boundary: {within: 0.1}}}
tools:
  - spot: {name: apex, at: {point: [0, 0, 0]}, radius: 0.5, kernel: smooth, growth: {d1: 4, d2: 4},
           track: true, activation: {start: 0, duration: 1.4}}
rules:
  productions:
    - {match: apex, time: {min: 1.4}, spawn: {name: ring, distance: 0.2, arc: 360, radius: 0.1, d_normal: 1.5}}
"""
    assert run(write(tmp_path, text), tmp_path / "o") == 0
    m, meta, tips = final_state(tmp_path / "o" / "tube")
    der = m["extra"]["derivation"]
    assert [(round(r["t"], 6), r["action"], r["curve"]) for r in der] == [(1.4, "spawn", "apex.ring1")]
    arrays, _ = io.load_checkpoint(tmp_path / "o" / "tube" / "checkpoint.npz")
    V, F, af, ab = arrays["V"], arrays["F"], arrays["anchor_face"], arrays["anchor_bary"]
    curve = next(c for c in meta["tools"]["curves"] if c["name"] == "apex.ring1")
    assert curve["spec"]["closed"] is True and curve["spec"]["around"]["arc"] == 360.0
    P = np.einsum("pi,pij->pj", ab[curve["anchors"]], V[F[af[curve["anchors"]]]])
    top = tips["apex"]
    assert top[2] > 0.5  # the spot raised a tube out of the sheet
    # round the apex: below it, evenly all round the tube's axis (the initial apex is on the flat sheet)
    assert np.all(P[:, 2] < top[2]) and np.all(P[:, 2] > 0.3)
    phi = np.sort(np.arctan2(P[:, 1] - top[1], P[:, 0] - top[0]))
    assert np.max(np.diff(np.r_[phi, phi[0] + 2 * np.pi])) < np.radians(60)


def test_spawn_across_lays_the_normal_section_through_the_apex(tmp_path):
    """``across: true``: the open curve over the apex along the heading, both sides of it (the
    automatic small curve across an apex), not an arc round it."""
    text = """\
name: cross
mesh: {shape: icosphere, radius: 0.6, edge: 0.1}
time: {duration: 0.4, step: 0.2}
tools:
  - spot: {name: apex, at: {apex: [0, 0, 1]}, radius: 0.4, growth: {d1: 1.5, d2: 1.5}}
rules:
  productions:
    - {match: apex, time: {min: 0.2}, spawn: {distance: 0.4, across: true, heading: 90, radius: 0.08, d_normal: 2}}
"""
    assert run(write(tmp_path, text), tmp_path / "o") == 0
    m, meta, tips = final_state(tmp_path / "o" / "cross")
    arrays, _ = io.load_checkpoint(tmp_path / "o" / "cross" / "checkpoint.npz")
    V, F, af, ab = arrays["V"], arrays["F"], arrays["anchor_face"], arrays["anchor_bary"]
    curve = next(c for c in meta["tools"]["curves"] if c["name"] == "apex.leaf1")
    assert curve["spec"]["closed"] is False and curve["spec"]["around"]["across"] is True
    P = np.einsum("pi,pij->pj", ab[curve["anchors"]], V[F[af[curve["anchors"]]]])
    top = V[np.argmax(V[:, 2])]
    # in the plane through the apex along +y (heading 90 from the +x first tangent), over the top
    assert np.max(np.abs(P[:, 0] - top[0])) < 0.05
    assert P[:, 1].min() < top[1] - 0.3 and P[:, 1].max() > top[1] + 0.3
    assert np.argmax(P[:, 2]) not in (0, len(P) - 1)  # the apex lies inside the curve, not at an end


def test_spawn_across_refuses_an_arc(tmp_path, capsys):
    text = LEAVES.replace("arc: 120,", "arc: 120, across: true,")
    assert run(write(tmp_path, text), tmp_path / "o") == 2
    err = capsys.readouterr().err
    assert "rules.productions.0.spawn.arc" in err and "a curve across it has none" in err
    # a resolved spawn across dumps without an arc, so it validates again; one around keeps its dump
    across = Production.model_validate({"match": "a", "spawn": {"distance": 0.2, "across": True, "radius": 0.1}})
    assert "arc" not in across.model_dump()["spawn"] and Production.model_validate(across.model_dump()) == across
    around = Production.model_validate({"match": "a", "spawn": {"distance": 0.2, "radius": 0.1}})
    assert "across" not in around.model_dump()["spawn"] and around.model_dump()["spawn"]["arc"] == 180.0


# ---- recipes ---------------------------------------------------------------------------------

# (text replaced in CORAL, its replacement, the token the diagnostic must point at, words)
BAD = [
    ("match: tip,", "match: tpi,", "tpi", "rules.productions.0.match: unknown symbol 'tpi' (did you mean 'tip'?"),
    ("weight: 2,", "weight: 2, stop: true,", "{match: tip, age: {min: 0.4}, weight: 2",
     "rules.productions.0: a production needs exactly one action: split, spawn, stop, set, leaf, flower (has: split, stop)"),
    ("on_limit: prune", "on_limit: prun", "prun", "rules.limits.on_limit: got the string 'prun'"),
    ("into: 3, spread: 0.35", "into: 3, spread: 0.6", "0.6", "rules.productions.1.split.spread: spread 0.6 is larger"),
    ("weight: 2,", "weight: 0,", "0,", "rules.productions.0.weight: got the integer 0 (expected > 0)"),
    ("age: {min: 0.4}, weight: 2", "age: {min: 0.4, max: 0.1}, weight: 2", "0.1",
     "rules.productions.0.age.max: max 0.1 is below min 0.4"),
    ("into: 2, spread", "into: 2, angle: 200, spread", "200", "rules.productions.0.split.angle: got the integer 200 (expected <= 180)"),
]


@pytest.mark.parametrize("old, new, token, words", BAD)
def test_bad_rules_exit_2_with_line_and_column(tmp_path, capsys, old, new, token, words):
    text = CORAL.format(seed=1)
    assert old in text
    text = text.replace(old, new, 1)
    at = text.index(token, text.index("rules:"))
    line, col = text[:at].count("\n") + 1, at - text.rfind("\n", 0, at)
    p = write(tmp_path, text)
    assert main(["validate", str(p)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert any(e.startswith(f"{p}:{line}:{col}: ") and words in e for e in err), (line, col, err)
    assert run(p, tmp_path / "o") == 2


@pytest.mark.parametrize("name", ["branching_coral", "plant", "tree", "staghorn_coral"])
def test_shipped_rule_recipes_validate(name):
    r = load_recipe(ROOT / "recipes" / f"{name}.yaml")
    assert r.rules is not None and r.rules.productions
    assert r.time.n_steps <= 80 and r.mesh.edge >= 0.05  # small enough to run in about a minute


@pytest.mark.parametrize("name", ["branching_coral", "plant", "tree", "staghorn_coral"])
def test_rules_survive_the_resolved_round_trip(tmp_path, name):
    """The manifest's resolved recipe keeps the rules, defaults filled in, and reads back equal."""
    import yaml

    res = load_recipe(ROOT / "recipes" / f"{name}.yaml").resolved()
    assert res["rules"]["productions"] and res["rules"]["limits"]["on_limit"] in ("stop", "prune")
    p = write(tmp_path, yaml.safe_dump(res, sort_keys=False), "resolved.yaml")
    assert load_recipe(p).resolved() == res


def test_leaf_count_is_drawn_per_spot_in_its_range_and_seeds_vary_it():
    from growcli.rules import leaf_count, tool_rng

    counts = [leaf_count(seed, (0,), 2, 5, 9) for seed in range(8)]
    assert all(5 <= c <= 9 for c in counts) and len(set(counts)) >= 3, counts
    assert leaf_count(3, (0,), 2, 5, 9) == leaf_count(3, (0,), 2, 5, 9)  # deterministic
    assert {leaf_count(s, (0,), 0, 4, 4) for s in range(5)} == {4}  # min = max: exactly that many
    before = tool_rng(3, (0,)).random()
    leaf_count(3, (0,), 2, 5, 9)
    assert tool_rng(3, (0,)).random() == before  # its own stream: the spot's draws are unchanged


def test_a_leaf_count_caps_the_blades_a_spot_makes(tmp_path):
    text = """\
name: capped
seed: 1
mesh: {shape: icosphere, radius: 0.5, edge: 0.14}
material: {thickness: 0.02, pressure: 0.0}
time: {duration: 1.5, step: 0.25}
contact: {enabled: true, distance: 0.03, stiffness: 40}
constraints:
  - pin: {select: {apex: [0, 0, -1]}}
tools:
  - spot: {name: apex, at: {apex: [0, 0, 1]}, radius: 0.4, kernel: smooth, growth: {d1: 3, d2: 3}, track: true}
rules:
  productions:
    - {match: apex, age: {min: 0.3}, leaf: {distance: 0.35, divergence: 180, angle: 65, length: 0.2, width: 0.1,
                                            gap: 0.015, growth: 1.3, count: {min: 2, max: 2}}}
output: {formats: [ply]}
"""
    def blades(*sets: str) -> list[str]:
        out = tmp_path / str(len(sets))
        (tmp_path / "r.yaml").write_text(text)
        args = ["run", str(tmp_path / "r.yaml"), "-o", str(out), "--quiet"]
        assert main(args + [a for s in sets for a in ("--set", s)]) == 0
        m = json.loads((out / "capped" / "manifest.json").read_text())
        return [r["result"] for r in m["extra"]["derivation"] if r["action"] == "leaf"]

    # uncapped it fires every other check (t = 0.5, 1, 1.5: its age restarts at each leaf)
    assert blades("rules.productions.0.leaf.count=null") == ["apex.leaf1", "apex.leaf2", "apex.leaf3"]
    assert blades() == ["apex.leaf1", "apex.leaf2"]
