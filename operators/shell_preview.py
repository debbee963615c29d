"""Preview an offset shell (a thickened skin) interactively (not available yet)."""
import bpy

from .unavailable import UnavailableOperator


class OFFSET_INSPECTOR_OT_shell_preview(UnavailableOperator, bpy.types.Operator):
    """Preview the offset shell of the selected surfaces while dragging its thickness"""
    bl_idname = "offset_inspector.shell_preview"
    bl_label = "Shell Preview"
    bl_options = {'REGISTER', 'UNDO'}
