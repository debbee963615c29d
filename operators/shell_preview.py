"""Preview the offset shell (a thickened skin) of the selected surfaces, live while dragging.

The whole selection becomes ONE shell: the surfaces of every selected object carrying exact
surface data (Convert / Import / an offset result, stored in world space, or a NURBS object's
own splines read as they are: bridge.nurbs_read.exact_entities) go together into
core.inspection.shell's watertight solid at the scene's `shell_thickness`, so boundaries shared
between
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
1 offset, 2 wall. The report and the panel's last result (bridge.last_result.keep_result) give the
surfaces welded, the boundary edges walled, the cusp vertices and, where welded surfaces meet
at a crease, its angle.

Live update: the setting's update callback calls bridge.shell_objects.update_shells, which
only moves the offset half of each shell's vertices and repaints the cusps. The shell objects
themselves (names, custom properties, colours, the cache of engine shells) are
bridge.shell_objects'; this operator reads the selection and places the new shell.
"""
import bpy
import numpy as np
from bpy.props import IntProperty

from ..bridge import entity_objects
from ..bridge.last_result import keep_result
from ..bridge.shell_objects import (RESOLUTION_KEY, cusp_count, is_shell,
                                    record_source_states, remove_shell, scene_shells,
                                    set_shell_sources, shell_name, shell_sources,
                                    source_surfaces, write_shell)
from ..core.inspection import shell as core_shell
from ..core.errors import InputError
from ..core.offset import check_thickness
from .common import ObjectModeOnly, Progress, reconvert_changed

CREASE_WARNING_DEG = 0.5  # welded normals further apart than this (half the crease): say so


def selected_sources(context):
    """The selected objects by name, a selected shell standing for all its sources."""
    sources = {}
    for obj in context.selected_objects:
        found = ([context.scene.objects.get(name) for name in shell_sources(obj)]
                 if is_shell(obj) else [obj])
        sources.update((source.name, source) for source in found if source is not None)
    return [sources[name] for name in sorted(sources)]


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
            sources, surfaces = self.gather(selected)
            check_thickness(surfaces, thickness)  # the batch's rule for lengths
            with Progress(context):
                shell = core_shell.build(surfaces, thickness, self.resolution)
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        reconvert_changed(self, sources)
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
        record_source_states(obj, context.scene)
        obj[RESOLUTION_KEY] = int(self.resolution)
        for old in covered:
            remove_shell(old)
        return obj
