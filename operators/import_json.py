"""Import an exchange-format JSON file: one Blender object per entity, the exact data attached.

A B-spline surface becomes a NURBS SURFACE object when Blender's knot modes hold it exactly,
otherwise a mesh (exact points and normals, `oi_patch` per face); a curve becomes a NURBS
CURVE object, otherwise a poly curve through its samples; a triangular patch becomes a mesh.
The file is read, and every mesh computed and checked, before anything is created.
"""
import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ImportHelper

from ..bridge import mesh_write, nurbs_read, nurbs_write
from ..core import exchange, tessellate
from ..core.errors import InputError
from .common import ObjectModeOnly

SURFACE_RESOLUTION = 8      # mesh samples per knot span of a surface Blender cannot hold
TRIANGLE_RESOLUTION = 16    # mesh samples per edge of a triangular patch
CURVE_SAMPLES = 32          # poly curve samples per knot span of a curve Blender cannot hold


def _mesh_builder(entity, mesh):
    try:
        mesh_write.prepare(mesh.vertices, mesh.faces, mesh.normals,
                           face_attributes={"oi_patch": mesh.patch})
    except ValueError as err:
        raise InputError(f"{entity.name}: cannot make a mesh: {err}") from None
    return lambda: mesh_write.write_mesh(entity.name, mesh.vertices, mesh.faces, mesh.normals,
                                         face_attributes={"oi_patch": mesh.patch})


def _curve_builder(entity):
    if nurbs_write.blender_modes(entity) is not None:
        return lambda: nurbs_write.curve_object(entity)
    params, _, _ = tessellate.sample_parameters(entity.knots, entity.degree, CURVE_SAMPLES)
    points = entity.evaluate(params)
    return lambda: nurbs_write.polyline_object(entity.name, points)


def builder(entity):
    """A function creating the entity's object, or None for a kind that has no geometry."""
    if entity.kind == "bspline_surface":
        if nurbs_write.blender_modes(entity) is not None:
            return lambda: nurbs_write.surface_object(entity)
        return _mesh_builder(entity, tessellate.tessellate_surface(entity, SURFACE_RESOLUTION))
    if entity.kind == "triangular_bezier":
        return _mesh_builder(entity, tessellate.tessellate_triangular(entity, TRIANGLE_RESOLUTION))
    if entity.kind == "bspline_curve":
        return _curve_builder(entity)
    return None


class OFFSET_INSPECTOR_OT_import_json(ObjectModeOnly, bpy.types.Operator, ImportHelper):
    """Import surfaces and curves from an Offset Inspector JSON file (exact NURBS where Blender can hold them, meshes otherwise)"""
    bl_idname = "offset_inspector.import_json"
    bl_label = "Import JSON"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={'HIDDEN'})

    def execute(self, context):
        try:
            entities = exchange.read(self.filepath)
            plans = [(entity, builder(entity)) for entity in entities]
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        plans = [(entity, build) for entity, build in plans if build is not None]
        if not plans:
            self.report({'ERROR'}, f"{self.filepath}: holds no surface, curve or patch to import")
            return {'CANCELLED'}
        created = []
        for entity, build in plans:
            obj = build()
            nurbs_read.store(obj, [entity])
            created.append(obj)
        for obj in context.view_layer.objects:
            obj.select_set(False)
        for obj in created:
            obj.select_set(True)
        context.view_layer.objects.active = created[0]
        skipped = len(entities) - len(plans)
        note = f" ({skipped} entities without geometry skipped)" if skipped else ""
        self.report({'INFO'}, f"Imported {len(created)} object(s){note}")
        return {'FINISHED'}
