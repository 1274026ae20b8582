"""The package's shape: no import cycle between its modules, none of them overgrown, and the tool
kinds of the recipe schema and of the engine in step (docs/architecture.md)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "growcli"
MAX_LINES = 800


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PKG.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(importer: str, is_package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = importer.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph() -> dict[str, set[str]]:
    """Module -> the growcli modules it imports anywhere in its source (function-local imports
    included), with the packages those imports execute on the way (all but the importer's own)."""
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        is_package = path.name == "__init__.py"
        targets = []
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets += [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(mod, is_package, node)
                targets.append(base)
                targets += [f"{base}.{a.name}" for a in node.names]  # `from . import recipe`: a module
        own = {".".join(mod.split(".")[:k]) for k in range(1, mod.count(".") + 2)}
        for t in targets:
            parts = t.split(".")
            for k in range(1, len(parts) + 1):
                dep = ".".join(parts[:k])
                if dep in mods and dep not in own and dep != mod:
                    graph[mod].add(dep)
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d not in state and (found := visit(d)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (found := visit(m)):
            return found
    return None


def test_the_graph_sees_function_local_imports():
    graph = import_graph()
    assert "growcli.run" in graph["growcli.cli"]  # imported inside a function only
    assert "growcli.recipe" in graph["growcli.tools.spots"]  # `from .. import recipe as rc`
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_no_import_cycle():
    cycle = _cycle(import_graph())
    assert cycle is None, " -> ".join(cycle)


def test_the_engine_does_not_import_the_recipe():
    graph = import_graph()
    engine = [m for m in graph if m.startswith("growcli.mechanics") or m in (
        "growcli.mesh", "growcli.geodesic", "growcli.growth", "growcli.surface", "growcli.simulate") or m.startswith("growcli.remeshing")]
    for m in engine:
        assert not any(d.startswith("growcli.recipe") for d in graph[m]), m


def test_no_module_is_overgrown():
    long = {m: n for m, p in _modules().items() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long


def test_tool_kinds_match_between_schema_and_engine():
    from growcli import recipe as rc
    from growcli.tools import KINDS

    assert [k.name for k in KINDS] == list(rc.TOOL_KINDS)
    assert len({k.state_key for k in KINDS}) == len(KINDS)
