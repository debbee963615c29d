"""Paint a diagnostic of the selected surfaces onto their inspection meshes as oi_* attributes.

The selected objects' exact entities (stored by Convert / Offset / Import, or their NURBS
splines) go through core.inspection.diagnostics; each gets the mesh "<object> inspection" with the
attributes, its colour and range (bridge.inspection), and the 3D views switch to attribute
colour. The source objects are hidden behind their inspection meshes, never changed (but for
the data of one edited or moved since Convert, stored again: operators.common.reconvert_changed).
Each mesh's range of the shown attribute is reported and kept as the panel's last result.
plan_paint / apply_paint are the work, shared with Refresh Inspections.
"""
import bpy
from bpy.props import EnumProperty, FloatProperty

from ..bridge import entity_objects, inspection, render
from ..bridge.last_result import keep_result
from ..bridge.operator_options import (DIAGNOSTIC_ITEMS, pull_direction_property,
                                       stripe_count_property, stripe_direction_property,
                                       stripes_follow_view_property)
from ..core.errors import InputError
from ..core.inspection import diagnostics
from ..core.offset import check_distance_scale
from .common import ObjectModeOnly, Progress, reconvert_changed


class OFFSET_INSPECTOR_OT_paint(ObjectModeOnly, bpy.types.Operator):
    """Paint a diagnostic of the selected surfaces onto their meshes"""
    bl_idname = "offset_inspector.paint"
    bl_label = "Paint Diagnostic"
    bl_options = {'REGISTER', 'UNDO'}

    diagnostic: EnumProperty(name="Diagnostic", items=DIAGNOSTIC_ITEMS, default='CURVATURE')
    distance: FloatProperty(name="Distance", default=1.0, unit='LENGTH',
                            description="Offset distance the diagnostic refers to (world units)")
    pull_direction: pull_direction_property()
    stripe_count: stripe_count_property()
    stripes_follow_view: stripes_follow_view_property()
    stripe_direction: stripe_direction_property()

    def execute(self, context):
        try:
            if not context.selected_objects:
                raise InputError("select the surfaces to inspect first")
            groups = inspection.sources(context.selected_objects)
            planned = plan_paint(context, [(self.diagnostic, groups)], self)
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        apply_paint(self, context, planned)
        return {'FINISHED'}


def diagnostic_options(context, settings):
    """The options of core.inspection.diagnostics.inspect from `settings` (the operator's, or
    the panel's: the same names) and the first 3D view."""
    view, up = inspection.view_frame(context, [-c for c in render.VIEW_DIRECTION])
    return dict(distance=settings.distance, pull=tuple(settings.pull_direction),
                axis=None if settings.stripes_follow_view else tuple(settings.stripe_direction),
                stripes=int(settings.stripe_count),
                view=view, up=up, bases=inspection.known_bases())


def plan_paint(context, jobs, settings):
    """[(diagnostic, zebra light or None, planned)] of jobs [(diagnostic, groups [(source,
    entities)])], every one
    computed (inspection.plan) before anything is written; InputError for a distance the batch
    refuses (core.offset's rule), before any work."""
    check_distance_scale([e for _, groups in jobs for _, entities in groups for e in entities],
                         settings.distance)
    options = diagnostic_options(context, settings)
    planned = []
    with Progress(context) as progress:
        for index, (diagnostic, groups) in enumerate(jobs):
            def part(fraction, message=None, index=index):
                progress.update((index + fraction) / len(jobs), message)
            zebra = None   # a zebra map's light: its per-pixel material and its finer mesh
            if diagnostic == 'ZEBRA':
                zebra = diagnostics.zebra_light(options["view"], options["axis"],
                                                options["stripes"], options["up"])
            planned.append((diagnostic, zebra,
                            inspection.plan(groups, diagnostic, part, zebra, **options)))
    return planned


def apply_paint(operator, context, planned):
    """Write the planned inspections [(diagnostic, zebra, planned)], hide their sources, select the
    meshes, re-convert the sources changed since Convert (one line) and keep the ranges as
    the last result; returns the meshes."""
    objects, records = [], []
    for diagnostic, zebra, plans in planned:
        painted = inspection.apply(plans, diagnostic, zebra)
        shown = inspection.shown_attribute(diagnostic)
        records += [(o.name, {"attribute": shown, "min": o.data['oi_range_min'],
                              "max": o.data['oi_range_max']}) for o in painted]
        objects += painted
    sources = [source for _, _, plans in planned for source, _, _ in plans]
    for source in sources:
        if source.name in context.view_layer.objects:
            source.hide_set(True)
    reconvert_changed(operator, sources)
    entity_objects.select_only(context, objects)
    inspection.show_attribute_colours(context)
    keep_result(operator, context, records)
    return objects
