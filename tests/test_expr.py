"""Procedural fields: the expression language (growcli.expr) and the surface tool's `field` (growcli.paint.procedural)."""

import builtins
import math
from pathlib import Path

import numpy as np
import pytest

from growcli import expr as X
from growcli import growth
from growcli.output import state as io
from growcli.output import meshfile
from growcli.paint import procedural
from growcli import recipe as rc
from growcli.cli import main
from growcli.primitives import disc, rectangle
from growcli.surface import Surface
from growcli.tools.toolset import ToolSet

ROOT = Path(__file__).resolve().parent.parent


def value(text: str, **env) -> float:
    return float(X.evaluate(text, env, 1)[0])


def error(text: str, **env) -> X.ExprError:
    with pytest.raises(X.ExprError) as e:
        X.evaluate(text, env, None if env else 1)
    return e.value


# ---- parsing ----------------------------------------------------------------------------------


@pytest.mark.parametrize("text, want", [
    ("1 + 2 * 3", 7), ("(1 + 2) * 3", 9), ("1 - 2 - 3", -4), ("8 / 4 / 2", 1), ("-2^2", -4), ("2^3^2", 512),
    ("2^-1", 0.5), ("-(2)^2", -4), ("(-2)^2", 4), ("2 * -3", -6), ("--3", 3), ("+3", 3), ("1 + 2 > 2", 1),
    ("1 < 2 and 2 < 1", 0), ("not 0 or 0", 1), ("not 1 and 1", 0), ("0 or 2 == 2", 1), ("1 != 1", 0),
    ("3 >= 3", 1), ("3 <= 2.5", 0), (".5 + 1e-1 + 2.", 2.6), ("1.5E+1", 15), ("pi", math.pi), ("e", math.e),
    ("2*pi - pi", math.pi), ("max(1, 5, 3) - min(4, 2, 8)", 3), ("if(0, 1, 2) + if(-1, 10, 20)", 12),
])
def test_precedence_and_literals(text, want):
    assert value(text) == pytest.approx(want, rel=1e-15)


def test_syntax_errors_have_a_column_and_a_caret():
    e = error("1 + (x))", x=np.zeros(2))
    assert e.column == 8 and "unexpected ')'" in e.message
    assert e.caret() == "1 + (x))\n       ^"
    assert str(e).splitlines()[1:] == ["  1 + (x))", "         ^"]
    assert e.oneline() == "unexpected ')' (no '(' to close) at column 8 (after \"1 + (x)\")"
    for text, col, what in [("1 +", 4, "expected a value, got the end"), ("(1 + 2", 7, "expected ')'"),
                            ("2x", 2, "missing operator"), ("1 2", 3, "expected an operator"),
                            ("1 < 2 < 3", 7, "comparisons do not chain"), ("2 ** 3", 3, "use ^ for powers"),
                            ("x = 1", 3, "use =="), ("a && b", 3, "use and"), ("sin(1,", 7, "expected a value"),
                            ("min(1 2)", 7, "expected ',' or ')'"), ("@", 1, "unexpected character")]:
        with pytest.raises(X.ExprError) as ei:
            X.parse(text)
        assert (ei.value.column, what in ei.value.message) == (col, True), (text, ei.value)


def test_only_the_grammar_is_reachable(monkeypatch):
    # attribute access, dunders, strings, indexing, and functions outside the table are refused
    for text, what in [("x.real", "attribute access"), ("(1).imag", "attribute access"), ("__import__(1)", "'_'"),
                       ("a_b", "'_'"), ("'os'", "strings"), ('"a"', "strings"), ("x[0]", "unexpected '['"),
                       ("eval(1)", "unknown function 'eval'"), ("exec(1)", "unknown function"),
                       ("open(1)", "unknown function"), ("system(1)", "unknown function"),
                       ("where(1, 2, 3)", "did you mean 'if'"), ("lambda", "unknown name 'lambda'"),
                       ("x(1)", "x is not a function"), ("sin", "sin is a function"), ("and", "expected a value")]:
        with pytest.raises(X.ExprError) as ei:
            X.parse(text)
        assert what in ei.value.message, (text, ei.value)

    # and evaluation never goes through Python's own evaluator
    def boom(*a, **k):
        raise AssertionError("eval/exec/compile called")

    for name in ("eval", "exec", "compile"):
        monkeypatch.setattr(builtins, name, boom)
    X.parse.cache_clear()
    assert value("sin(x)^2 + cos(x)^2 + if(x > 0, log(x), 0) * 0", x=0.7) == pytest.approx(1.0)


