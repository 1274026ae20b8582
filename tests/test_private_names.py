"""No module uses another module's underscore name (docs/architecture.md): ``from x import _y`` and
``x._y`` on an imported growcli module, in the package and in the tests alike. What a module keeps
private stays private; a name another module needs is public, with its docstring."""

from __future__ import annotations

import ast
from pathlib import Path

from test_architecture import ROOT, _modules, _resolve

# The remaining offenders, all names of growcli/recipe/ and growcli/mechanics/, which other branches
# are rewriting now: the lead renames them to public names after those are merged, and this list
# shrinks to nothing. No entry may be added.
LEFT_FOR_THE_LEAD = {
    ("growcli.recipe.blocks", "growcli.recipe.yamltree._describe"),
    ("growcli.recipe.checks", "growcli.recipe.sections._STEP_TOL"),
    ("growcli.recipe.checks", "growcli.recipe.yamltree._Tree"),
    ("growcli.recipe.loading", "growcli.recipe.checks._cross_checks"),
    ("growcli.recipe.loading", "growcli.recipe.messages._to_diagnostics"),
    ("growcli.recipe.loading", "growcli.recipe.sweeps._NO_SWEEP"),
    ("growcli.recipe.loading", "growcli.recipe.sweeps._apply_point"),
    ("growcli.recipe.loading", "growcli.recipe.sweeps._copy_tree"),
    ("growcli.recipe.loading", "growcli.recipe.sweeps._sweep_blocks"),
    ("growcli.recipe.loading", "growcli.recipe.sweeps._take_sweep"),
    ("growcli.recipe.loading", "growcli.recipe.yamltree._Tree"),
    ("growcli.recipe.loading", "growcli.recipe.yamltree._apply_override"),
    ("growcli.recipe.loading", "growcli.recipe.yamltree._parse"),
    ("growcli.recipe.loading", "growcli.recipe.yamltree._set"),
    ("growcli.recipe.messages", "growcli.recipe.blocks._ONE_OF"),
    ("growcli.recipe.messages", "growcli.recipe.blocks._TAGS"),
    ("growcli.recipe.messages", "growcli.recipe.yamltree._Tree"),
    ("growcli.recipe.messages", "growcli.recipe.yamltree._describe"),
    ("growcli.recipe.schema", "growcli.recipe.blocks._Model"),
    ("growcli.recipe.schema", "growcli.recipe.blocks._check"),
    ("growcli.recipe.schema", "growcli.recipe.blocks._keyed"),
    ("growcli.recipe.schema", "growcli.recipe.blocks._omit_defaults"),
    ("growcli.recipe.schema", "growcli.recipe.blocks._one_of"),
    ("growcli.recipe.schema", "growcli.recipe.blocks._tag"),
    ("growcli.recipe.schema", "growcli.recipe.sections._Primitive"),
    ("growcli.recipe.sections", "growcli.recipe.blocks._Model"),
    ("growcli.recipe.sections", "growcli.recipe.blocks._check"),
    ("growcli.recipe.sections", "growcli.recipe.blocks._keyed"),
    ("growcli.recipe.sections", "growcli.recipe.blocks._omit_defaults"),
    ("growcli.recipe.sections", "growcli.recipe.blocks._one_of"),
    ("growcli.recipe.sections", "growcli.recipe.blocks._tag"),
    ("growcli.recipe.sections", "growcli.recipe.yamltree._describe"),
    ("growcli.recipe.sweeps", "growcli.recipe.yamltree._Tree"),
    ("growcli.recipe.sweeps", "growcli.recipe.yamltree._describe"),
    ("growcli.recipe.sweeps", "growcli.recipe.yamltree._path_str"),
    ("growcli.recipe.sweeps", "growcli.recipe.yamltree._set"),
    ("growcli.recipe.tool_schema", "growcli.recipe.blocks._Model"),
    ("growcli.recipe.tool_schema", "growcli.recipe.blocks._check"),
    ("growcli.recipe.tool_schema", "growcli.recipe.blocks._keyed"),
    ("growcli.recipe.tool_schema", "growcli.recipe.blocks._omit_defaults"),
    ("growcli.recipe.tool_schema", "growcli.recipe.blocks._tag"),
    ("growcli.recipe.tool_schema", "growcli.recipe.yamltree._oneline"),
    ("tests.test_recipe", "growcli.recipe.messages._message"),
    ("tests.test_recipe", "growcli.recipe.yamltree._Loader"),
    ("tests.test_recipe", "growcli.recipe.yamltree._scalar"),
    ("tests.test_energies", "growcli.mechanics.bending._ATAN_P"),
    ("tests.test_energies", "growcli.mechanics.bending._TAN_PI_8"),
    ("tests.test_energies", "growcli.mechanics.membrane._half_inverse_kernel"),
    ("tests.test_energies", "growcli.mechanics.membrane._layout_kernel"),
}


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
    extra = all_private_uses() - LEFT_FOR_THE_LEAD
    assert not extra, sorted(extra)


def test_the_remaining_offenders_are_all_in_the_recipe_or_mechanics():
    inside = ("growcli.recipe.", "growcli.mechanics.", "growcli.tools.")
    assert all(user.startswith((*inside, "tests.")) and name.startswith(inside) for user, name in LEFT_FOR_THE_LEAD)


def test_the_check_sees_both_forms():
    modules = {"growcli.a": Path("a.py"), "growcli.b": Path("b.py"), "growcli": Path("__init__.py")}
    src = "from .a import _x, y\nfrom . import a as A\nfrom . import __version__\nA._z()\nA.w()\n"
    assert private_uses("growcli.b", src, False, modules) == {("growcli.b", "growcli.a._x"), ("growcli.b", "growcli.a._z")}
    assert private_uses("growcli.a", "def _x(): pass\n_x()\n", False, modules) == set()
