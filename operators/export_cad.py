"""Export the selected objects to a CAD file (IGES .igs / .iges, STEP .stp / .step, Rhino .3dm):
their exact data (a NURBS object's splines, the stored data of imported and offset objects:
bridge.nurbs_read.exact_entities, as Export JSON reads them) written by the engine's writers
(core.formats.cad.write, the writers of the batch's `convert -o`), the suffix deciding the
format. Points go from the scene's units (common.metres_per_blender_unit: scale_length)
to the unit chosen (`units`), which the file says. Everything is checked before any work (the
suffix, the folder, the selection), and the file is written to a temporary file in its folder
and renamed (exchange.atomic_path): a failed export leaves no file. What the format cannot
hold is counted in the INFO report, never dropped silently.

File > Export has one entry per format (MENU_ENTRIES, appended by registration.py), all
running this one operator with the format's suffix.
"""
import os

import bpy
from bpy.props import EnumProperty, StringProperty
from bpy_extras.io_utils import ExportHelper

from ..core.errors import InputError
from ..core.formats import cad
from .common import Progress, metres_per_blender_unit, reconvert_changed
from .export_json import selected_entities

# (identifier, label, description): the units every CAD writer has (cad.WRITTEN_UNITS)
UNITS_ITEMS = (("MILLIMETRES", "Millimetres", "The file in millimetres"),
               ("CENTIMETRES", "Centimetres", "The file in centimetres"),
               ("METRES", "Metres", "The file in metres"),
               ("INCHES", "Inches", "The file in inches"),
               ("FEET", "Feet", "The file in feet"))
UNIT_NAMES = {"MILLIMETRES": "mm", "CENTIMETRES": "cm", "METRES": "m", "INCHES": "in",
              "FEET": "ft"}


def check_target(path):
    """InputError, saying what to do, unless `path` ends in a CAD suffix and its folder exists
    and is writable."""
    if cad.format_of(path) is None:
        raise InputError(f"{path}: choose a file name ending in {', '.join(cad.FORMATS)} (the "
                         "suffix decides the format)")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InputError(f"{folder}: no such folder: choose an existing folder")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{folder}: cannot write in this folder: choose another one")


class OFFSET_INSPECTOR_OT_export_cad(bpy.types.Operator, ExportHelper):
    """Export the exact data of the selected NURBS, imported or offset objects to an IGES, STEP or Rhino .3dm file, trims kept"""  # noqa: E501 (Blender's tooltip: one line)
    bl_idname = "offset_inspector.export_cad"
    bl_label = "Export CAD"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext: StringProperty(default=".stp", options={'HIDDEN'})
    filter_glob: StringProperty(default=";".join(f"*{s}" for s in cad.FORMATS),
                                options={'HIDDEN'})
    units: EnumProperty(name="Units", items=UNITS_ITEMS, default="MILLIMETRES",
                        description="The file's unit: points converted from the scene's")

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def execute(self, context):
        units = UNIT_NAMES[self.units]
        metres = cad.WRITTEN_UNITS[units]
        factor = metres_per_blender_unit(context.scene) / metres
        try:
            check_target(self.filepath)
            entities = selected_entities(context)
            if not entities:
                raise InputError("Select NURBS surfaces or curves (or imported or offset "
                                 "objects) to export their exact data")
            entities = [cad.scaled(e, factor, units=units, unit_scale=metres,
                                   scale_to_scene=None) for e in entities]
            with Progress(context) as progress:
                count, report = cad.write(self.filepath, entities, units, progress.update)
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        reconvert_changed(self, context.selected_objects)
        self.report({'INFO'}, f"Wrote {count} entities to {self.filepath} (units: {units}, "
                              f"scene units x {factor:g})")
        for line in report:
            self.report({'INFO'}, line)
        return {'FINISHED'}


EXPORT_CAD = OFFSET_INSPECTOR_OT_export_cad.bl_idname
# File > Export entries: (label, the suffixes the file browser shows; the first one the default)
MENU_ENTRIES = (("IGES (.igs, .iges)", (".igs", ".iges")),
                ("STEP (.stp, .step)", (".stp", ".step")),
                ("Rhino (.3dm)", (".3dm",)))


def menu_export(self, context):
    """File > Export: one entry per CAD format, each the export_cad operator with its suffix."""
    for label, suffixes in MENU_ENTRIES:
        entry = self.layout.operator(EXPORT_CAD, text=label)
        entry.filename_ext = suffixes[0]
        entry.filter_glob = ";".join(f"*{s}" for s in suffixes)
