"""docs/DESIGN.md is the contract: the parts of it a program can check, checked against the code.

Operators are read from the source text (ast: no bpy); the batch parser, the exchange readers,
the diagnostics' attribute lists and the report's keys from the modules themselves (all
importable without bpy)."""
import ast
import math
import pathlib
import re

import pytest

from offset_inspector.batch import cli, inspect
from offset_inspector.bridge import result_groups
from offset_inspector.core import offset
from offset_inspector.core.formats import exchange
from offset_inspector.core.inspection import diagnostics, loops, scales

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "DESIGN.md").read_text(encoding="utf-8")
CODE_FILES = sorted([*ROOT.glob("core/**/*.py"), *ROOT.glob("bridge/*.py"),
                     *ROOT.glob("operators/*.py"), *ROOT.glob("ui/*.py"),
                     *ROOT.glob("batch/*.py"),
                     *(ROOT / name for name in ("registration.py", "__init__.py"))])


def section(heading, subsections=True):
    """The text under a Markdown heading (`## X` or `### X`, matched at its start) up to the
    next heading of the same or a higher level (of any level: subsections=False)."""
    level = len(heading.split(" ")[0]) if subsections else 6
    match = re.search(rf"^{re.escape(heading)}.*$", DOC, re.M)
    assert match, f"docs/DESIGN.md has no section {heading!r}"
    rest = DOC[match.end():]
    end = re.search(rf"^#{{1,{level}}} ", rest, re.M)
    return rest[:end.start()] if end else rest


def table_rows(text, first=r"`([^`]+)`"):
    """{first cell's backticked name: [the other cells]} of the table rows of a text whose first
    cell matches `first`; a first cell naming several (`a`, `b`) gives each."""
    rows = {}
    for line in text.splitlines():
        if not line.startswith("| ") or line.startswith("|---"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        for name in re.findall(first, cells[0]):
            rows[name] = cells[1:]
    return rows


def ticked(text):
    return set(re.findall(r"`([A-Za-z_][A-Za-z0-9_.]*)`", text))


def test_the_rule_is_stated_at_the_top():
    assert "this file is the contract; a change to the code that contradicts it changes this " \
           "file in the same commit" in DOC[:600].lower().replace("\n", " ").replace("**", "")


# ---------------------------------------------------------------- operators

def operator_classes():
    """{bl_idname: (property names annotated in the class body, module ast)} of operators/*.py."""
    found = {}
    for path in sorted((ROOT / "operators").glob("*.py")):
        module = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(module):
            if not isinstance(node, ast.ClassDef):
                continue
            idname = next((stmt.value.value for stmt in node.body
                           if isinstance(stmt, ast.Assign)
                           and any(getattr(t, "id", None) == "bl_idname" for t in stmt.targets)
                           and isinstance(stmt.value, ast.Constant)), None)
            if idname:
                properties = {stmt.target.id for stmt in node.body
                              if isinstance(stmt, ast.AnnAssign)
                              and isinstance(stmt.target, ast.Name)}
                found[idname] = properties
    return found


def enum_items():
    """{tuple name: identifiers} of the module-level *_ITEMS tuples of operators/*.py and of
    bridge/operator_options.py (the items the operators share with the panel), and the methods'
    enum (core.methods.ENUM_ITEMS, made from its table)."""
    from offset_inspector.core import methods
    items = {"methods.ENUM_ITEMS": {item[0] for item in methods.ENUM_ITEMS}}
    for path in [*sorted((ROOT / "operators").glob("*.py")), ROOT / "bridge/operator_options.py"]:
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name) \
                    and node.targets[0].id.endswith("_ITEMS"):
                items[node.targets[0].id] = {element.elts[0].value for element in node.value.elts}
    return items


OPERATOR_ROWS = table_rows(section("## Operators"), r"`(offset_inspector\.[a-z_]+)`")


def test_operator_ids_are_the_code_s():
    assert set(OPERATOR_ROWS) == set(operator_classes())


