"""The settings table against what Python shows of it: `vsao.SETTINGS`, `vsao.SETTING_TABLE` and
the keywords and literals of `Renderer.render` in the stub (python/vsao/__init__.pyi)."""

import ast
import pathlib

import vsao

STUB = pathlib.Path(__file__).resolve().parents[1] / "python" / "vsao" / "__init__.pyi"


def render_keywords():
    """The keyword-only parameters of the first `Renderer.render` overload, with their annotations."""
    tree = ast.parse(STUB.read_text())
    renderer = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Renderer")
    render = next(n for n in renderer.body if isinstance(n, ast.FunctionDef) and n.name == "render")
    return {a.arg: a.annotation for a in render.args.kwonlyargs}


def literals(annotation):
    """The strings of every `Literal[...]` in an annotation."""
    return {
        n.value
        for sub in ast.walk(annotation)
        if isinstance(sub, ast.Subscript) and getattr(sub.value, "id", "") == "Literal"
        for n in ast.walk(sub.slice)
        if isinstance(n, ast.Constant) and isinstance(n.value, str)
    }


def test_settings_are_the_tables_but_the_radius():
    names = [row["name"] for row in vsao.SETTING_TABLE]
    assert "radius" in names
    assert list(vsao.SETTINGS) == ["preset"] + [n for n in names if n != "radius"]


def test_the_stub_takes_every_setting_with_the_tables_choices():
    keywords = render_keywords()
    assert sorted(keywords) == sorted(vsao.SETTINGS)
    for row in vsao.SETTING_TABLE:
        if row["name"] == "radius":
            continue
        annotation = keywords[row["name"]]
        if row["kind"] == "choice":
            assert literals(annotation) == set(row["choices"]), row["name"]
        if row["kind"] == "switch":
            assert literals(annotation) == {"on", "off"}, row["name"]
        if row["auto"]:
            assert "auto" in literals(annotation), row["name"]
