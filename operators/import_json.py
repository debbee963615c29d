"""Import an exchange-format JSON file, or a .bpt file of Bezier patches (the Newell tea set's
format, core.formats.bpt: read wherever JSON is): one Blender object per entity, the exact
data attached (bridge/entity_objects.py decides NURBS or mesh; a trimmed surface is a mesh of its
trimmed region unless `trimmed_as` is NURBS, as in Import CAD). The file is read, and every
mesh computed and checked, before anything is created.
"""
import pathlib

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ImportHelper

from ..bridge import entity_objects
from ..bridge.operator_options import trimmed_as_property
from ..core.formats import bpt, exchange
from ..core.errors import InputError
from .common import ObjectModeOnly


class OFFSET_INSPECTOR_OT_import_json(ObjectModeOnly, bpy.types.Operator, ImportHelper):
    """Import surfaces and curves from an Offset Inspector JSON file or the Bezier patches of a .bpt file (exact NURBS where Blender can hold them, meshes otherwise)"""  # noqa: E501 (Blender's tooltip: one line)
    bl_idname = "offset_inspector.import_json"
    bl_label = "Import JSON"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json;*.bpt", options={'HIDDEN'})
    trimmed_as: trimmed_as_property()

    def execute(self, context):
        try:
            is_bpt = pathlib.Path(self.filepath).suffix.lower() == ".bpt"
            entities = (bpt.read if is_bpt else exchange.read)(self.filepath)
            plans = [(entity, entity_objects.builder(entity, trimmed_as=self.trimmed_as))
                     for entity in entities]
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        plans = [(entity, build) for entity, build in plans if build is not None]
        if not plans:
            self.report({'ERROR'}, f"{self.filepath}: holds no surface, curve or patch to import")
            return {'CANCELLED'}
        created = entity_objects.create(plans)
        entity_objects.select_only(context, created)
        skipped = len(entities) - len(plans)
        note = f" ({skipped} entities without geometry skipped)" if skipped else ""
        self.report({'INFO'}, f"Imported {len(created)} object(s){note}")
        return {'FINISHED'}