def test_unknown_names_list_the_known_ones_and_arity_is_checked():
    e = error("1 + radius")
    assert e.column == 5
    assert "unknown name 'radius'" in e.message and "known names: x, y, z, r, rho, theta, phi, h, u, v, d, t, pi, e" in e.message
    e = error("sine(x)")
    assert "did you mean 'sin'?" in e.message and "known functions: sin, cos" in e.message and "noise" in e.message
    assert "sin takes 1 argument (got 2)" in error("sin(1, 2)").message
    assert "clamp takes 3 arguments (got 2)" in error("clamp(1, 2)").message
    assert "min takes at least 2 arguments (got 1)" in error("min(1)").message


def test_length_and_depth_limits():
    d = X.MAX_DEPTH
    assert value("(" * d + "1" + ")" * d) == 1
    assert "nested too deeply" in error("(" * (d + 1) + "1" + ")" * (d + 1)).message
    assert "nested too deeply" in error("-" * (d + 1) + "1").message
    assert value(" + ".join(["1"] * d)) == d  # a chain is a deep tree too
    assert "nested too deeply" in error(" + ".join(["1"] * (d + 1))).message
    assert "characters long" in error("1" + " " * X.MAX_LENGTH).message
    assert "empty" in error("  ").message
    ex = X.parse("x * noise(x, y, 0) + t")
    assert ex.names == {"x", "y", "t"} and ex.functions == {"noise"} and not ex.constant
    assert X.parse("2 * pi").constant


# ---- evaluation -------------------------------------------------------------------------------


def test_evaluator_matches_numpy_on_arrays():
    rng = np.random.default_rng(0)
    x, y, z = rng.uniform(-2, 2, (3, 200))
    env = {"x": x, "y": y, "z": z, "t": 0.3}

    def smooth(e0, e1, a):
        s = np.clip((a - e0) / (e1 - e0), 0, 1)
        return s * s * (3 - 2 * s)

    cases = {
        "sin(x) * cos(y) + exp(-z^2)": np.sin(x) * np.cos(y) + np.exp(-z**2),
        "atan2(y, x) + atan(x) + tan(z / 4)": np.arctan2(y, x) + np.arctan(x) + np.tan(z / 4),
        "asin(x / 2) - acos(y / 2)": np.arcsin(x / 2) - np.arccos(y / 2),
        "sqrt(abs(x)) + log(1 + x^2) + pow(abs(y), 1.5)": np.sqrt(abs(x)) + np.log(1 + x**2) + abs(y) ** 1.5,
        "clamp(x, -0.5, 0.5) + mix(x, y, 0.25)": np.clip(x, -0.5, 0.5) + x + (y - x) * 0.25,
        "smoothstep(-1, 1, x) + step(0, y)": smooth(-1, 1, x) + (y >= 0),
        "fract(3 * x) + mod(y, 0.3) + floor(z) + ceil(x) + sign(y)":
            3 * x - np.floor(3 * x) + y - 0.3 * np.floor(y / 0.3) + np.floor(z) + np.ceil(x) + np.sign(y),
        "min(x, y, z) + max(x, y)": np.minimum(np.minimum(x, y), z) + np.maximum(x, y),
        "if(x > y, x, y) - max(x, y)": np.zeros_like(x),
        "(x > 0) * 2 + (y <= 0) + (x == x) - (z != z)": (x > 0) * 2.0 + (y <= 0) + 1.0,
        "x > 0 and y > 0 or z > 1": ((x > 0) & (y > 0) | (z > 1)) * 1.0,
        "not (x > 0)": (x <= 0) * 1.0,
        "degrees(radians(x)) + t": x + 0.3,
        "-x^2 / 2 - y": -(x**2) / 2 - y,
    }
    for text, want in cases.items():
        got = X.evaluate(text, env)
        assert got.shape == (200,) and np.allclose(got, want, rtol=1e-13, atol=1e-13), text
    assert np.array_equal(X.evaluate("2 + t", {"t": 1.0}, 5), np.full(5, 3.0))  # constants broadcast


