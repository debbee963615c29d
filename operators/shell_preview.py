"""Preview the offset shell (a thickened skin) of the selected surfaces, live while dragging.

For every selected object carrying exact surface data (Convert / Import / an offset result) the
operator builds core.shell's watertight solid at the scene's `shell_thickness` and writes it
as the mesh object "<source> shell" (replaced in place when it exists, and selected; a
selected shell stands for its source). The source's data is never changed; it is hidden in
the view layer, its surface being the shell's inner layer. Cusp regions (d * kappa >= 1: the offset folds there) are highlighted in red through
the colour attribute `oi_color`; `oi_cusp` holds d * kappa per vertex, `oi_shell_layer` (face)
0 surface, 1 offset, 2 wall.

Live update: the setting's update callback calls `update_shells(scene, thickness)`, which only
moves the offset half of each shell's vertices (same topology: bridge.mesh_write's fast path)
and repaints the cusps. The engine shells are cached per shell object; a shell missing from the
cache (after reloading a file) is rebuilt once from its source's stored data.
"""
import bpy
import numpy as np
from bpy.props import IntProperty

from ..bridge import entity_objects, mesh_write, nurbs_read
from ..core import shell as core_shell
from ..core.errors import InputError
from .common import ObjectModeOnly, Progress

SOURCE_KEY = "oi_shell_source"      # custom property of a shell object: its source's name
THICKNESS_KEY = "oi_shell_thickness"
CUSP_COUNT_KEY = "oi_cusp_vertices"  # surface vertices whose offset folds at that thickness
SUFFIX = " shell"
# linear RGBA per vertex: the surface layer, its offset, and cusp regions
SURFACE_COLOR = np.array([0.62, 0.60, 0.55, 1.0])
OFFSET_COLOR = np.array([0.08, 0.30, 0.62, 1.0])
CUSP_COLOR = np.array([0.90, 0.04, 0.02, 1.0])
SURFACE_KINDS = ("bspline_surface", "triangular_bezier")
CREASE_WARNING_DEG = 0.5  # welded normals further apart than this (half the crease): say so

# shell object name -> (engine shell, vertex buffer of the last step)
_cache = {}


def shell_name(source_name):
    return f"{source_name}{SUFFIX}"


def is_shell(obj):
    return SOURCE_KEY in obj.keys()


def source_surfaces(obj):
    """The surfaces stored on `obj` (curves are left out), or [] when it has none."""
    entities = nurbs_read.load(obj) or []
    return [entity for entity in entities if entity.kind in SURFACE_KINDS]


def selected_sources(context):
    """The selected objects by name, a selected shell standing for its source."""
    sources = {}
    for obj in context.selected_objects:
        if is_shell(obj):
            obj = context.scene.objects.get(obj[SOURCE_KEY])
        if obj is not None:
            sources[obj.name] = obj
    return [sources[name] for name in sorted(sources)]


def point_attributes(shell, thickness):
    """oi_cusp (d * kappa) and oi_color (layer colour, red where the offset folds)."""
    indicator = shell.cusp_indicator(thickness)
    colors = np.empty((2 * shell.count, 4), dtype=np.float32)  # Blender's own precision
    colors[:shell.count] = SURFACE_COLOR
    colors[shell.count:] = OFFSET_COLOR
    colors[indicator >= 1.0] = CUSP_COLOR
    return {"oi_cusp": indicator, "oi_color": colors}


def face_attributes(shell):
    walls = shell.layer == 2
    return {"oi_shell_layer": shell.layer, "sharp_face": walls}  # walls shaded flat


def write_shell(name, shell, thickness, existing=None):
    """Create (or rebuild in place) the shell object `name`; return it."""
    vertices = shell.vertices(thickness)
    flat, sizes = shell.polygons(thickness)
    points, faces = point_attributes(shell, thickness), face_attributes(shell)
    if existing is None:
        obj = mesh_write.write_mesh(name, vertices, flat, point_attributes=points,
                                    face_attributes=faces, sizes=sizes)
    else:
        obj = mesh_write.replace_geometry(existing, vertices, flat, point_attributes=points,
                                          face_attributes=faces, sizes=sizes)
    mesh_write.set_active_color(obj.data, "oi_color")
    record(obj, shell, thickness)
    _cache[obj.name] = (shell, vertices)
    return obj


