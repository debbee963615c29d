"""Paint a diagnostic of the selected surfaces onto their inspection meshes as oi_* attributes.

The selected objects' exact entities (stored by Convert / Offset / Import, or their NURBS
splines) go through core.inspection.diagnostics; each gets the mesh "<object> inspection" with the
attributes, its colour and range (bridge.inspection), and the 3D views switch to attribute
colour. The source objects are hidden behind their inspection meshes, never changed. Each
mesh's range of the shown attribute is reported and kept as the panel's last result.
"""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty, IntProperty

from ..bridge import entity_objects, inspection, render
from ..core.errors import InputError
from .common import ObjectModeOnly, Progress, keep_result

# (identifier, label, description): the diagnostics of docs/DESIGN.md's attribute table.
DIAGNOSTIC_ITEMS = (
    ('CURVATURE', "Curvature",
     "Gaussian, mean and principal curvatures (oi_gauss, oi_mean, oi_kmin, oi_kmax)"),
    ('CUSP', "Cusp", "d * kappa on the offset side, >= 1 where the offset folds (oi_cusp)"),
    ('OFFSET_ERROR', "Offset Error",
     "Distance of the approximated offset from the exact one (oi_offset_error)"),
    ('CREASE', "Crease",
     "Angle between the normals of two surfaces along a common boundary (oi_crease_deg)"),
    ('GAP', "Gap", "Distance between two surfaces along a common boundary (oi_gap)"),
    ('ZEBRA', "Zebra", "Zebra stripes of reflected parallel lines, for continuity"),
    ('DRAFT', "Draft", "Angle of the normal against the pull direction"),
)


def pull_direction_property():
    """The draft diagnostic's pull direction, shared by the operator and the panel settings
    (as the zebra options below)."""
    return FloatVectorProperty(name="Pull Direction", size=3, default=(0.0, 0.0, 1.0),
                               subtype='DIRECTION',
                               description="Draft: the direction the part is pulled")


def stripe_count_property():
    return IntProperty(name="Stripes", default=12, min=1, max=200,
                       description="Zebra: light stripes around the stripe direction")


def stripes_follow_view_property():
    return BoolProperty(
        name="Stripes Follow View", default=True,
        description="Zebra: light lines in the view's picture plane, inclined from its vertical, "
                    "so the stripes cross ring-shaped joins and kink where they are only G1 "
                    "(off: lines along Stripe Direction)")


def stripe_direction_property():
    return FloatVectorProperty(name="Stripe Direction", size=3, default=(0.0, 0.0, 1.0),
                               subtype='DIRECTION',
                               description="Zebra: direction of the parallel lines when they "
                                           "do not follow the view")


def option_names(diagnostic, stripes_follow_view=True):
    """The options a diagnostic takes beyond its distance (what the panel shows for it)."""
    if diagnostic == 'DRAFT':
        return ("pull_direction",)
    if diagnostic == 'ZEBRA':
        return ("stripe_count", "stripes_follow_view") + (
            () if stripes_follow_view else ("stripe_direction",))
    return ()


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