def test_branches_are_evaluated_only_where_taken():
    x = np.array([2.0, -1.0, 0.0, 4.0])
    assert np.allclose(X.evaluate("if(x > 0, log(x), -1)", {"x": x}), np.where(x > 0, np.log(np.abs(x) + (x == 0)), -1))
    assert np.array_equal(X.evaluate("x > 0 and log(x) > 1", {"x": x}), [0, 0, 0, 1])
    assert np.array_equal(X.evaluate("x <= 0 or sqrt(x) > 1.5", {"x": x}), [0, 1, 1, 1])
    # without the guard, the error names the first bad element: its row in the caller's array
    e = error("log(x)", x=x)
    assert e.row == 1 and e.column == 1 and "log of -1 (expected a number > 0)" in e.message
    e = error("if(x < 0, 1, 1 / (x - 4))", x=x)  # row 3 of the whole array, not of the branch
    assert e.row == 3 and e.column == 16 and e.message == "division by zero"


def test_evaluation_errors_are_reported_clearly():
    x = np.array([1.0, 0.5, 3.0])
    for text, col, row, what in [
        ("1 / (x - 0.5)", 3, 1, "division by zero"),
        ("sqrt(1 - x)", 1, 2, "sqrt of -2 (expected a number >= 0)"),
        ("exp(400 * x)", 1, 2, "exp() of 1200 overflows"),
        ("(0 - x) ^ 0.5", 9, 0, "-1 ^ 0.5 is not a finite real number"),
        ("acos(x)", 1, 2, "acos of 3 (expected a number in [-1, 1])"),
        ("mod(x, x - 1)", 1, 0, "mod by zero"),
        ("smoothstep(1, 1, x)", 1, 0, "smoothstep with equal edges 1 and 1"),
        ("x * 1e300 * 1e10", 11, 0, "'*' of 1e+300, 1e+10 overflows"),
    ]:
        e = error(text, x=x)
        assert (e.column, e.row) == (col, row) and what in e.message, (text, e)
    e = error("1 / 0")
    assert e.row is None and e.oneline() == 'division by zero at column 3 (after "1")'
    assert "d is not finite" in error("d + 1", d=np.array([0.0, np.inf])).message
    with pytest.raises(X.ExprError, match="noise needs a seed"):
        X.evaluate("noise(x, 0, 0)", {"x": x})


# ---- noise ------------------------------------------------------------------------------------


def test_noise_is_deterministic_per_seed_and_key():
    rng = np.random.default_rng(1)
    P = rng.uniform(-5, 5, (3, 500))
    a = X.perlin(X.noise_table(7, "tool"), *P)
    assert np.array_equal(a, X.perlin(X.noise_table(7, "tool"), *P))
    for other in (X.noise_table(8, "tool"), X.noise_table(7, "other")):
        b = X.perlin(other, *P)
        assert np.abs(a - b).mean() > 0.05  # another pattern, not a shifted copy of the same values
    assert np.abs(a).max() <= 1.1 and 0.1 < a.std() < 0.5 and abs(a.mean()) < 0.05
    t = X.noise_table(7, "tool")
    assert np.allclose(X.perlin(t, *(P + 256.0)), a, atol=1e-9)  # period 256
    lattice = np.floor(P) - t.offset[:, None]  # gradient noise is 0 on its (seeded) lattice
    assert np.allclose(X.perlin(t, *lattice), 0.0, atol=1e-9)
    via = X.evaluate("noise(x, y, z)", {"x": P[0], "y": P[1], "z": P[2]}, noise=t)
    assert np.array_equal(via, a)