@pytest.mark.parametrize("idname", sorted(operator_classes()))
def test_operator_properties_are_the_code_s(idname):
    properties = operator_classes()[idname]
    label, listed, _ = OPERATOR_ROWS[idname]
    named = ticked(listed)
    assert properties <= named, f"{idname}: not in docs/DESIGN.md: {properties - named}"
    assert named <= properties | {"filepath"}, f"{idname}: not in the code: {named - properties}"


@pytest.mark.parametrize("idname", sorted(operator_classes()))
def test_operator_enum_values_are_the_code_s(idname):
    """Every enum value the row lists is one of the code's, and a row listing one value of an
    enum lists all of them."""
    listed = OPERATOR_ROWS[idname][1]
    values = set(re.findall(r"\b[A-Z][A-Z_]{2,}\b", listed))
    everything = set().union(*enum_items().values())
    assert values <= everything, f"{idname}: {values - everything}"
    for name, identifiers in enum_items().items():
        if values & identifiers:
            assert identifiers <= values, f"{idname}: {name} misses {identifiers - values}"


def test_operator_labels_are_the_code_s():
    labels = {}
    for path in sorted((ROOT / "operators").glob("*.py")):
        text = path.read_text(encoding="utf-8")
        for idname, label in re.findall(r'bl_idname = "([^"]+)"\s+bl_label = "([^"]+)"', text):
            labels[idname] = label
    assert labels == {idname: row[0] for idname, row in OPERATOR_ROWS.items()}


def class_annotations(path, class_name):
    module = ast.parse((ROOT / path).read_text(encoding="utf-8"))
    cls = next(n for n in ast.walk(module) if isinstance(n, ast.ClassDef) and n.name == class_name)
    return {s.target.id for s in cls.body if isinstance(s, ast.AnnAssign)}


def test_panel_settings_and_preferences_are_named():
    text = section("## Operators")
    named = ticked(text)
    panel = (ROOT / "ui" / "panel.py").read_text(encoding="utf-8")
    assert re.search(r'bl_idname = "OFFSET_INSPECTOR_PT_main"', panel)
    assert 'bl_category = "Offset"' in panel and "tab **Offset**" in text
    assert "OFFSET_INSPECTOR_PT_main" in named and "OFFSET_INSPECTOR_PG_settings" in named
    settings = class_annotations("ui/properties.py", "OFFSET_INSPECTOR_PG_settings")
    operator_properties = set().union(*operator_classes().values())
    assert settings - operator_properties <= named, settings - operator_properties - named
    preferences = class_annotations("ui/preferences.py", "OFFSET_INSPECTOR_AP_preferences")
    assert preferences <= named, preferences - named


# ---------------------------------------------------------------- oi_* names

def code_oi_names():
    """Every oi_* name the code writes or reads as a string literal."""
    names = set()
    for path in CODE_FILES:
        names |= set(re.findall(r"[\"'](oi_[a-z_]+)[\"']", path.read_text(encoding="utf-8")))
    return names


ATTRIBUTE_SECTION = section("## Mesh attributes")
ATTRIBUTE_ROWS = table_rows(ATTRIBUTE_SECTION, r"`(oi_[a-z_]+)`")


def test_every_oi_name_of_the_code_is_in_the_tables_and_back():
    assert set(ATTRIBUTE_ROWS) == code_oi_names()


def test_no_oi_name_outside_the_tables():
    """An oi_* name mentioned anywhere in docs/DESIGN.md is one of the tables'."""
    assert set(re.findall(r"\boi_[a-z_]*[a-z]\b", DOC)) <= set(ATTRIBUTE_ROWS)


@pytest.mark.parametrize("diagnostic", sorted(diagnostics.ATTRIBUTES))
def test_each_diagnostic_s_attributes_name_it(diagnostic):
    """The 'written by' cell of every attribute a diagnostic writes names that diagnostic."""
    for name in diagnostics.ATTRIBUTES[diagnostic]:
        written_by = ATTRIBUTE_ROWS[name][1]
        assert diagnostic in written_by, f"{name}: {written_by!r} lacks {diagnostic}"