def record(obj, shell, thickness):
    """Keep the shell's thickness and cusp count on its object (for the panel)."""
    obj[THICKNESS_KEY] = float(thickness)
    obj[CUSP_COUNT_KEY] = int(np.count_nonzero(shell.cusp_mask(thickness)[:shell.count]))


def cached_shell(obj, scene):
    """The engine shell of the shell object `obj`: cached, or rebuilt from its source."""
    entry = _cache.get(obj.name)
    if entry is not None and 2 * entry[0].count == len(obj.data.vertices):
        return entry
    source = scene.objects.get(obj[SOURCE_KEY])
    surfaces = source_surfaces(source) if source is not None else []
    if not surfaces:
        return None
    thickness = float(obj.get(THICKNESS_KEY, 1.0))
    write_shell(obj.name, core_shell.build(surfaces, thickness), thickness, existing=obj)
    return _cache[obj.name]


def update_shells(scene, thickness):
    """Move every shell of the scene to `thickness`: the offset vertices only, and the cusp
    colours; a change of sign rebuilds the faces (the solid's orientation flips)."""
    moved = []
    for obj in scene.objects:
        if obj.type != 'MESH' or not is_shell(obj):
            continue
        try:
            entry = cached_shell(obj, scene)
        except InputError:
            continue  # the source's data went bad: leave this shell as it is
        if entry is None:
            continue
        shell, buffer = entry
        if (float(thickness) < 0) != (float(obj.get(THICKNESS_KEY, 1.0)) < 0):
            write_shell(obj.name, shell, thickness, existing=obj)
        else:
            vertices = shell.move(thickness, out=buffer)
            mesh_write.replace_geometry(obj, vertices,
                                        point_attributes=point_attributes(shell, thickness))
            record(obj, shell, thickness)
        moved.append(obj)
    return moved


class OFFSET_INSPECTOR_OT_shell_preview(ObjectModeOnly, bpy.types.Operator):
    """Preview the offset shell of the selected surfaces while dragging its thickness"""
    bl_idname = "offset_inspector.shell_preview"
    bl_label = "Shell Preview"
    bl_options = {'REGISTER', 'UNDO'}

    resolution: IntProperty(name="Resolution", default=core_shell.RESOLUTION, min=1, max=64,
                            description="Mesh samples per knot span of each surface")

    def execute(self, context):
        thickness = context.scene.offset_inspector.shell_thickness
        sources = selected_sources(context)
        try:
            plans = self.plan(sources, thickness)
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        created = []
        for source, shell in plans:
            name = shell_name(source.name)
            existing = bpy.data.objects.get(name)
            if existing is not None and (existing.type != 'MESH' or not is_shell(existing)):
                existing = None  # a user's object of that name: make a new one beside it
            obj = write_shell(name, shell, thickness, existing=existing)
            obj[SOURCE_KEY] = source.name
            if source.name in context.view_layer.objects:
                source.hide_set(True)  # its surface is the shell's inner layer
            created.append(obj)
        entity_objects.select_only(context, created)
        cusps = sum(int(np.count_nonzero(shell.cusp_mask(thickness)[:shell.count]))
                    for _, shell in plans)
        vertices = sum(2 * shell.count for _, shell in plans)
        note = (f"; {cusps} vertices in cusp regions (red: d * kappa >= 1, the offset folds)"
                if cusps else "; no cusps at this thickness")
        crease = max(float(shell.normal_spread_deg.max(initial=0.0)) for _, shell in plans)
        if crease > CREASE_WARNING_DEG:
            note += (f"; the surfaces meet at a crease ({2 * crease:.3g} deg): the offset "
                     f"follows the mean normal there")
        self.report({'INFO'}, f"{len(created)} shell(s) at thickness {thickness:g}, "
                              f"{vertices} vertices{note}")
        return {'FINISHED'}

    def plan(self, sources, thickness):
        """[(source object, engine shell)]: everything computed before anything is written."""
        candidates = [(obj, source_surfaces(obj)) for obj in sources]
        candidates = [(obj, surfaces) for obj, surfaces in candidates if surfaces]
        if not candidates:
            raise InputError("select surfaces converted with Convert NURBS (or imported, or "
                             "offset results) first: the selection carries no exact surface data")
        plans = []
        with Progress(bpy.context) as progress:
            for index, (obj, surfaces) in enumerate(candidates):
                progress.update(index / len(candidates), obj.name)
                plans.append((obj, core_shell.build(surfaces, thickness, self.resolution)))
        return plans
