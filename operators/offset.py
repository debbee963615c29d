"""Offset the selected converted surfaces (not available yet: see the offset issue)."""
import bpy
from bpy.props import EnumProperty, FloatProperty

from .unavailable import UnavailableOperator

# (identifier, label, description): shared with the panel's settings (ui/properties.py).
METHOD_ITEMS = (
    ('ELBER', "Elber-Cohen", "Spline approximation with a certified global error bound"),
    ('PAIR', "G1 Pair", "Two G1-joined surfaces offset with no gap and no crease (Satoh et al.)"),
    ('EXACT', "Exact Rational", "Exact rational offset of quadratic triangular patches (Bastl et al.)"),
    ('FAROUKI', "Farouki", "Baseline: Farouki's offset approximation"),
    ('HOSCHEK', "Hoschek", "Baseline: Hoschek's least-squares offset approximation"),
    ('INDEPENDENT', "Independent", "Baseline: each surface offset on its own, gaps and creases allowed"),
)


class OFFSET_INSPECTOR_OT_offset(UnavailableOperator, bpy.types.Operator):
    """Offset the selected surfaces by a distance with the chosen method"""
    bl_idname = "offset_inspector.offset"
    bl_label = "Offset Surfaces"
    bl_options = {'REGISTER', 'UNDO'}

    method: EnumProperty(name="Method", items=METHOD_ITEMS, default='ELBER')
    distance: FloatProperty(name="Distance", default=1.0, unit='LENGTH',
                            description="Signed offset distance along S_u x S_v (world units)")
    tolerance: FloatProperty(name="Tolerance", default=1e-3, min=1e-9, precision=6,
                             description="Largest allowed distance from the exact offset")
