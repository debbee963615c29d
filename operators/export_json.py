"""Write the exact data of the selected objects to one exchange-format JSON file (stored data,
or a NURBS object's own splines read as they are: bridge.nurbs_read.exact_entities)."""
import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper

from ..bridge import nurbs_read
from ..core.formats import exchange
from ..core.errors import InputError
from .common import reconvert_changed


def selected_entities(context):
    """Exact entities of the selected objects (by name), InputError if bad."""
    entities = []
    for obj in sorted(context.selected_objects, key=lambda o: o.name):
        entities.extend(nurbs_read.exact_entities(obj) or ())
    return entities


class OFFSET_INSPECTOR_OT_export_json(bpy.types.Operator, ExportHelper):
    """Export the exact spline data of the selected NURBS, imported or offset objects to a JSON file"""  # noqa: E501 (Blender's tooltip: one line)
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
                raise InputError("Select NURBS surfaces or curves (or imported or offset "
                                 "objects) to export their exact data")
            exchange.write(self.filepath, entities)
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        reconvert_changed(self, context.selected_objects)
        self.report({'INFO'}, f"Wrote {len(entities)} entities to {self.filepath}")
        return {'FINISHED'}
