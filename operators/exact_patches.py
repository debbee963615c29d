"""Split the selected surfaces into exact-offset patches (not available yet)."""
import bpy

from .unavailable import UnavailableOperator


class OFFSET_INSPECTOR_OT_exact_patches(UnavailableOperator, bpy.types.Operator):
    """Approximate the selected surfaces by quadratic triangular patches with exact rational offsets"""
    bl_idname = "offset_inspector.exact_patches"
    bl_label = "Exact Offset Patches"
    bl_options = {'REGISTER', 'UNDO'}
