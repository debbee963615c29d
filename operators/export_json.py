"""Write the exact data of the selected converted objects to one exchange-format JSON file."""
import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper

from ..bridge import nurbs_read
from ..core import exchange
from ..core.errors import InputError


def selected_entities(context):
    """Entities stored on the selected objects (in selection order by name), InputError if bad."""
    entities = []
    for obj in sorted(context.selected_objects, key=lambda o: o.name):
        stored = nurbs_read.load(obj)
        if stored:
            entities.extend(stored)
    return entities


class OFFSET_INSPECTOR_OT_export_json(bpy.types.Operator, ExportHelper):
    """Export the exact spline data of the selected converted objects to a JSON file"""
    bl_idname = "offset_inspector.export_json"
    bl_label = "Export JSON"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={'HIDDEN'})

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def execute(self, context):
        try:
            entities = selected_entities(context)
            if not entities:
                raise InputError("Select objects converted with Convert NURBS (or imported) to "
                                 "export their data")
            exchange.write(self.filepath, entities)
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        self.report({'INFO'}, f"Wrote {len(entities)} entities to {self.filepath}")
        return {'FINISHED'}
