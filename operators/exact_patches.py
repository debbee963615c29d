"""Approximate the selected surfaces by C1 quadratic splines (Bastl et al., Section 5): the
quadratic triangular patches whose offsets are exact rational surfaces.

Each selected B-spline surface (converted, imported, or a NURBS object read as it is)
becomes one new mesh object "<surface>.quadratic": 4 m n triangles, the face attribute
`oi_patch` holding each face's triangle index (core.methods.bastl.quadratic_spline's order), the
exact
patches stored on it (nurbs_read.store). The sources are never changed. The largest distance
of each approximation from its surface is reported and kept as the panel's last result
(bridge.last_result.keep_result).
"""
import bpy
from bpy.props import IntVectorProperty

from ..bridge import entity_objects, mesh_write, nurbs_read
from ..bridge.last_result import keep_result
from ..core.inspection import tessellate
from ..core.methods.bastl import quadratic_spline
from ..core.splines.bspline import BSplineSurface
from ..core.errors import InputError
from .common import ObjectModeOnly, Progress, reconvert_changed

TRIANGLE_RESOLUTION = 8  # mesh steps per triangle edge


def selected_surfaces(context):
    """The B-spline surfaces of the selection, by object name (nurbs_read.exact_entities:
    stored data, else a NURBS object's own splines, read, not modified)."""
    surfaces = []
    for obj in sorted(context.selected_objects, key=lambda o: o.name):
        entities = nurbs_read.exact_entities(obj)
        surfaces += [e for e in entities or () if isinstance(e, BSplineSurface)]
    return surfaces


def approximation_mesh(patches):
    """One triangle mesh of all patches; oi_patch = the triangle index of each face."""
    return tessellate.merge([tessellate.tessellate_triangular(p, TRIANGLE_RESOLUTION)
                             for p in patches])


def result_figures(surface, patches):
    """{figure: value} of one approximation for the last result: its triangles, grid and
    largest distance from the surface (spline_distance, sampled nearest points; also in % of
    the surface's bounding-box diameter). Not an offset's error: the exact offsets of the
    triangles measure their own (Offset with method Exact)."""
    distance = max(p.meta["spline_distance"] for p in patches)
    m, n = patches[0].meta["grid"]
    return {"triangles": len(patches), "grid": f"{m}x{n}", "spline_distance": distance,
            "spline_distance_percent":
                100 * distance / quadratic_spline.bounding_box_diameter(surface)}


class OFFSET_INSPECTOR_OT_exact_patches(ObjectModeOnly, bpy.types.Operator):
    """Approximate the selected surfaces by C1 quadratic triangular patches, whose offsets are exact rational surfaces"""  # noqa: E501 (Blender's tooltip: one line)
    bl_idname = "offset_inspector.exact_patches"
    bl_label = "Exact Offset Patches"
    bl_options = {'REGISTER', 'UNDO'}

    grid: IntVectorProperty(name="Grid", size=2, default=(3, 3), min=1,
                            max=quadratic_spline.MAX_GRID,
                            description="Cells (m, n) of the criss-cross grid in u and v; "
                                        "each cell gives 4 triangles")

    def execute(self, context):
        try:
            surfaces = selected_surfaces(context)
            if not surfaces:
                raise InputError("select B-spline surfaces (NURBS surface objects, or "
                                 "imported or offset surfaces) first")
            results = []
            with Progress(context) as progress:
                for number, surface in enumerate(surfaces):
                    progress.update(number / len(surfaces), surface.name)
                    patches = quadratic_spline.approximate(surface, tuple(self.grid))
                    results.append((surface, patches, approximation_mesh(patches)))
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        reconvert_changed(self, context.selected_objects)
        created = []
        for surface, patches, mesh in results:
            obj = mesh_write.write_mesh(f"{surface.name}.quadratic", mesh.vertices, mesh.faces,
                                        mesh.normals, face_attributes={"oi_patch": mesh.patch})
            nurbs_read.store(obj, patches)
            created.append(obj)
        entity_objects.select_only(context, created)
        keep_result(self, context, [(obj.name, result_figures(surface, patches))
                                    for obj, (surface, patches, _) in zip(created, results)])
        return {'FINISHED'}
