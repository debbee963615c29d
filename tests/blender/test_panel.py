"""The sidebar panel drawn by its own code into a real Blender UILayout, on real scenes.

Background mode (the bpy module) has a window but no GPU. A popup menu's layout can be filled
there: every prop, operator, icon and keyword the panel passes is checked by Blender exactly as
in the sidebar (an unknown icon, keyword or operator property raises; an unknown property or
operator is left out, with a warning, which the exact sets below catch). Only showing the popup
(popmenu_end__internal: it builds a region) segfaults, so the popup is never ended: Blender
reports the blocks left (about 20 kB a draw) as "Not freed memory blocks" when pytest exits.
What was drawn is read back with UILayout.introspect(): labels, RNA paths of the properties,
and each button's operator call with the properties the panel set on it.
"""
import ast
import json

import numpy as np
import pytest
from hypothesis import given, settings as hypothesis_settings, strategies as st

from ..conftest import ROOT
from ..support import converted, offset_bottle

SETTINGS = "OFFSET_INSPECTOR_PG_settings"
ALWAYS_SHOWN = {"method", "distance", "tolerance", "distance_source", "diagnostic",
                "shell_thickness", "shell_follows_distance"}


class Drawn:
    """The panel as drawn: `labels` (texts in order), `properties` {name: shown text} of the
    scene settings, `buttons` {operator idname: {property: value}}, `rows` (texts per row)."""

    def __init__(self, tree):
        self.labels, self.properties, self.buttons, self.rows = [], {}, {}, []
        self.result = last_result_box(tree)
        self.tree = tree
        self.read(tree)

    def read(self, items):
        for item in items:
            if "items" in item:
                if item["type"] == 'LAYOUT_ROW':
                    self.rows.append([i.get("draw_string") for i in item["items"]])
                self.read(item["items"])
            elif "operator" in item:
                call = ast.parse(item["operator"], mode="eval").body  # bpy.ops.a.b(k=v, ...)
                idname = f"{call.func.value.attr}.{call.func.attr}"
                assert idname not in self.buttons, f"two {idname} buttons"
                self.buttons[idname] = {k.arg: ast.literal_eval(k.value) for k in call.keywords}
            elif "rna" in item:
                struct, _, name = item["rna"].partition(".")
                assert struct == SETTINGS, item["rna"]
                self.properties[name.split("[")[0]] = item["draw_string"]
            elif item.get("draw_string"):
                self.labels.append(item["draw_string"])


def boxes(items):
    for item in items:
        if item.get("type") == 'LAYOUT_BOX':
            yield item
        yield from boxes(item.get("items", ()))


def last_result_box(tree):
    """(operator, [(name, [(label, value)], [notes])]) as the "Last result: <operator>" box
    shows them (a result's name is the label before its grid of figures, its notes the labels
    after it; several results: those in the box inside, shown when show_all_results is on,
    else none), or None when there is no such box."""
    box = result_box(tree)
    if box is None:
        return None
    items = shown_items(box)
    inner = next((i for i in items if i.get("type") == 'LAYOUT_BOX'), None)
    if inner is not None:
        return operator_of(items), result_list(shown_items(inner))
    if items[1].get("type") == 'LAYOUT_GRID_FLOW':  # a summary, the list closed
        return operator_of(items), []
    return operator_of(items), result_list(items[1:])


def result_box(tree):
    return next((box for box in boxes(tree) if shown_items(box) and shown_items(box)[0].get(
        "draw_string", "").startswith("Last result: ")), None)


def shown_items(box):
    return [i for i in box["items"] if i.get("draw_string") or "items" in i]


def operator_of(items):
    return items[0]["draw_string"].removeprefix("Last result: ")


def result_list(items):
    rows = []
    for item, following in zip(items, items[1:] + [{}]):
        if item.get("type") == 'LAYOUT_GRID_FLOW':
            cells = [cell["draw_string"] for cell in item["items"]]
            rows[-1][1].extend(zip(cells[::2], cells[1::2]))
        elif following.get("type") == 'LAYOUT_GRID_FLOW':
            rows.append((item["draw_string"], [], []))
        else:
            rows[-1][2].append(item["draw_string"])
    return rows


