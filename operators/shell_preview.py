"""Preview the offset shell (a thickened skin) of the selected surfaces, live while dragging.

The whole selection becomes ONE shell: the surfaces of every selected object carrying exact
surface data (Convert / Import / an offset result, stored in world space, or a NURBS object's
own splines read as they are: bridge.nurbs_read.exact_entities) go together into
core.shell's watertight solid at the scene's `shell_thickness`, so boundaries shared between
objects are welded (the Utah teapot imported as 32 patch objects gives one solid) and walls
stand only on the edges left free. Objects without surface data in the selection are left out
(the report counts them); a selection with none at all is refused and nothing changes.

Naming and re-runs:
- one source: the mesh object "<source> shell"; several: "<first source> +<N> shell", the
  first in name order and N the number of other sources (e.g. "teapot.00 +31 shell");
- the shell keeps its sources' names as a JSON list in the custom property `oi_shell_source`
  (an older shell holding one plain name is read as that one source), its thickness, cusp
  count and resolution in `oi_shell_thickness`, `oi_cusp_vertices`, `oi_shell_resolution`;
- a selected shell stands for all its sources; a re-run on the same set of sources rebuilds
  that shell in place (same object, name and materials), and shells whose sources all belong
  to the new selection (e.g. per-patch shells of an earlier run) are removed, being part of the
  new one; shells sharing only some sources stay;
- the sources' data is never changed; they are hidden in the view layer, their surfaces being
  the shell's inner layer; the new shell is selected.
Cusp regions (d * kappa >= 1: the offset folds there) are highlighted in red through the colour
attribute `oi_color`; `oi_cusp` holds d * kappa per vertex, `oi_shell_layer` (face) 0 surface,
1 offset, 2 wall. The report and the panel's last result (common.keep_result) give the
surfaces welded, the boundary edges walled, the cusp vertices and, where welded surfaces meet
at a crease, its angle.

Live update: the setting's update callback calls `update_shells(scene, thickness)`, which only
moves the offset half of each shell's vertices (same topology: bridge.mesh_write's fast path)
and repaints the cusps. The engine shells are cached per shell object; a shell missing from the
cache (after reloading a file) is rebuilt once from all its sources' exact data (left as it is
when one of them is gone).
"""
import json

import bpy
import numpy as np
from bpy.props import IntProperty

from ..bridge import entity_objects, mesh_write, nurbs_read
from ..core import shell as core_shell
from ..core.errors import InputError
from .common import ObjectModeOnly, Progress, keep_result

SOURCE_KEY = "oi_shell_source"      # custom property of a shell object: its sources' names (JSON)
THICKNESS_KEY = "oi_shell_thickness"
CUSP_COUNT_KEY = "oi_cusp_vertices"  # surface vertices whose offset folds at that thickness
RESOLUTION_KEY = "oi_shell_resolution"
SUFFIX = " shell"
# linear RGBA per vertex: the surface layer, its offset, and cusp regions
SURFACE_COLOR = np.array([0.62, 0.60, 0.55, 1.0])
OFFSET_COLOR = np.array([0.08, 0.30, 0.62, 1.0])
CUSP_COLOR = np.array([0.90, 0.04, 0.02, 1.0])
SURFACE_KINDS = ("bspline_surface", "triangular_bezier")
CREASE_WARNING_DEG = 0.5  # welded normals further apart than this (half the crease): say so

# shell object name -> (engine shell, vertex buffer of the last step)
_cache = {}


def shell_name(source_names):
    """"<source> shell" for one source, "<first> +<N> shell" for N more (in name order)."""
    names = sorted(source_names)
    more = f" +{len(names) - 1}" if len(names) > 1 else ""
    return f"{names[0]}{more}{SUFFIX}"


def is_shell(obj):
    return SOURCE_KEY in obj.keys()


def shell_sources(obj):
    """The names of the shell object's sources: its JSON list, or the one plain name an older
    shell holds."""
    value = obj.get(SOURCE_KEY)
    if not isinstance(value, str):
        return []
    try:
        names = json.loads(value)
    except ValueError:
        return [value]
    if isinstance(names, list) and all(isinstance(name, str) for name in names):
        return names
    return [value]


def set_shell_sources(obj, source_names):
    obj[SOURCE_KEY] = json.dumps(sorted(source_names))


def source_surfaces(obj):
    """The exact surfaces of `obj` (nurbs_read.exact_entities: stored, or a NURBS object's own
    splines read as they are; curves are left out), or [] when it has none."""
    entities = nurbs_read.exact_entities(obj) or []
    return [entity for entity in entities if entity.kind in SURFACE_KINDS]


def selected_sources(context):
    """The selected objects by name, a selected shell standing for all its sources."""
    sources = {}
    for obj in context.selected_objects:
        found = ([context.scene.objects.get(name) for name in shell_sources(obj)]
                 if is_shell(obj) else [obj])
        sources.update((source.name, source) for source in found if source is not None)
    return [sources[name] for name in sorted(sources)]


def scene_shells(scene):
    return [obj for obj in scene.objects if obj.type == 'MESH' and is_shell(obj)]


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
    obj[CUSP_COUNT_KEY] = cusp_count(shell, thickness)


