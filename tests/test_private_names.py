"""No module uses another module's underscore name (docs/architecture.md): ``from x import _y`` and
``x._y`` on an imported growcli module, in the package and in the tests alike. What a module keeps
private stays private; a name another module needs is public, with its docstring."""

from __future__ import annotations

import ast
from pathlib import Path

from test_architecture import ROOT, _modules, _resolve

def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_uses(module: str, source: str, is_package: bool, modules) -> set[tuple[str, str]]:
    """``(module, 'other.module._name')`` for each underscore name of another growcli module that
    ``source`` imports (``from other import _name``) or reads off an imported module (``other._name``)."""
    tree = ast.parse(source)
    found = set()
    bound = {}  # local name -> the growcli module it is bound to
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = _resolve(module, is_package, node)
            for a in node.names:
                if f"{base}.{a.name}" in modules:
                    bound[a.asname or a.name] = f"{base}.{a.name}"
                elif _private(a.name) and base in modules and base != module:
                    found.add((module, f"{base}.{a.name}"))
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name in modules and a.asname:
                    bound[a.asname] = a.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in bound
                and _private(node.attr) and bound[node.value.id] != module):
            found.add((module, f"{bound[node.value.id]}.{node.attr}"))
    return found


def all_private_uses() -> set[tuple[str, str]]:
    modules = _modules()
    found = set()
    for mod, path in modules.items():
        found |= private_uses(mod, path.read_text(), path.name == "__init__.py", modules)
    for path in sorted((ROOT / "tests").glob("*.py")):
        found |= private_uses(f"tests.{path.stem}", path.read_text(), False, modules)
    return found


def test_no_module_uses_another_modules_underscore_names():
    found = all_private_uses()
    assert not found, sorted(found)


def test_the_check_sees_both_forms():
    modules = {"growcli.a": Path("a.py"), "growcli.b": Path("b.py"), "growcli": Path("__init__.py")}
    src = "from .a import _x, y\nfrom . import a as A\nfrom . import __version__\nA._z()\nA.w()\n"
    assert private_uses("growcli.b", src, False, modules) == {("growcli.b", "growcli.a._x"), ("growcli.b", "growcli.a._z")}
    assert private_uses("growcli.a", "def _x(): pass\n_x()\n", False, modules) == set()