def summary_of(tree):
    """[(label, value)] of the summary grid of a last result of several results (None for
    one result), and the texts of everything the box shows (labels and the toggle)."""
    box = result_box(tree)
    items = shown_items(box)
    summary = None
    if items[1].get("type") == 'LAYOUT_GRID_FLOW':
        cells = [cell["draw_string"] for cell in items[1]["items"]]
        summary = list(zip(cells[::2], cells[1::2]))
    return summary, list(texts(box["items"]))


def texts(items):
    for item in items:
        if item.get("draw_string"):
            yield item["draw_string"]
        yield from texts(item.get("items", ()))


def draw(bpy, addon):
    """Drawn content of the panel for the current scene and active object."""
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == 'VIEW_3D')
    region = next(r for r in area.regions if r.type == 'UI')
    with bpy.context.temp_override(window=window, area=area, region=region):
        menu = bpy.context.window_manager.popmenu_begin__internal("", icon='NONE')
        addon.ui.panel.draw_panel(menu.layout, bpy.context)
        return Drawn(menu.layout.introspect())


def close(values):
    """`values` with each float (and vector) to 1e-6 (float32 in Blender, its shortest repr in
    a call)."""
    def near(value):
        if isinstance(value, float):
            return pytest.approx(value, rel=1e-6)
        if not isinstance(value, (str, bool, int)) and hasattr(value, "__len__"):
            return pytest.approx(tuple(value), rel=1e-6, abs=1e-7)
        return value
    return {k: near(v) for k, v in values.items()}


def arguments(settings, *names):
    """The settings' values a button should carry."""
    return close({name: getattr(settings, name) for name in names})


def test_empty_scene_shows_every_setting_and_a_button_for_every_operator(bpy, addon):
    settings = bpy.context.scene.offset_inspector
    drawn = draw(bpy, addon)
    assert set(drawn.properties) == ALWAYS_SHOWN  # no distance end for a constant distance
    assert set(drawn.buttons) == {cls.bl_idname for cls in addon.operators.classes
                                  if cls not in addon.operators.menu_only}  # (File menus)
    assert drawn.buttons["offset_inspector.offset"] == arguments(
        settings, "method", "distance", "tolerance", "distance_source", "distance_end")
    assert drawn.buttons["offset_inspector.paint"] == arguments(
        settings, "diagnostic", "distance")
    for name in ("method", "distance_source", "diagnostic"):  # each menu shows its choice
        choice = settings.bl_rna.properties[name].enum_items[getattr(settings, name)].name
        assert drawn.properties[name] == choice
    for header in ("NURBS", "Offset", "Diagnostics", "Shell Preview"):
        assert header in drawn.labels
    assert settings.tolerance == 0.0 and drawn.properties["tolerance"] == "0.000000"
    note = drawn.labels[drawn.labels.index("Tolerance") + 1]  # what 0 means, under the value
    assert note == addon.bridge.operator_options.AUTO_TOLERANCE_NOTE == (
        "Tolerance 0 = 0.001 of the bounding-box diagonal")
    assert drawn.result is None and not any(t.startswith("Last result") for t in drawn.labels)
    assert "Paint a selected surface to see its legend" in drawn.labels
    assert ["surface", "offset", "cusp"] in drawn.rows  # the shell preview's colour key


def test_a_ramp_shows_its_end_distance_and_every_button_gets_the_settings(bpy, addon):
    settings = bpy.context.scene.offset_inspector
    settings.method, settings.distance, settings.tolerance = 'PAIR', 0.5, 1e-4
    settings.distance_source, settings.distance_end, settings.diagnostic = 'RAMP_V', 2.5, 'GAP'
    drawn = draw(bpy, addon)
    assert set(drawn.properties) == ALWAYS_SHOWN | {"distance_end"}
    assert drawn.buttons["offset_inspector.offset"] == close({
        "method": 'PAIR', "distance": 0.5, "tolerance": 1e-4, "distance_source": 'RAMP_V',
        "distance_end": 2.5})
    assert drawn.buttons["offset_inspector.paint"] == {"diagnostic": 'GAP', "distance": 0.5}


