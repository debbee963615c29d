"""The 3D View sidebar panel, tab "Offset": every operator with the scene's settings, the
figures of the last result (whichever operator made it), the colour legend of the painted
diagnostic, the shell preview.

What the panel shows is computed by plain functions (`result_rows`, `summary_rows` of
bridge.last_result, `legend`, `shell_figures`, `stale_marks`, `operator_arguments`) that read
the scene; `draw_panel(layout, context)` lays them out in a real UILayout (`draw` hands it
the panel's). Colour boxes are small preview icons filled with the colour map's stops
(bpy.utils.previews, freed on unregister).
"""
import bpy
import numpy as np

from ..bridge import inspection, operator_options, shell_objects
from ..bridge.last_result import result_rows, summary_rows
from ..bridge.inspection import SCALE
from ..core.inspection import scales

LEGEND_STOPS = 9          # colour boxes of a legend
ICON_SIZE = 16
RANGE_MIN, RANGE_MAX, ACTIVE = "oi_range_min", "oi_range_max", "oi_diagnostic"  # on a mesh
INSPECTION_SUFFIX = " inspection"

_previews = None  # bpy.utils.previews collection of the colour boxes


def operator_arguments(idname, settings, names):
    """{name: settings.<name>} for those of `names` the operator `idname` has as properties
    (a setting the operator does not take is left out)."""
    category, name = idname.split(".")
    properties = getattr(getattr(bpy.ops, category), name).get_rna_type().properties
    return {key: getattr(settings, key) for key in names if key in properties}


def painted_mesh(obj):
    """The mesh object showing a diagnostic for `obj`: itself, or "<name> inspection"."""
    if obj is None:
        return None
    for candidate in (obj, bpy.data.objects.get(f"{obj.name}{INSPECTION_SUFFIX}")):
        if candidate is not None and candidate.type == 'MESH' and RANGE_MIN in candidate.data:
            return candidate
    return None


def legend(obj):
    """{object, attribute, lo, hi, texts (core.inspection.scales.Scale.legend_texts: what the
    pictures' legends say), colors (LEGEND_STOPS, 3) sRGB along the bar, over (sRGB of the
    values beyond the tolerance, or None), loop (sRGB of the loop vertices of an offset's cusp
    map, or None)} of the scale painted for `obj`; None when nothing
    is painted for it, or it was painted before its scale was kept (paint again)."""
    painted = painted_mesh(obj)
    text = None if painted is None else painted.data.get(SCALE)
    if not isinstance(text, str):
        return None
    try:
        scale = scales.Scale.from_json(text)
    except (ValueError, TypeError):
        return None
    over = None if scale.over_color is None else linear_to_srgb(scale.over_color[:3])
    loop = None if scale.looped is None else linear_to_srgb(scales.LOOP_COLOR[:3])
    return {"object": painted.name, "attribute": scale.attribute, "lo": scale.lo,
            "hi": scale.hi, "texts": scale.legend_texts(),
            "colors": linear_to_srgb(scale.colours(scale.bar(LEGEND_STOPS))[:, :3]),
            "over": over, "loop": loop}


def shell_figures(obj):
    """(thickness, cusp vertex count, vertex count) of a shell preview object, or None."""
    if obj is None or obj.type != 'MESH' or not shell_objects.is_shell(obj):
        return None
    return (float(obj.get(shell_objects.THICKNESS_KEY, 0.0)),
            int(obj.get(shell_objects.CUSP_COUNT_KEY, 0)), len(obj.data.vertices))