def test_noise_is_smooth():
    t = X.noise_table(3, "s")
    s = np.linspace(0.0, 6.0, 60001)  # h = 1e-4, along a diagonal line
    h = s[1] - s[0]
    n = X.perlin(t, s, 0.37 * s + 0.1, -0.61 * s + 0.2)
    d1 = np.diff(n) / h
    d2 = np.diff(n, 2) / h**2
    assert np.abs(d1).max() < 5.0  # Lipschitz: no jumps at the lattice cells
    assert np.abs(d2).max() < 60.0  # C²: the second difference stays bounded too
    assert np.abs(np.diff(d2)).max() * h < 0.05  # and continuous (a jump would be O(1), not O(h))
    assert np.ptp(n) > 0.3


# ---- the recipe's field -----------------------------------------------------------------------


def write(tmp_path, field_yaml: str, extra: str = "", mesh="{shape: rectangle, width: 2.0, height: 1.0, edge: 0.2}",
          growth_yaml: str = "") -> Path:
    p = tmp_path / "r.yaml"
    p.write_text(f"name: t\nmesh: {mesh}\ntime: {{duration: 1.0, step: 0.25}}\n"
                 "tools:\n  - surface:\n      name: s\n      region: {all: true}\n"
                 f"{growth_yaml}      field:\n{field_yaml}{extra}")
    return p


def validate(capsys, path) -> tuple[int, str]:
    code = main(["validate", str(path)])
    return code, capsys.readouterr().err


def test_cli_reports_field_errors_at_their_line_and_column(tmp_path, capsys):
    p = write(tmp_path, '        d1: "1 + (x))"\n        d2: "1"\n')
    code, err = validate(capsys, p)
    assert code == 2
    assert err.strip() == (f"{p}:9:13: tools.0.surface.field.d1: unexpected ')' (no '(' to close) at column 8"
                           ' (after "1 + (x)")')
    cases = [
        ('        d1: 1 + radius\n        d2: 1\n', "9:13: tools.0.surface.field.d1: unknown name 'radius'"),
        ('        d1: "1 + d"\n        d2: "1"\n', "9:13: tools.0.surface.field.d1: uses d, the geodesic distance"),
        ('        d1: "1"\n        d2: "1"\n        pace: "1 + t"\n',
         "11:15: tools.0.surface.field.pace: pace may not depend on t"),
        ('        d1: "1 - 1"\n        d2: "1"\n', "9:13: tools.0.surface.field.d1: '1 - 1' is 0 (expected > 0)"),
        ('        intensity: "log(0)"\n', "9:20: tools.0.surface.field.intensity: log of 0 (expected a number > 0) at column 1"),
        ('        angle: "x"\n', "6:7: tools.0.surface.growth: missing required key 'growth'"),
        ('        center: [0, 0, 0]\n', "8:7: tools.0.surface.field: a field needs at least one of: d1, d2, angle"),
        ('        d1: "1"\n        d2: "1"\n        colour: "1"\n', "11:9: tools.0.surface.field.colour: unknown key"),
        ('        d1: true\n        d2: "1"\n', "9:13: tools.0.surface.field.d1: got true (expected a string)"),
    ]
    for field_yaml, want in cases:
        p = write(tmp_path, field_yaml)
        code, err = validate(capsys, p)
        assert code == 2 and f"{p}:{want}" in err, (field_yaml, err)
    p = write(tmp_path, '        d1: "1"\n', growth_yaml="      rigid: true\n")
    code, err = validate(capsys, p)
    assert code == 2 and "tools.0.surface.field: a rigid surface does not grow (remove field or rigid)" in err
    # numbers are constant expressions; d with a source is fine
    p = write(tmp_path, "        d1: 1.25\n        d2: 2\n        angle: \"10 * d\"\n        source: {point: [0, 0, 0]}\n")
    assert validate(capsys, p)[0] == 0
    recipe = rc.load_recipe(p)
    assert recipe.tools[0].surface.field.expressions() == {"d1": "1.25", "d2": "2", "angle": "10 * d"}
    assert recipe.resolved()["tools"][0]["surface"]["field"]["d1"] == "1.25"


