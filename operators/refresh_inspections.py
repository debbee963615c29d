"""Refresh the inspection meshes whose source changed since they were made, in one click.

The scene's stale inspection meshes (bridge.inspection.stale_inspections: the source's control
points, weights, orders, knot modes or placement changed) are painted again, each with the
diagnostic it shows, at the panel's distance and options (scene.offset_inspector), from their
sources as they are now; the sources changed since Convert are re-converted (one report line),
as Paint Diagnostic does. The stale shell previews (bridge.shell_objects.stale_shells) are
built again at their thickness (the thickness slider does that too, live). All are computed
before any is written.
"""
import bpy

from ..bridge import inspection, shell_objects
from ..core.errors import InputError
from .common import ObjectModeOnly
from .paint import apply_paint, plan_paint


class OFFSET_INSPECTOR_OT_refresh_inspections(ObjectModeOnly, bpy.types.Operator):
    """Paint the inspection meshes whose sources changed again, each with its diagnostic"""
    bl_idname = "offset_inspector.refresh_inspections"
    bl_label = "Refresh Inspections"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        try:
            stale = inspection.stale_inspections(context.scene)
            shells = shell_objects.stale_shells(context.scene)
            if not stale and not shells:
                raise InputError("no inspection mesh of this scene is stale: every one shows "
                                 "its source as it is")
            rebuilt = [(obj, shell_objects.build_from_sources(obj, context.scene))
                       for obj in shells]
            jobs = {}
            for obj in stale:
                diagnostic = inspection.diagnostic_shown(obj)
                if diagnostic is None:
                    raise InputError(f"{obj.name}: shows no diagnostic to refresh (paint it "
                                     f"again)")
                jobs.setdefault(diagnostic, []).append(inspection.source_of(obj))
            planned = plan_paint(context, [(diagnostic, inspection.sources(objects))
                                           for diagnostic, objects in sorted(jobs.items())],
                                 context.scene.offset_inspector) if jobs else []
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        for obj, shell in rebuilt:
            if shell is not None:
                shell_objects.write_rebuilt(obj, shell, context.scene)
        if shells:
            self.report({'INFO'}, f"Rebuilt {len(shells)} shell(s) from their sources as they "
                                  f"are now: {', '.join(obj.name for obj in shells)}")
        if planned:
            apply_paint(self, context, planned)
        return {'FINISHED'}
