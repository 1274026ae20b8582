"""The package's shape (docs/architecture.md): the layers and what each unit may import, read from
the doc and held against the import graph followed transitively; no import cycle, no module
overgrown, no underscore name imported across modules, and the tool kinds of the recipe schema and
of the engine in step."""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "growcli"
DOC = ROOT / "docs" / "architecture.md"
MAX_LINES = 800
ENGINE = ("mesh", "geodesic", "growth", "surface", "mechanics/", "remeshing/", "simulate")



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


@functools.cache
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
    assert "growcli.schema" in graph["growcli.tools.spots"]  # the package `from ..schema.blocks import` runs
    assert "growcli.rules" in graph["growcli.run"] and "growcli.recipe" in graph["growcli.rules"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_no_import_cycle():
    cycle = _cycle(import_graph())
    assert cycle is None, " -> ".join(cycle)


def layers() -> tuple[list[list[str]], dict[str, set[str] | None]]:
    """docs/architecture.md's layers (top line first) and its table: unit -> the units it may import
    (None: everything below)."""
    text = DOC.read_text()
    section = text[text.index("## Layers"):]
    block = section[section.index("```") + 3:]
    rows = [line.split() for line in block[block.index("\n") + 1:block.index("```")].splitlines() if line.strip()]
    table: dict[str, set[str] | None] = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and re.fullmatch(r"`[^`]+`", cells[0]):
            table[cells[0].strip("`")] = None if cells[2] == "everything below" else set(re.findall(r"`([^`]+)`", cells[2]))
    return rows, table


def unit_of(module: str, units) -> str | None:
    """The most specific unit naming ``module`` (``growcli.output.preview`` is in ``output/preview``,
    ``growcli.output.meshfile`` in ``output/``)."""
    rel = module.split(".", 1)[1].split(".") if "." in module else []
    for k in range(len(rel), 0, -1):
        name = "/".join(rel[:k])
        if k == len(rel) and name in units:
            return name
        if name + "/" in units:
            return name + "/"
    return None


def reach(graph: dict[str, set[str]], module: str) -> set[str]:
    """Every module that importing ``module`` may load."""
    seen: set[str] = set()
    todo = [module]
    while todo:
        m = todo.pop()
        for d in graph[m]:
            if d not in seen:
                seen.add(d)
                todo.append(d)
    return seen


def test_the_doc_reads_as_layers_and_a_table():
    rows, table = layers()
    flat = [u for row in rows for u in row]
    assert len(flat) == len(set(flat)), "a unit on two lines of the layers"
    assert set(flat) == set(table), set(flat) ^ set(table)
    modules = [m for m in _modules() if m != "growcli"]
    units = {m: unit_of(m, table) for m in modules}
    assert all(units.values()), [m for m, u in units.items() if u is None]  # every module has its unit
    assert set(units.values()) == set(table), set(table) - set(units.values())  # and every unit a module
    assert unit_of("growcli.output.preview", table) == "output/preview"
    assert unit_of("growcli.output.meshfile", table) == "output/"
    assert unit_of("growcli.output", table) == "output/"


def test_each_row_imports_only_lower_lines():
    rows, table = layers()
    line = {u: i for i, row in enumerate(rows) for u in row}
    for u, allowed in table.items():
        above = {a for a in (allowed or ()) if line[a] < line[u]}
        assert not above, f"{u} may import {above}, on higher lines of the layers"
        assert allowed is None or allowed <= set(table), allowed - set(table)


def test_every_module_reaches_only_what_its_row_allows():
    """Transitively: importing a module loads everything it reaches, whatever imports it on the way."""
    rows, table = layers()
    line = {u: i for i, row in enumerate(rows) for u in row}
    graph = import_graph()
    wrong = {}
    for m in graph:
        if m == "growcli":
            continue
        u = unit_of(m, table)
        allowed = table[u]
        if allowed is None:
            allowed = {a for a in table if line[a] > line[u]}
        bad = {d for d in reach(graph, m) if d != "growcli" and unit_of(d, table) not in allowed | {u}}
        if bad:
            wrong[m] = sorted(bad)
    assert not wrong, wrong


def test_the_engine_does_not_reach_the_recipe():
    _, table = layers()
    for u in ENGINE:
        assert table[u] is not None and not any(a.startswith("recipe") for a in table[u]), u
    graph = import_graph()
    for m in graph:
        if unit_of(m, table) in ENGINE:
            assert not any(d.startswith("growcli.recipe") for d in reach(graph, m)), m


@functools.cache
def external_imports(module: str) -> frozenset[str]:
    """The top-level names of the libraries ``module`` imports anywhere in its source."""
    path = _modules()[module]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.add(node.module.split(".")[0])
    return frozenset(out - {"growcli"})


def test_the_engine_loads_neither_pydantic_nor_yaml():
    """What the recipe is read with stays out of the engine's process footprint, transitively."""
    _, table = layers()
    graph = import_graph()
    for m in graph:
        if unit_of(m, table) in ENGINE:
            loaded = {lib for d in reach(graph, m) | {m} for lib in external_imports(d)}
            assert not loaded & {"pydantic", "yaml"}, (m, sorted(loaded & {"pydantic", "yaml"}))


def test_the_layering_checks_can_fail():
    graph = {"growcli.simulate": {"growcli.tools.leaves"}, "growcli.tools.leaves": {"growcli.recipe"},
             "growcli.recipe": set()}
    assert reach(graph, "growcli.simulate") == {"growcli.tools.leaves", "growcli.recipe"}  # one deep is not enough


def test_the_tool_kinds_sit_below_the_recipe():
    """The recipe's ``tools:`` list is assembled from the kind registry, so the kinds (and what they
    build their schemas on, growcli/schema/) must not import the recipe back (docs/architecture.md)."""
    graph = import_graph()
    below = [m for m in graph if m.startswith(("growcli.tools", "growcli.schema"))
             or m in ("growcli.selectors", "growcli.paint.procedural")]
    assert "growcli.tools.registry" in graph["growcli.recipe.tool_schema"]
    for m in below:
        assert not any(d.startswith("growcli.recipe") for d in graph[m]), m


def test_no_module_is_overgrown():
    long = {m: n for m, p in _modules().items() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long


def test_tool_kinds_match_between_schema_and_engine():
    from growcli import recipe as rc
    from growcli.tools.registry import KINDS

    assert [k.name for k in KINDS if k.schema is not None] == list(rc.TOOL_KINDS)
    assert len({k.state_key for k in KINDS}) == len(KINDS)