def test_field_and_texture_may_not_paint_the_same_value(tmp_path, capsys):
    import OpenImageIO as oiio

    img = np.zeros((1, 1, 3), dtype=np.float32)
    out = oiio.ImageOutput.create(str(tmp_path / "t.exr"))
    out.open(str(tmp_path / "t.exr"), oiio.ImageSpec(1, 1, 3, oiio.FLOAT))
    out.write_image(img)
    out.close()
    tex = "      texture: {file: t.exr, channels: {d1: r, intensity: g}}\n"
    p = write(tmp_path, '        d2: "1"\n        intensity: "x > 0"\n', growth_yaml=tex)
    code, err = validate(capsys, p)
    assert code == 2 and "tools.0.surface.field.intensity: the texture and field both paint intensity" in err
    p = write(tmp_path, '        d2: "1 + 0.1 * x"\n', growth_yaml=tex.replace(", intensity: g", ""))
    assert validate(capsys, p)[0] == 0  # d1 from the texture, d2 from the field: no growth needed


def test_setup_errors_name_the_field_the_vertex_and_the_time(tmp_path, capsys):
    out = str(tmp_path / "out")
    for field_yaml, want in [
        ('        d1: "x"\n        d2: "1"\n',
         "tools.0.surface.field.d1: d1 is -1 at vertex 0 (material x, y, z = -1, -0.5, 0) (expected > 0 in the tool's region)"),
        ('        d1: "1 / x"\n        d2: "1"\n', "tools.0.surface.field.d1: division by zero at column 3"),
        ('        d1: "0.5 - t"\n        d2: "1"\n', "tools.0.surface.field.d1: d1 is -0.125 at vertex 0"),
    ]:
        p = write(tmp_path, field_yaml)
        assert main(["run", str(p), "-o", out, "--quiet"]) == 2, field_yaml
        err = capsys.readouterr().err
        assert want in err and "Traceback" not in err, err
    assert "at t = 0.625" in err
    # u and v: the mesh's UVs (a rectangle's natural ones); an icosphere has none
    p = write(tmp_path, '        d1: "1 + u"\n        d2: "1"\n', mesh="{shape: icosphere, radius: 1.0, edge: 0.4}")
    assert main(["run", str(p), "-o", out, "--quiet"]) == 2
    assert "tools.0.surface.field.d1: u and v are the mesh's UV coordinates, and the mesh has none" in capsys.readouterr().err


def sheet(edge=0.1):
    return Surface.from_mesh(*rectangle(2.0, 1.0, edge))


def make_recipe(field: dict, mesh=None, **tool):
    data = {"name": "t", "seed": 5, "mesh": mesh or {"shape": "rectangle", "width": 2.0, "height": 1.0, "edge": 0.1},
            "time": {"duration": 1.0, "step": 0.25},
            "tools": [{"surface": {"name": "p", "region": {"all": True}, "field": field, **tool}}]}
    return rc.Recipe.model_validate(data)


def edge_growth(surf: Surface, logM: np.ndarray, dt: float) -> np.ndarray:
    rest, _ = growth.grow(surf.V, surf.F, surf.topo.E, surf.rest_len, surf.rest_H, logM, dt)
    return rest / surf.rest_len


def test_field_grows_exactly_the_painted_half():
    recipe = make_recipe({"d1": "1 + 0.5*(x > 0)", "d2": "1 + 0.5*(x > 0)"})
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    assert procedural.MATERIAL not in surf.fields  # no t: the values are stored, not the positions
    x = surf.V[:, 0]
    assert np.array_equal(surf.fields["field:p:d1"], np.where(x > 0, 1.5, 1.0))
    g = edge_growth(surf, ts.log_metric(surf, 0.0, 0.25), 0.25)
    xe = x[surf.topo.E]
    right, left = xe.min(axis=1) > 0, xe.max(axis=1) <= 0
    assert np.allclose(g[right], 1.5 ** 0.25, rtol=0, atol=1e-12) and np.allclose(g[left], 1.0, rtol=0, atol=1e-12)
    assert right.sum() > 100 and left.sum() > 100