def test_exact_shows_its_grid_and_the_offset_button_gets_it(bpy, addon):
    """Issue 15: the flag's advice "use a finer grid" can be followed in the panel: with
    method EXACT (only) it shows the quadratic spline's grid (0 x 0: the batch's default, said
    under it) and whether to keep the spline, and the Offset button carries both."""
    settings = bpy.context.scene.offset_inspector
    assert tuple(settings.grid) == (0, 0) and not settings.keep_approximation
    settings.method = 'EXACT'
    drawn = draw(bpy, addon)
    assert set(drawn.properties) == ALWAYS_SHOWN | {"grid", "keep_approximation"}
    assert addon.bridge.operator_options.AUTO_GRID_NOTE in drawn.labels
    settings.grid, settings.keep_approximation = (4, 2), True
    drawn = draw(bpy, addon)
    assert drawn.buttons["offset_inspector.offset"] == arguments(
        settings, "method", "distance", "tolerance", "distance_source", "distance_end", "grid",
        "keep_approximation")
    assert drawn.buttons["offset_inspector.offset"]["grid"] == (4, 2)
    settings.method = 'ELBER'  # elber has no grid
    drawn = draw(bpy, addon)
    assert set(drawn.properties) == ALWAYS_SHOWN
    assert "grid" not in drawn.buttons["offset_inspector.offset"]
    assert addon.bridge.operator_options.AUTO_GRID_NOTE not in drawn.labels


@pytest.mark.parametrize("diagnostic, follow, options", [
    ('DRAFT', True, {"pull_direction"}),
    ('ZEBRA', True, {"stripe_count", "stripes_follow_view"}),
    ('ZEBRA', False, {"stripe_count", "stripes_follow_view", "stripe_direction"}),
    ('CUSP', True, set()),
])
def test_a_diagnostic_shows_its_options_and_paint_gets_them(bpy, addon, diagnostic, follow,
                                                             options):
    settings = bpy.context.scene.offset_inspector
    settings.diagnostic, settings.stripes_follow_view = diagnostic, follow
    settings.pull_direction, settings.stripe_direction = (0.0, 0.6, 0.8), (1.0, 0.0, 0.0)
    settings.stripe_count = 7
    drawn = draw(bpy, addon)
    assert set(drawn.properties) == ALWAYS_SHOWN | options
    assert drawn.buttons["offset_inspector.paint"] == arguments(
        settings, "diagnostic", "distance", *sorted(options))


def shown_figures(drawn):
    """{result name: {label: value}} of the drawn last result."""
    return {name: dict(figures) for name, figures, _ in drawn.result[1]}


def test_the_last_result_shows_its_tolerance_certified_bound_gap_and_crease(bpy, addon,
                                                                            tmp_path):
    settings = bpy.context.scene.offset_inspector
    converted(bpy, "surface")
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.2,
                                           tolerance=1e-3) == {'FINISHED'}
    (offset,) = addon.bridge.nurbs_read.load(bpy.context.object)
    drawn = draw(bpy, addon)
    assert drawn.result == addon.ui.panel.result_rows(settings.last_result)
    assert drawn.result[0] == "Offset Surfaces"
    figures = shown_figures(drawn)[offset.name]
    assert figures["Tolerance"] == f"{offset.meta['tolerance']:.4g}" == "0.001"
    assert figures["Certified bound"] == f"{offset.meta['certified_bound']:.4g}"
    assert 0 < offset.meta["certified_bound"] <= 1e-3

    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    offsets = offset_bottle(bpy, tmp_path / "bottle.json", 'PAIR', 0.05, 1e-3)[3]
    settings.show_all_results = True  # (two results: the list in its box, opened)
    drawn = draw(bpy, addon)
    assert drawn.result == addon.ui.panel.result_rows(settings.last_result)
    shown = shown_figures(drawn)
    assert sorted(shown) == ["Body.offset", "Shoulder.offset"]
    for entity in offsets:
        assert shown[entity.name]["Gap"] == f"{entity.meta['max_gap']:.4g}"
        assert shown[entity.name]["Crease (deg)"] == f"{entity.meta['max_crease_deg']:.4g}"