def test_attribute_types():
    """The types the bridge gives them: floats, the two masks, the face indices, the colour."""
    kinds = {name: row[0] for name, row in ATTRIBUTE_ROWS.items() if "," in row[0]}
    for name in ("oi_degenerate", "oi_trimmed"):
        assert kinds[name] == "BOOLEAN, POINT"
    for name in ("oi_patch", "oi_shell_layer"):
        assert kinds[name] == "INT, FACE"
    assert kinds["oi_color"] == "FLOAT_COLOR, POINT"
    for name in scales.MEASURES:  # every attribute with a colour scale
        assert kinds[name] == "FLOAT, POINT"


# ---------------------------------------------------------------- batch command

def subparsers():
    """{subcommand: argparse parser} of cli.build_parser."""
    parser = cli.build_parser()
    action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return action.choices


SUBCOMMAND_ROWS = table_rows(section("### Subcommands"))


def test_subcommands_are_cli_s():
    assert set(SUBCOMMAND_ROWS) == set(subparsers())


@pytest.mark.parametrize("name", sorted(subparsers()))
def test_subcommand_options_and_choices_are_cli_s(name):
    parser = subparsers()[name]
    listed = SUBCOMMAND_ROWS[name][0]
    options = {o for a in parser._actions for o in a.option_strings} - {"-h", "--help"}
    assert set(re.findall(r"(?<![\w-])(--?[a-z][a-z-]*)", listed)) == options
    for action in parser._actions:
        for choice in action.choices or ():
            assert re.search(rf"\b{choice}\b", listed), f"{name} {action.dest}: {choice}"


def test_exit_codes_are_cli_s():
    text = section("## Batch command")
    assert (cli.EXIT_OK, cli.EXIT_FAILED, cli.EXIT_BAD_INPUT) == (0, 1, 2)
    for code in ("0 success", "1 when a demo part failed", "2 bad input"):
        assert code in text.replace("\n", " ")
    assert f"`{cli.PROG}: <reason>`" in text


def test_default_methods_and_diagnostics_are_the_batch_s():
    text = section("## Batch command")
    assert f"default {','.join(inspect.METHODS)}" in text
    for name in diagnostics.ATTRIBUTES:
        assert name.lower() in text


def function_keys(module_path, function_names):
    """String keys the named functions put into dicts: dict displays and d["key"] = ..."""
    module = ast.parse((ROOT / module_path).read_text(encoding="utf-8"))
    keys = set()
    for node in ast.walk(module):
        if isinstance(node, ast.FunctionDef) and node.name in function_names:
            for inner in ast.walk(node):
                if isinstance(inner, ast.Dict):
                    keys |= {k.value for k in inner.keys if isinstance(k, ast.Constant)}
                if isinstance(inner, ast.Assign):
                    keys |= {t.slice.value for t in inner.targets if isinstance(t, ast.Subscript)
                             and isinstance(t.slice, ast.Constant)}
    return keys


def test_report_json_keys_are_batch_inspect_s():
    text = section("### report.json")
    keys = function_keys("batch/inspect.py",
                         {"figures", "report", "bound_figures", "result_counts", "diagnose"})
    keys |= set(inspect.METHOD_FIGURES) | {result_groups.PIECES, result_groups.TRIANGLES}
    assert keys <= ticked(text), keys - ticked(text)


def test_report_loops_fields_are_the_loops_figures():
    """An offset's `loops` in report.json is core.inspection.loops.Loops.figures()."""
    figures = loops.Loops(flagged=[], distance=[], count=0, area=0.0).figures()
    assert {"loops"} | set(figures) <= ticked(section("### report.json"))


# ---------------------------------------------------------------- exchange format

KIND_ROWS = table_rows(section("## Exchange format", subsections=False), r"^`([a-z_]+)`$")