def test_a_run_grows_the_painted_half(tmp_path):
    """End to end: `growcli run` with remeshing off keeps the vertices, so the rest lengths of the
    final state are the initial ones times 1.5^T on the x > 0 half, and unchanged on the other."""
    p = tmp_path / "half.yaml"
    p.write_text("name: half\nmesh: {shape: rectangle, width: 1.0, height: 0.5, edge: 0.1}\n"
                 "time: {duration: 0.5, step: 0.25}\nremesh: {enabled: false}\n"
                 "tools:\n  - surface:\n      name: p\n      region: {all: true}\n"
                 "      field: {d1: \"1 + 0.5*(x > 0)\", d2: \"1 + 0.5*(x > 0)\"}\n"
                 "output: {preview: false}\n")
    assert main(["run", str(p), "-o", str(tmp_path / "out"), "--quiet"]) == 0
    arrays, _ = io.load_checkpoint(tmp_path / "out" / "half" / "checkpoint.npz")
    start = Surface.from_mesh(*rectangle(1.0, 0.5, 0.1))
    assert np.array_equal(arrays["F"], start.F)
    g = arrays["rest_len"] / start.rest_len
    xe = start.V[:, 0][start.topo.E]
    right, left = xe.min(axis=1) > 0, xe.max(axis=1) <= 0
    assert np.allclose(g[right], 1.5 ** 0.5, rtol=1e-12) and np.allclose(g[left], 1.0, rtol=1e-12)
    assert right.sum() > 20 and left.sum() > 20


def test_time_dependent_fields_follow_the_material_through_remeshing():
    from growcli.remeshing.remesh import remesh

    recipe = make_recipe({"d1": "1 + 0.5 * (x > 0) * (t > 0.5)", "d2": "1"})
    ts, surf = ToolSet.from_recipe(recipe, sheet())
    assert np.array_equal(surf.fields[procedural.MATERIAL], surf.V)
    assert not np.any(ts.log_metric(surf, 0.0, 0.25))  # t = 0.125: off
    on = ts.log_metric(surf, 0.5, 0.25)  # t = 0.625: on, on the x > 0 half
    assert np.all(on[surf.V[:, 0] > 0].any(axis=(1, 2))) and not np.any(on[surf.V[:, 0] <= 0])
    # move the material, then remesh: the pattern is where the material went, not where x > 0 now is
    moved = surf.with_(V=surf.V + np.array([0.5, 0.0, 0.0]))
    out = remesh(moved.V, moved.F, moved.rest_len, moved.rest_H, 0.07, fields=moved.fields)
    s2 = Surface(out.V, out.F, out.rest_len, out.rest_H, out.fields)
    assert len(s2.V) > len(surf.V)
    L = ts.log_metric(s2, 0.5, 0.25)
    grows = L.any(axis=(1, 2))
    material_x = s2.fields[procedural.MATERIAL][:, 0]
    assert np.array_equal(grows, material_x > 0)
    assert np.allclose(material_x, s2.V[:, 0] - 0.5)