def test_every_operator_s_last_result_is_shown_with_its_figures(bpy, addon):
    """exact_patches, shell_preview and paint keep their figures as offset does, and the panel
    shows them the same way (the exact patches' result showed no figures when it was text)."""
    settings = bpy.context.scene.offset_inspector
    source = converted(bpy, "torus")
    (surface,) = addon.bridge.nurbs_read.load(source)
    assert bpy.ops.offset_inspector.exact_patches(grid=(2, 3)) == {'FINISHED'}
    patches = addon.bridge.nurbs_read.load(bpy.context.object)
    operator, rows = draw(bpy, addon).result
    error = max(p.meta["spline_distance"] for p in patches)
    percent = 100 * error / addon.core.methods.bastl.quadratic_spline.bounding_box_diameter(surface)
    assert (operator, rows) == ("Exact Offset Patches", [(bpy.context.object.name, [
        ("Triangles", "24"), ("Grid", "2x3"), ("Distance from surface (sampled)", f"{error:.4g}"),
        ("Distance from surface (% of size)", f"{percent:.4g}")], [])])

    bpy.context.view_layer.objects.active = source
    source.hide_set(False)
    for obj in bpy.context.selected_objects:
        obj.select_set(False)
    source.select_set(True)
    settings.shell_follows_distance, settings.shell_thickness = False, 0.75  # beyond r = 0.25
    assert bpy.ops.offset_inspector.shell_preview() == {'FINISHED'}
    shell = bpy.context.object
    operator, rows = draw(bpy, addon).result
    assert operator == "Shell Preview" and [name for name, _, _ in rows] == [shell.name]
    figures = dict(rows[0][1])
    assert figures["Thickness"] == "0.75" and figures["Surfaces"] == "1"
    assert figures["Vertices"] == str(len(shell.data.vertices))
    assert figures["Cusp vertices"] == str(shell["oi_cusp_vertices"]) != "0"

    shell.select_set(False)
    source.hide_set(False)  # the shell hid it
    source.select_set(True)
    assert bpy.ops.offset_inspector.paint(diagnostic='CUSP', distance=0.5) == {'FINISHED'}
    inspection = bpy.context.object
    operator, rows = draw(bpy, addon).result
    assert (operator, rows) == ("Paint Diagnostic", [(inspection.name, [
        ("Attribute", "oi_cusp"), ("Min", f"{inspection.data['oi_range_min']:.4g}"),
        ("Max", f"{inspection.data['oi_range_max']:.4g}")], [])])


def test_a_painted_surface_shows_its_legend_with_min_and_max(bpy, addon):
    source = converted(bpy, "torus")
    assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    inspection = bpy.data.objects[f"{source.name} inspection"]
    lo, hi = inspection.data["oi_range_min"], inspection.data["oi_range_max"]
    assert lo < 0 < hi  # the torus is a saddle inside, convex outside
    for active in (source, inspection):  # the source stands for its inspection mesh
        bpy.context.view_layer.objects.active = active
        drawn = draw(bpy, addon)
        assert f"{inspection.data['oi_diagnostic']} on {inspection.name}" in drawn.labels
        assert "Gaussian curvature K" in drawn.labels  # the scale's measure, as in pictures
        assert [f"{lo:.3g}", f"{hi:.3g}"] in drawn.rows
        assert [""] * addon.ui.panel.LEGEND_STOPS in drawn.rows  # the colour boxes
        assert "Paint a selected surface to see its legend" not in drawn.labels
    shown = addon.ui.panel.legend(source)  # the colour boxes: the painted scale's own
    assert (shown["attribute"], shown["lo"], shown["hi"]) == (
        inspection.data["oi_diagnostic"], lo, hi)
    scale = addon.core.inspection.scales.Scale.from_json(inspection.data["oi_scale"])
    expected = scale.colours(np.linspace(lo, hi, addon.ui.panel.LEGEND_STOPS))[:, :3]
    assert np.allclose(shown["colors"], addon.ui.panel.linear_to_srgb(expected), rtol=0,
                       atol=1e-12)
    assert shown["texts"] == scale.legend_texts() and shown["over"] is None
    assert shown["colors"][0, 2] > shown["colors"][0, 0]    # diverging: blue below,
    assert shown["colors"][-1, 0] > shown["colors"][-1, 2]  # red above