def reader_fields():
    """{kind: (required, optional)} from each reader's check_fields call."""
    module = ast.parse((ROOT / "core" / "formats" / "exchange.py").read_text(encoding="utf-8"))
    functions = {n.name: n for n in module.body if isinstance(n, ast.FunctionDef)}
    fields = {}
    for kind, reader in exchange.READERS.items():
        call = next(n for n in ast.walk(functions[reader.__name__]) if isinstance(n, ast.Call)
                    and getattr(n.func, "attr", None) == "check_fields")
        fields[kind] = tuple({e.value for e in arg.elts} for arg in call.args)
    return fields


def test_kinds_are_the_readers_and_writers():
    assert set(KIND_ROWS) == set(exchange.READERS) == set(exchange.WRITERS)


@pytest.mark.parametrize("kind", sorted(exchange.READERS))
def test_fields_of_each_kind_are_the_reader_s(kind):
    engine_class, required, optional = KIND_ROWS[kind]
    assert (ticked(required), ticked(optional)) == reader_fields()[kind]
    assert engine_class.strip("`").rsplit(".", 1)[-1] in {
        "BSplineSurface", "BSplineCurve", "TriangularBezier", "ScalarSpline"}


def test_top_level_of_the_format():
    text = section("## Exchange format")
    assert f'{{"format": "{exchange.FORMAT}", "version": {exchange.VERSION}, "entities": [...]}}' \
        in text
    assert f"deeper than\n  {exchange.MAX_DEPTH}" in text or f"deeper than {exchange.MAX_DEPTH}" \
        in text
    assert f"more than 1e{math.log10(exchange.MAX_WEIGHT_RATIO):.0f}" in text


# ---------------------------------------------------------------- meta keys

META_ROWS = table_rows(section("### Meta keys"))


def code_string_literals():
    literals = set()
    for path in CODE_FILES:
        literals |= set(re.findall(r"[\"']([a-z_]+)[\"']", path.read_text(encoding="utf-8")))
    return literals


def test_meta_keys_of_the_table_are_the_code_s():
    missing = set(META_ROWS) - code_string_literals()
    assert not missing, f"meta keys the code does not write: {missing}"


def test_the_code_s_figure_lists_are_in_the_meta_section():
    named = ticked(section("### Meta keys"))
    figures = set(offset.SUMMARY_KEYS) | set(result_groups.LARGEST) | \
        set(inspect.METHOD_FIGURES)
    assert figures <= named, figures - named


# ---------------------------------------------------------------- versions

def test_tested_blender_versions_are_the_makefile_s():
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    tested = set(re.search(r"^BLENDERS := (.+)$", makefile, re.M).group(1).split())
    manifest = (ROOT / "blender_manifest.toml").read_text(encoding="utf-8")
    minimum = re.search(r'^blender_version_min = "([^"]+)"', manifest, re.M).group(1)
    assert set(re.findall(r"\b[45]\.\d+\.\d+\b", DOC)) == tested | {minimum}
    compat = (ROOT / "bridge" / "compat.py").read_text(encoding="utf-8")
    assert all(version in compat for version in tested)


def test_the_report_s_network_keys_are_the_network_summary_s():
    """The keys of network_section on two flat patches side by side (one grid component)."""
    import numpy as np
    from offset_inspector.core.splines.bspline import BSplineSurface
    knots = [0.0, 0.0, 1.0, 1.0]
    patches = [BSplineSurface((1, 1), (knots, knots),
                              [[[x, 0, 0], [x, 1, 0]], [[x + 1, 0, 0], [x + 1, 1, 0]]],
                              name=f"p{x}") for x in range(2)]
    found = inspect.network_section(patches)
    assert np.array_equal([c["size"] for c in found["components"]], [2])
    keys = set(found) | set(found["components"][0])
    assert keys <= ticked(section("### report.json")), keys - ticked(section("### report.json"))