def test_distance_polar_variables_and_per_vertex_windows():
    mesh = {"shape": "disc", "radius": 1.0, "edge": 0.1}
    recipe = make_recipe({"d1": "1 + d", "d2": "1 + r", "angle": "degrees(theta)", "time_offset": "rho",
                          "pace": "2", "intensity": "2 * (x > 0)", "source": {"point": [0.0, 0.0, 0.0]}},
                         mesh=mesh)
    ts, surf = ToolSet.from_recipe(recipe, Surface.from_mesh(*disc(1.0, 0.1)))
    V = surf.V
    rad = np.linalg.norm(V[:, :2], axis=1)
    f = surf.fields
    assert np.abs(f["field:p:d"] - rad).max() < 0.1  # heat-method geodesic distance on a flat disc
    assert np.allclose(f["field:p:d2"], 1 + rad) and np.allclose(f["field:p:time_offset"], rad)
    theta = np.mod(np.arctan2(V[:, 1], V[:, 0]), 2 * np.pi)
    assert np.allclose(f["field:p:angle"], np.degrees(theta))
    assert np.array_equal(f["field:p:intensity"], (V[:, 0] > 0) * 1.0)  # 2 is clipped to 1
    # a vertex grows while 0 <= (t - rho) * 2 < 1: in [0.5, 0.75) only those with rho in (0, 0.75)
    L = ts.log_metric(surf, 0.5, 0.25)
    mean = (np.clip(0.75, rad, rad + 0.5) - np.clip(0.5, rad, rad + 0.5)) / 0.25
    grows = L.any(axis=(1, 2))
    assert np.array_equal(grows, (mean > 1e-12) & (V[:, 0] > 0))
    # an isotropic tensor at full weight: the trace is 2 log(d) times the window fraction
    tr = np.trace(L, axis1=1, axis2=2)
    want = mean * (np.log(1 + f["field:p:d"]) + np.log(1 + rad)) * 2 * (V[:, 0] > 0)
    assert np.allclose(tr, want, atol=1e-12)


def test_u_and_v_are_the_meshs_uvs():
    from growcli.scene import initial_surface

    recipe = make_recipe({"d1": "1 + u", "d2": "1 + v"})
    _ts, surf = ToolSet.from_recipe(recipe, initial_surface(recipe))
    x, y = surf.V[:, 0], surf.V[:, 1]
    assert np.allclose(surf.fields["field:p:d1"], 1.5 + x / 2) and np.allclose(surf.fields["field:p:d2"], 1.5 + y)


def test_noise_field_is_seeded_by_the_recipe_seed_and_tool_name():
    def d1(seed, name="p"):
        data = make_recipe({"d1": "1.5 + noise(3*x, 3*y, 0)", "d2": "1"}).model_dump(mode="json")
        data["seed"] = seed
        data["tools"][0]["surface"]["name"] = name
        _ts, surf = ToolSet.from_recipe(rc.Recipe.model_validate(data), sheet(0.2))
        return surf.fields[f"field:{name}:d1"]

    a = d1(1)
    assert np.array_equal(a, d1(1)) and not np.allclose(a, d1(2)) and not np.allclose(a, d1(1, "q"))
    assert 0.3 < np.ptp(a) < 2.0


@pytest.mark.slow  # three runs of a shipped recipe through the CLI, 6 CPU-seconds
def test_procedural_stripes_recipe_is_deterministic_and_ruffles(tmp_path):
    recipe = ROOT / "recipes" / "procedural_stripes.yaml"
    common = ["--quiet", "--set", "mesh.edge=0.12", "--set", "time.duration=1.0", "--set", "output.preview=false"]
    meshes = []
    for seed, where in ((3, "a"), (3, "b"), (4, "c")):
        out = tmp_path / where
        assert main(["run", str(recipe), "-o", str(out), "--seed", str(seed), *common]) == 0
        meshes.append((out / "procedural_stripes" / "procedural_stripes.ply").read_bytes())
    assert meshes[0] == meshes[1] and meshes[0] != meshes[2]
    V, _, _ = meshfile.read_mesh(tmp_path / "a" / "procedural_stripes" / "procedural_stripes.ply")
    assert np.ptp(V[:, 2]) > 0.3  # measured 0.54: the striped rim leaves the plane


def test_tools_command_shows_the_field(capsys):
    assert main(["tools"]) == 0
    out = capsys.readouterr().out.split("surface:")[1]
    assert "  field        {d1, d2, angle, intensity, time_offset, pace, source, center, axis} or null  [default none]" in out
