"""Import a CAD file (IGES .igs / .iges, STEP .stp / .step, Rhino .3dm): its surfaces and curves
read by the engine's readers (core.formats.cad, the readers the batch command uses), one
Blender object per entity through bridge/entity_objects.py as Import JSON does (a NURBS object
where Blender's knot modes hold the surface, a mesh otherwise; a trimmed face, by default
(`trimmed_as` MESH), a mesh of its trimmed region cut along the trim curves, or with NURBS an
editable NURBS object shown untrimmed; the exact data, trims included, kept on the object).
The file is read, scaled to the scene's units and every object planned before anything is
created: a bad file is one error and the scene is untouched; the import is one undo step.
The reader's report (the kinds skipped, their counts, why) is in the INFO report.

File > Import has one entry per format (MENU_ENTRIES, appended by registration.py), all
running this one operator with the format's filter.
"""
import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ImportHelper

from ..bridge import entity_objects
from ..bridge.operator_options import trimmed_as_property
from ..core.errors import InputError
from ..core.formats import cad
from .common import ObjectModeOnly, Progress, metres_per_blender_unit

READ_SHARE = 0.8  # of the progress bar: the reading; the planning and creating share the rest


def scene_factor(entities, scene):
    """Scene units per file unit: the file's metres per unit over the scene's (unit_settings:
    scale_length metres per Blender unit); 1 when the file does not say its unit."""
    scales = {e.meta.get("unit_scale") for e in entities}
    scales.discard(None)
    if len(scales) != 1:
        return 1.0
    return float(scales.pop()) / metres_per_blender_unit(scene)


class OFFSET_INSPECTOR_OT_import_cad(ObjectModeOnly, bpy.types.Operator, ImportHelper):
    """Import the surfaces and curves of an IGES, STEP or Rhino .3dm file, trims kept (trimmed faces as meshes of their trimmed region; exact NURBS where Blender can hold the others, meshes otherwise)"""  # noqa: E501 (Blender's tooltip: one line)
    bl_idname = "offset_inspector.import_cad"
    bl_label = "Import CAD"
    bl_options = {'REGISTER', 'UNDO'}

    filter_glob: StringProperty(default=";".join(f"*{s}" for s in cad.FORMATS),
                                options={'HIDDEN'})
    trimmed_as: trimmed_as_property()

    def execute(self, context):
        try:
            with Progress(context) as progress:
                entities, report = cad.read(
                    self.filepath, progress=lambda f, m=None: progress.update(READ_SHARE * f))
                factor = scene_factor(entities, context.scene)
                if factor != 1.0:
                    entities = [cad.scaled(e, factor, scale_to_scene=factor)
                                if e.kind in ("bspline_surface", "bspline_curve") else e
                                for e in entities]
                plans = []
                for index, entity in enumerate(entities):
                    build = entity_objects.builder(entity, trimmed_as=self.trimmed_as)
                    if build is not None:
                        plans.append((entity, build))
                    progress.update(READ_SHARE + (1 - READ_SHARE) / 2 * (index + 1)
                                    / len(entities))
                if not plans:
                    raise InputError(f"{self.filepath}: holds no surface or curve to import")
                created = entity_objects.create(plans)
                progress.update(1.0)
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        entity_objects.select_only(context, created)
        units = sorted({str(e.meta["units"]) for e in entities if e.meta.get("units")})
        unit_note = (f", {'/'.join(units)} scaled x {factor:g} to the scene's units"
                     if factor != 1.0 else f", units {'/'.join(units)}" if units else "")
        self.report({'INFO'}, f"Imported {len(created)} object(s) from {self.filepath}"
                              f"{unit_note}")
        for line in report:
            self.report({'INFO'}, line)
        return {'FINISHED'}


IMPORT_CAD = OFFSET_INSPECTOR_OT_import_cad.bl_idname
# File > Import entries: (label, the suffixes the file browser shows)
MENU_ENTRIES = (("IGES (.igs, .iges)", (".igs", ".iges")),
                ("STEP (.stp, .step)", (".stp", ".step")),
                ("Rhino (.3dm)", (".3dm",)))


def menu_import(self, context):
    """File > Import: one entry per CAD format, each the import_cad operator with its filter."""
    for label, suffixes in MENU_ENTRIES:
        entry = self.layout.operator(IMPORT_CAD, text=label)
        entry.filter_glob = ";".join(f"*{s}" for s in suffixes)