def cusp_count(shell, thickness):
    return int(np.count_nonzero(shell.cusp_mask(thickness)[:shell.count]))


def remove_shell(obj):
    """Delete a shell object (and its mesh when nothing else uses it)."""
    _cache.pop(obj.name, None)
    mesh = obj.data
    bpy.data.objects.remove(obj)
    if mesh.users == 0:
        bpy.data.meshes.remove(mesh)


def cached_shell(obj, scene):
    """The engine shell of the shell object `obj`: cached, or rebuilt from all its sources
    (None when one of them is gone or none holds surfaces)."""
    entry = _cache.get(obj.name)
    if entry is not None and 2 * entry[0].count == len(obj.data.vertices):
        return entry
    sources = [scene.objects.get(name) for name in shell_sources(obj)]
    if not sources or any(source is None for source in sources):
        return None
    surfaces = [surface for source in sources for surface in source_surfaces(source)]
    if not surfaces:
        return None
    thickness = float(obj.get(THICKNESS_KEY, 1.0))
    resolution = int(obj.get(RESOLUTION_KEY, core_shell.RESOLUTION))
    write_shell(obj.name, core_shell.build(surfaces, thickness, resolution), thickness,
                existing=obj)
    return _cache[obj.name]


def update_shells(scene, thickness):
    """Move every shell of the scene to `thickness`: the offset vertices only, and the cusp
    colours; a change of sign rebuilds the faces (the solid's orientation flips)."""
    moved = []
    for obj in scene_shells(scene):
        try:
            entry = cached_shell(obj, scene)
        except InputError:
            continue  # a source's data went bad: leave this shell as it is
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


def result_figures(shell, thickness, objects, surfaces, skipped):
    """{figure: value} of a new shell for the last result: thickness, surfaces welded from how
    many objects, vertices, boundary edges walled, vertices in cusp regions (d * kappa >= 1, red:
    the offset folds), the selected objects without surface data left out, and a note where
    welded surfaces meet at a crease (the offset follows their mean normal there)."""
    spread = float(shell.normal_spread_deg.max(initial=0.0))  # half the crease
    return {"thickness": float(thickness), "surfaces": surfaces, "objects": objects,
            "vertices": 2 * shell.count,
            "boundary_edges_walled": int(np.count_nonzero(shell.layer == 2)),
            "cusp_vertices": cusp_count(shell, thickness), "objects_left_out": skipped or None,
            "flags": [f"the surfaces meet at a crease ({2 * spread:.3g} deg): the offset "
                      f"follows the mean normal there"] if spread > CREASE_WARNING_DEG else []}


class OFFSET_INSPECTOR_OT_shell_preview(ObjectModeOnly, bpy.types.Operator):
    """One welded offset shell of the selected surfaces, live while dragging its thickness"""
    bl_idname = "offset_inspector.shell_preview"
    bl_label = "Shell Preview"
    bl_options = {'REGISTER', 'UNDO'}

    resolution: IntProperty(name="Resolution", default=core_shell.RESOLUTION, min=1, max=64,
                            description="Mesh samples per knot span of each surface")

    def execute(self, context):
        thickness = context.scene.offset_inspector.shell_thickness
        selected = selected_sources(context)
        try:
            if thickness == 0:
                raise InputError("shell thickness is 0: a shell needs a wall, set Shell "
                                 "Thickness in the panel (negative: towards -S_u x S_v)")
            sources, surfaces = self.gather(selected)
            with Progress(context):
                shell = core_shell.build(surfaces, thickness, self.resolution)
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        names = [source.name for source in sources]
        obj = self.place(context, names, shell, thickness)
        for source in sources:
            if source.name in context.view_layer.objects:
                source.hide_set(True)  # its surface is the shell's inner layer
        entity_objects.select_only(context, [obj])
        keep_result(self, context, [(obj.name, result_figures(
            shell, thickness, len(sources), len(surfaces), len(selected) - len(sources)))])
        return {'FINISHED'}

    @staticmethod
    def gather(selected):
        """(sources holding surfaces, all their surfaces): read before anything is written."""
        found = [(obj, source_surfaces(obj)) for obj in selected]
        found = [(obj, surfaces) for obj, surfaces in found if surfaces]
        if not found:
            raise InputError("select NURBS surfaces (or imported or offset surfaces) first: "
                             "the selection carries no exact surface data")
        return [obj for obj, _ in found], [surface for _, surfaces in found for surface in surfaces]

    def place(self, context, names, shell, thickness):
        """Write the shell: in place over the scene's shell of exactly these sources, else as a
        new object; shells whose sources are all among `names` are part of it: removed."""
        wanted = set(names)
        shells = scene_shells(context.scene)
        same = next((obj for obj in shells if set(shell_sources(obj)) == wanted), None)
        covered = [obj for obj in shells if obj is not same and set(shell_sources(obj)) <= wanted]
        obj = write_shell(same.name if same else shell_name(names), shell, thickness,
                          existing=same)
        set_shell_sources(obj, names)
        obj[RESOLUTION_KEY] = int(self.resolution)
        for old in covered:
            remove_shell(old)
        return obj
