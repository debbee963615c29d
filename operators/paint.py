"""Paint a diagnostic of the selected surfaces onto their inspection meshes as oi_* attributes.

The selected objects' exact entities (stored by Convert / Offset / Import, or their NURBS
splines) go through core.inspection.diagnostics; each gets the mesh "<object> inspection" with the
attributes, its colour and range (bridge.inspection), and the 3D views switch to attribute
colour. The source objects are hidden behind their inspection meshes, never changed. Each
mesh's range of the shown attribute is reported and kept as the panel's last result.
"""
import bpy
from bpy.props import EnumProperty, FloatProperty

from ..bridge import entity_objects, inspection, render
from ..bridge.last_result import keep_result
from ..bridge.operator_options import (DIAGNOSTIC_ITEMS, pull_direction_property,
                                       stripe_count_property, stripe_direction_property,
                                       stripes_follow_view_property)
from ..core.errors import InputError
from ..core.offset import check_distance_scale
from .common import ObjectModeOnly, Progress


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

    def diagnostic_options(self, context):
        view, up = inspection.view_frame(context, [-c for c in render.VIEW_DIRECTION])
        return dict(distance=self.distance, pull=tuple(self.pull_direction),
                    axis=None if self.stripes_follow_view else tuple(self.stripe_direction),
                    stripes=int(self.stripe_count),
                    view=view, up=up, bases=inspection.known_bases())

    def execute(self, context):
        try:
            if not context.selected_objects:
                raise InputError("select the surfaces to inspect first")
            groups = inspection.sources(context.selected_objects)
            check_distance_scale([e for _, entities in groups for e in entities],
                                 self.distance)  # the batch's rule, before any work
            with Progress(context) as progress:
                planned = inspection.plan(groups, self.diagnostic, progress.update,
                                          **self.diagnostic_options(context))
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        objects = inspection.apply(planned, self.diagnostic)
        for source, _, _ in planned:
            if source.name in context.view_layer.objects:
                source.hide_set(True)
        entity_objects.select_only(context, objects)
        inspection.show_attribute_colours(context)
        shown = inspection.shown_attribute(self.diagnostic)
        keep_result(self, context, [(o.name, {"attribute": shown, "min": o.data['oi_range_min'],
                                              "max": o.data['oi_range_max']}) for o in objects])
        return {'FINISHED'}
