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

import numpy as np
import pytest

from ..support import converted, offset_bottle

SETTINGS = "OFFSET_INSPECTOR_PG_settings"
ALWAYS_SHOWN = {"method", "distance", "tolerance", "distance_source", "diagnostic",
                "shell_thickness", "shell_follows_distance"}


class Drawn:
    """The panel as drawn: `labels` (texts in order), `properties` {name: shown text} of the
    scene settings, `buttons` {operator idname: {property: value}}, `rows` (texts per row)."""

    def __init__(self, tree):
        self.labels, self.properties, self.buttons, self.rows = [], {}, {}, []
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
    assert set(drawn.buttons) == {cls.bl_idname for cls in addon.operators.classes}
    assert drawn.buttons["offset_inspector.offset"] == arguments(
        settings, "method", "distance", "tolerance", "distance_source", "distance_end")
    assert drawn.buttons["offset_inspector.paint"] == arguments(
        settings, "diagnostic", "distance")
    for name in ("method", "distance_source", "diagnostic"):  # each menu shows its choice
        choice = settings.bl_rna.properties[name].enum_items[getattr(settings, name)].name
        assert drawn.properties[name] == choice
    for header in ("NURBS", "Offset", "Diagnostics", "Shell Preview"):
        assert header in drawn.labels
    assert "Last result" not in drawn.labels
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


def figures_drawn(drawn, name):
    """The (label, value) pairs drawn after the result `name`, up to the next section."""
    start = drawn.labels.index(name) + 1
    end = drawn.labels.index("Diagnostics", start)
    pairs = drawn.labels[start:end]
    return list(zip(pairs[::2], pairs[1::2]))


def test_the_last_result_shows_its_certified_bound_gap_and_crease(bpy, addon, tmp_path):
    settings = bpy.context.scene.offset_inspector
    converted(bpy, "surface")
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.2) == {'FINISHED'}
    drawn = draw(bpy, addon)
    [(name, figures)] = addon.ui.panel.result_rows(settings.last_result)
    assert "Last result" in drawn.labels and figures_drawn(drawn, name) == figures
    assert float(dict(figures)["Certified bound"]) > 0

    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    offset_bottle(bpy, tmp_path / "bottle.json", 'PAIR', 0.05, 1e-3)
    drawn = draw(bpy, addon)
    rows = addon.ui.panel.result_rows(settings.last_result)
    assert sorted(name for name, _ in rows) == ["Body.offset", "Shoulder.offset"]
    for name, figures in rows:
        assert figures_drawn(drawn, name)[:len(figures)] == figures
    shown = {label for _, figures in rows for label, _ in figures}
    assert {"Gap", "Crease (deg)"} <= shown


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
        assert [f"min {lo:.4g}", f"max {hi:.4g}"] in drawn.rows
        assert [""] * addon.ui.panel.LEGEND_STOPS in drawn.rows  # the colour boxes
        assert "Paint a selected surface to see its legend" not in drawn.labels
    shown = addon.ui.panel.legend(source)  # the colour boxes: the diagnostic's own map
    assert (shown["attribute"], shown["lo"], shown["hi"]) == (
        inspection.data["oi_diagnostic"], lo, hi)
    values = np.linspace(lo, hi, addon.ui.panel.LEGEND_STOPS)
    expected = addon.core.diagnostics.colour(shown["attribute"], values)[0][:, :3]
    assert np.allclose(shown["colors"], addon.ui.panel.linear_to_srgb(expected), rtol=0,
                       atol=1e-12)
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
    rows = addon.ui.panel.result_rows(
        "Body.offset certified_bound=0.0001 max_gap=0.0; Shoulder.offset max_crease_deg=0.5 "
        "flags=tolerance not reached")
    assert rows == [("Body.offset", [("Certified bound", "0.0001"), ("Gap", "0.0")]),
                    ("Shoulder.offset", [("Crease (deg)", "0.5"),
                                         ("Flags", "tolerance not reached")])]
    assert addon.ui.panel.result_rows("") == []


def test_panel_legend_reads_the_painted_range(bpy, addon):
    panel = addon.ui.panel
    source = converted(bpy, "surface")
    assert panel.legend(source) is None
    mesh = bpy.data.meshes.new("painted")
    inspection = bpy.data.objects.new(f"{source.name} inspection", mesh)
    bpy.context.scene.collection.objects.link(inspection)
    mesh["oi_range_min"], mesh["oi_range_max"], mesh["oi_diagnostic"] = 0.0, 2.5, "oi_gap"
    shown = panel.legend(source)
    assert (shown["object"], shown["attribute"], shown["lo"], shown["hi"]) == (
        inspection.name, "oi_gap", 0.0, 2.5)
    colors = shown["colors"]  # sequential: lightness rises from the first box to the last
    assert colors.shape == (panel.LEGEND_STOPS, 3)
    lightness = colors @ np.array([0.2126, 0.7152, 0.0722])
    assert np.all(np.diff(lightness) > 0)
    assert panel.legend(inspection)["object"] == inspection.name