def linear_to_srgb(c):
    """IEC 61966-2-1 sRGB encoding of linear values (icons are shown as display colours)."""
    c = np.clip(np.asarray(c, dtype=float), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def color_icons(colors, prefix):
    """Icon ids of small boxes filled with the sRGB colours (reused, refilled per draw)."""
    global _previews
    import bpy.utils.previews
    if _previews is None:
        _previews = bpy.utils.previews.new()
    ids = []
    for index, rgb in enumerate(colors):
        key = f"{prefix}{index}"
        preview = _previews.get(key) or _previews.new(key)
        preview.image_size = (ICON_SIZE, ICON_SIZE)
        preview.image_pixels_float = np.tile(np.append(rgb, 1.0), ICON_SIZE * ICON_SIZE)
        ids.append(preview.icon_id)
    return ids


def color_row(layout, colors, prefix, labels=None):
    row = layout.row(align=True)
    for index, icon in enumerate(color_icons(colors, prefix)):
        row.label(text=labels[index] if labels else "", icon_value=icon)
    return row


def draw_panel(layout, context):
    """The panel's content, laid out in `layout` (a real UILayout: the panel's own, or in the
    tests a popup menu's, which background mode can fill but never show)."""
    settings = context.scene.offset_inspector
    draw_exchange(layout.box())
    draw_offset(layout.box(), settings)
    draw_last_result(layout, settings)
    draw_diagnostics(layout.box(), settings, context.active_object, context.scene)
    draw_shell(layout.box(), settings, context.active_object)


def set_arguments(op, idname, settings, names):
    """Hand the operator button `op` the settings it takes (operator_arguments)."""
    for key, value in operator_arguments(idname, settings, names).items():
        setattr(op, key, value)


def draw_exchange(box):
    box.label(text="NURBS", icon='SURFACE_DATA')
    box.operator("offset_inspector.convert", icon='MOD_REMESH')
    row = box.row(align=True)
    row.operator("offset_inspector.import_json", text="Import JSON", icon='IMPORT')
    row.operator("offset_inspector.export_json", text="Export JSON", icon='EXPORT')


def draw_offset(box, settings):
    box.label(text="Offset", icon='MOD_THICKNESS')
    col = box.column()
    col.use_property_split = True
    for name in ("method", "distance", "tolerance", "distance_source"):
        col.prop(settings, name)
        if name == "tolerance":
            col.label(text=operator_options.AUTO_TOLERANCE_NOTE)
    if settings.distance_source.startswith('RAMP'):
        col.prop(settings, "distance_end")
    options = operator_options.method_option_names(settings.method)
    for name in options:
        col.prop(settings, name)
        if name == "grid":
            col.label(text=operator_options.AUTO_GRID_NOTE)
    op = box.operator("offset_inspector.offset", icon='MOD_THICKNESS')
    set_arguments(op, "offset_inspector.offset", settings,
                  ("method", "distance", "tolerance", "distance_source", "distance_end")
                  + options)
    box.operator("offset_inspector.exact_patches", icon='MESH_ICOSPHERE')


def draw_last_result(layout, settings):
    """The figures of the last operator that made a result; nothing before the first. One
    result: its figures under its name, its notes (flags) below them. Several: the summary
    first (summary_rows: their count, the worst figures and where, the figures they share),
    then every result as one is shown, in a box `show_all_results` opens and closes."""
    operator, rows = result_rows(settings.last_result)
    if not rows:
        return
    box = layout.box()
    box.label(text=f"Last result: {operator}", icon='INFO')
    if len(rows) == 1:
        draw_result_rows(box, rows)
        return
    grid = box.grid_flow(columns=2, align=True)
    for label, value in summary_rows(settings.last_result)[1]:
        grid.label(text=label)
        grid.label(text=value)
    shown = settings.show_all_results
    box.prop(settings, "show_all_results", text=f"All {len(rows)} results", emboss=False,
             icon='DISCLOSURE_TRI_DOWN' if shown else 'DISCLOSURE_TRI_RIGHT')
    if shown:
        draw_result_rows(box.box(), rows)


def draw_result_rows(box, rows):
    """Each result's figures under its name, its notes below them."""
    for name, figures, notes in rows:
        box.label(text=name, icon='OBJECT_DATA')
        grid = box.grid_flow(columns=2, align=True)
        for label, value in figures:
            grid.label(text=label)
            grid.label(text=value)
        for note in notes:
            box.label(text=note, icon='ERROR')


def stale_marks(scene):
    """The "stale" line of each inspection mesh of the scene whose source changed since it was
    painted (bridge.inspection.stale_inspections), then of each shell preview whose sources
    did since it was built (bridge.shell_objects.stale_shells), by name."""
    marks = [f"{obj.name}: stale, {obj.get(inspection.SOURCE_PROPERTY)} changed since painted"
             for obj in inspection.stale_inspections(scene)]
    for obj in shell_objects.stale_shells(scene):
        changed = shell_objects.changed_sources(obj, scene)
        more = f" +{len(changed) - 1}" if len(changed) > 1 else ""
        marks.append(f"{obj.name}: stale, {changed[0]}{more} changed since built")
    return marks


def draw_diagnostics(box, settings, active, scene):
    box.label(text="Diagnostics", icon='COLOR')
    box.prop(settings, "diagnostic", text="")
    options = operator_options.option_names(settings.diagnostic, settings.stripes_follow_view)
    if options:
        col = box.column()
        col.use_property_split = True
        for name in options:
            col.prop(settings, name)
    op = box.operator("offset_inspector.paint", icon='BRUSH_DATA')
    set_arguments(op, "offset_inspector.paint", settings, ("diagnostic", "distance") + options)
    marks = stale_marks(scene)
    row = box.row()
    row.enabled = bool(marks)  # (the one click that repaints them; nothing to do without)
    row.operator("offset_inspector.refresh_inspections", icon='FILE_REFRESH')
    for mark in marks:
        box.label(text=mark, icon='ERROR')
    shown = legend(active)
    if shown is None:
        box.label(text="Paint a selected surface to see its legend")
        return
    texts = shown["texts"]
    box.label(text=f"{shown['attribute']} on {shown['object']}")
    box.label(text=texts["title"])
    color_row(box, shown["colors"], "legend")
    row = box.row()
    row.label(text=texts["low"])
    row.label(text=texts["high"])
    if shown["over"] is not None:
        color_row(box, [shown["over"]], "over", [texts["over"]])
    elif texts["clamped"]:
        box.label(text=texts["clamped"], icon='INFO')
    if shown["loop"] is not None:
        color_row(box, [shown["loop"]], "loop", [texts["loop"]])


def draw_shell(box, settings, active):
    box.label(text="Shell Preview", icon='MOD_SOLIDIFY')
    col = box.column()
    col.use_property_split = True
    col.prop(settings, "shell_thickness")
    col.prop(settings, "shell_follows_distance")
    box.operator("offset_inspector.shell_preview", icon='MOD_SOLIDIFY')
    colors = linear_to_srgb(np.array([shell_objects.SURFACE_COLOR[:3],
                                      shell_objects.OFFSET_COLOR[:3],
                                      shell_objects.CUSP_COLOR[:3]]))
    color_row(box, colors, "shell", ["surface", "offset", "cusp"])
    figures = shell_figures(active)
    if figures is not None:
        thickness, cusps, vertices = figures
        box.label(text=f"{active.name}: {vertices} vertices at {thickness:.4g}")
        box.label(text=(f"{cusps} vertices fold (d * kappa >= 1)" if cusps
                        else "no cusps: the offset does not fold"),
                  icon='ERROR' if cusps else 'CHECKMARK')


class OFFSET_INSPECTOR_PT_main(bpy.types.Panel):
    bl_idname = "OFFSET_INSPECTOR_PT_main"
    bl_label = "Offset Inspector"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Offset"

    @classmethod
    def unregister(cls):
        global _previews
        if _previews is not None:
            import bpy.utils.previews
            bpy.utils.previews.remove(_previews)
            _previews = None

    def draw(self, context):
        draw_panel(self.layout, context)