def test_a_shell_preview_shows_its_size_and_whether_it_folds(bpy, addon):
    converted(bpy, "sphere")  # radius 1
    settings = bpy.context.scene.offset_inspector
    settings.shell_follows_distance = False
    assert bpy.ops.offset_inspector.shell_preview() == {'FINISHED'}
    shell = bpy.context.object
    cusps = []
    for thickness in (1.3, -1.3):  # beyond the radius: one side folds everywhere, one never
        settings.shell_thickness = thickness
        drawn = draw(bpy, addon)
        size = f"{shell.name}: {len(shell.data.vertices)} vertices at {thickness:.4g}"
        assert drawn.labels[drawn.labels.index(size) - 1] == "cusp"  # after the colour key
        cusps.append(shell["oi_cusp_vertices"])
        assert drawn.labels[drawn.labels.index(size) + 1] == (
            f"{cusps[-1]} vertices fold (d * kappa >= 1)" if cusps[-1]
            else "no cusps: the offset does not fold")
    assert sorted(cusps) == [0, len(shell.data.vertices) // 2]  # every offset vertex folds


def test_panel_is_registered_with_its_settings(bpy, addon):
    assert bpy.types.OFFSET_INSPECTOR_PT_main.bl_category == "Offset"
    settings = bpy.context.scene.offset_inspector

    def identifiers(rna, name):
        return [item.identifier for item in rna.properties[name].enum_items]
    assert identifiers(settings.bl_rna, "distance_source") == [
        "CONSTANT", "RAMP_U", "RAMP_V", "RADIUS"]
    for name, operator in (("distance_source", bpy.ops.offset_inspector.offset),
                           ("method", bpy.ops.offset_inspector.offset),
                           ("diagnostic", bpy.ops.offset_inspector.paint)):
        assert identifiers(settings.bl_rna, name) == identifiers(operator.get_rna_type(), name)


def test_panel_passes_to_the_operators_only_what_they_take(bpy, addon):
    settings = bpy.context.scene.offset_inspector
    names = ("method", "distance", "tolerance", "distance_source", "distance_end", "nonsense")
    taken = addon.ui.panel.operator_arguments("offset_inspector.offset", settings, names)
    assert taken == {name: getattr(settings, name) for name in names[:-1]}
    assert addon.ui.panel.operator_arguments("offset_inspector.paint", settings, names) == {
        "distance": settings.distance}


def test_panel_rows_of_the_last_result(addon):
    kept = {"operator": "Offset Surfaces", "results": [
        {"name": "Body.offset", "figures": {"certified_bound": 1.234567e-4, "max_gap": 0.0,
                                            "degree": [3, 3]}},
        {"name": "Shoulder.offset", "figures": {"max_crease_deg": 0.5, "flags": [
            "tolerance not reached", "folds"]}}]}
    assert addon.ui.panel.result_rows(json.dumps(kept)) == ("Offset Surfaces", [
        ("Body.offset", [("Certified bound", "0.0001235"), ("Gap", "0"), ("Degree", "3, 3")],
         []),
        ("Shoulder.offset", [("Crease (deg)", "0.5")], ["tolerance not reached", "folds"])])
    for unreadable in ("", "Body.offset certified_bound=0.0001", "[1, 2]", '{"operator": 1}'):
        assert addon.ui.panel.result_rows(unreadable) == ("", [])
        assert addon.ui.panel.summary_rows(unreadable) == ("", [])
    # the summary: the count, each worst figure with where it is, what all share, the notes
    kept["results"][1]["figures"].update(max_gap=0.25, degree=[3, 3], certified_bound=1e-5)
    assert addon.ui.panel.summary_rows(json.dumps(kept)) == ("Offset Surfaces", [
        ("Results", "2"), ("Certified bound", "0.0001235 (Body.offset)"),
        ("Gap", "0.25 (Shoulder.offset)"), ("Crease (deg)", "0.5 (Shoulder.offset)"),
        ("Degree", "3, 3"), ("Results with notes", "1")])


def test_panel_legend_reads_the_painted_range(bpy, addon):
    panel = addon.ui.panel
    source = converted(bpy, "surface")
    assert panel.legend(source) is None
    mesh = bpy.data.meshes.new("painted")
    inspection = bpy.data.objects.new(f"{source.name} inspection", mesh)
    bpy.context.scene.collection.objects.link(inspection)
    mesh["oi_range_min"], mesh["oi_range_max"], mesh["oi_diagnostic"] = 0.0, 2.5, "oi_gap"
    assert panel.legend(source) is None  # painted before scales were kept: paint again
    scales = addon.core.inspection.scales
    scale = scales.scale_of("oi_gap", np.array([0.0, 1.0, 3.0]), tolerance=2.5)
    addon.bridge.inspection.keep_scale(mesh, scale)
    shown = panel.legend(source)
    assert (shown["object"], shown["attribute"], shown["lo"], shown["hi"]) == (
        inspection.name, "oi_gap", 0.0, 2.5)
    colors = shown["colors"]  # sequential: lightness rises from the first box to the last
    assert colors.shape == (panel.LEGEND_STOPS, 3)
    lightness = colors @ np.array([0.2126, 0.7152, 0.0722])
    assert np.all(np.diff(lightness) > 0)
    assert np.allclose(shown["over"], panel.linear_to_srgb(scales.OVER_COLOR[:3]))
    assert "beyond the tolerance (1)" in shown["texts"]["over"]
    bpy.context.view_layer.objects.active = source
    assert [shown["texts"]["over"]] in draw(bpy, addon).rows  # its swatch and count, drawn
    assert panel.legend(inspection)["object"] == inspection.name


def test_a_stale_inspection_is_marked_above_its_one_click_refresh(bpy, addon):
    """An inspection mesh whose source moved since it was painted shows "stale" in the panel,
    with Refresh Inspections; the click repaints it and the mark goes."""
    source = converted(bpy, "surface")
    assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    stale = [t for t in draw(bpy, addon).labels if "stale" in t]
    assert stale == [] and "offset_inspector.refresh_inspections" in draw(bpy, addon).buttons
    source.rotation_euler.x += 0.5
    bpy.context.view_layer.update()
    stale = [t for t in draw(bpy, addon).labels if "stale" in t]
    assert stale == [f"{source.name} inspection: stale, {source.name} changed since painted"]
    assert bpy.ops.offset_inspector.refresh_inspections() == {'FINISHED'}
    assert [t for t in draw(bpy, addon).labels if "stale" in t] == []


def test_the_teapot_s_last_result_is_its_worst_figures_with_every_patch_in_a_box(bpy, addon,
                                                                                tmp_path, capfd):
    """32 patches painted: the box shows their count, the worst figures and where they are
    and what they share, in a few lines; the 32 results with their figures only in the box
    show_all_results opens. The report is the same few figures in one short line."""
    from offset_inspector.core.formats import bpt, exchange
    settings = bpy.context.scene.offset_inspector
    path = tmp_path / "teapot.json"
    exchange.write(str(path), bpt.read(str(ROOT / "tests" / "data" / "teapot.bpt")))
    assert bpy.ops.offset_inspector.import_json(filepath=str(path)) == {'FINISHED'}
    assert len(bpy.context.selected_objects) == 32
    capfd.readouterr()
    assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    report = [line for line in capfd.readouterr().out.splitlines() if "Paint Diagnostic" in line]
    assert len(report) == 1 and len(report[0]) < 300, report
    kept = json.loads(settings.last_result)["results"]
    assert len(kept) == 32
    highest = max(kept, key=lambda r: r["figures"]["max"])
    lowest = min(kept, key=lambda r: r["figures"]["min"])
    drawn = draw(bpy, addon)
    summary, shown = summary_of(drawn.tree)
    assert summary == [("Results", "32"),
                       ("Max", f"{highest['figures']['max']:.4g} ({highest['name']})"),
                       ("Min", f"{lowest['figures']['min']:.4g} ({lowest['name']})"),
                       ("Attribute", "oi_gauss")]
    assert drawn.result == ("Paint Diagnostic", [])  # the list closed
    assert len(shown) <= 12 and "All 32 results" in shown, shown
    assert "show_all_results" in drawn.properties
    settings.show_all_results = True
    drawn = draw(bpy, addon)
    assert drawn.result == addon.ui.panel.result_rows(settings.last_result)
    assert len(drawn.result[1]) == 32
    assert summary_of(drawn.tree)[0] == summary  # the summary stays on top


@hypothesis_settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6), st.booleans()),
                min_size=2, max_size=40))
def test_the_summary_is_the_worst_of_every_result_for_any_figures(addon, results):
    """For any results: their count, the largest max_gap and the smallest min each with the
    first result that has it, a tolerance all share, and the results with notes counted."""
    kept = {"operator": "Paint Diagnostic", "results": [
        {"name": f"r{i}", "figures": {"max_gap": gap, "min": low, "tolerance": 0.5,
                                      "flags": ["folds"] if noted else []}}
        for i, (gap, low, noted) in enumerate(results)]}
    worst_gap = max(range(len(results)), key=lambda i: results[i][0])
    lowest = min(range(len(results)), key=lambda i: results[i][1])
    expected = [("Results", str(len(results))),
                ("Gap", f"{results[worst_gap][0]:.4g} (r{worst_gap})"),
                ("Min", f"{results[lowest][1]:.4g} (r{lowest})"), ("Tolerance", "0.5")]
    noted = sum(noted for _, _, noted in results)
    expected += [("Results with notes", str(noted))] if noted else []
    assert addon.bridge.last_result.summary_rows(json.dumps(kept)) == (
        "Paint Diagnostic", expected)
