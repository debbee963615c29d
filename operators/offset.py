"""Offset the selected converted surfaces with one of the methods of core/offset.py.

The exact data stored on the selected objects (Convert / Import) is offset; each result becomes
a new mesh object with its exact data, named after its source, next to it; the sources are
never changed. The figures the method measured (certified bound, gap, crease) are reported and
shown in the panel.
"""
import bpy
from bpy.props import EnumProperty, FloatProperty

from ..bridge import entity_objects, nurbs_read
from ..core import offset
from ..core.errors import InputError
from .common import ObjectModeOnly, Progress

# (identifier, label, description): shared with the panel's settings (ui/properties.py).
METHOD_ITEMS = (
    ('ELBER', "Elber-Cohen", "Spline approximation with a certified global error bound"),
    ('PAIR', "G1 Pair", "Two G1-joined surfaces offset with no gap and no crease (Satoh et al.)"),
    ('EXACT', "Exact Rational", "Exact rational offset of quadratic triangular patches (Bastl et al.)"),
    ('FAROUKI', "Farouki", "Baseline: Farouki's offset approximation"),
    ('HOSCHEK', "Hoschek", "Baseline: Hoschek's least-squares offset approximation"),
    ('INDEPENDENT', "Independent", "Baseline: each surface offset on its own, gaps and creases allowed"),
)


def selected_sources(context):
    """[(object, entities)] of the selected objects that carry exact data, by name."""
    sources = []
    for obj in sorted(context.selected_objects, key=lambda o: o.name):
        entities = nurbs_read.load(obj)
        if entities:
            sources.append((obj, entities))
    return sources


class OFFSET_INSPECTOR_OT_offset(ObjectModeOnly, bpy.types.Operator):
    """Offset the selected surfaces by a distance with the chosen method"""
    bl_idname = "offset_inspector.offset"
    bl_label = "Offset Surfaces"
    bl_options = {'REGISTER', 'UNDO'}

    method: EnumProperty(name="Method", items=METHOD_ITEMS, default='ELBER')
    distance: FloatProperty(name="Distance", default=1.0, unit='LENGTH',
                            description="Signed offset distance along S_u x S_v (world units)")
    tolerance: FloatProperty(name="Tolerance", default=1e-3, min=1e-9, precision=6,
                             description="Largest allowed distance from the exact offset")

    def execute(self, context):
        try:
            sources = selected_sources(context)
            if not sources:
                raise InputError("select surfaces converted with Convert NURBS (or imported)"
                                 " first: the selection carries no exact spline data")
            entities = [entity for _, group in sources for entity in group]
            with Progress(context) as progress:
                results = offset.offset(entities, self.method.lower(), self.distance,
                                        self.tolerance, progress=progress.update)
            plans = [(r, entity_objects.builder(r, exact_nurbs=False)) for r in results]
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        created = entity_objects.create([(r, build) for r, build in plans if build is not None])
        entity_objects.select_only(context, created)
        summary = "; ".join(offset.summary_lines(results))
        context.scene.offset_inspector.last_result = summary
        self.report({'INFO'}, f"{len(created)} offset object(s): {summary}")
        return {'FINISHED'}
