"""Convert the selected SURFACE / CURVE objects to exact engine data kept on each object."""
import bpy

from ..bridge import nurbs_read
from ..core.errors import InputError
from .common import ObjectModeOnly

NOTHING_SELECTED = ("Select one or more NURBS surface or curve objects (SURFACE or CURVE) "
                    "to convert")


def convertible_selection(context):
    return [o for o in context.selected_objects if o.type in nurbs_read.CONVERTIBLE_TYPES]


class OFFSET_INSPECTOR_OT_convert(ObjectModeOnly, bpy.types.Operator):
    """Rebuild every spline of the selected NURBS objects exactly in the engine (world space) and keep the data on each object"""  # noqa: E501 (Blender's tooltip: one line)
    bl_idname = "offset_inspector.convert"
    bl_label = "Convert NURBS"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        objects = convertible_selection(context)
        if not objects:
            self.report({'ERROR'}, NOTHING_SELECTED)
            return {'CANCELLED'}
        try:  # every object converts before any is touched
            converted = [(obj, nurbs_read.entities_from_object(obj)) for obj in objects]
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        for obj, entities in converted:
            nurbs_read.store(obj, entities)
        count = sum(len(entities) for _, entities in converted)
        skipped = sorted(o.name for o in context.selected_objects if o not in objects)
        if skipped:  # said, not silently dropped
            self.report({'WARNING'}, f"Skipped {len(skipped)} object(s) that are not NURBS "
                                     f"surfaces or curves: {', '.join(skipped)}")
        self.report({'INFO'}, f"Converted {count} spline(s) of {len(converted)} object(s)")
        return {'FINISHED'}
