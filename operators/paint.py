"""Paint a diagnostic onto the selected meshes as oi_* attributes (not available yet)."""
import bpy
from bpy.props import EnumProperty, FloatProperty

from .unavailable import UnavailableOperator

# (identifier, label, description): the diagnostics of DESIGN.md's attribute table.
DIAGNOSTIC_ITEMS = (
    ('CURVATURE', "Curvature", "Gaussian, mean and principal curvatures (oi_gauss, oi_mean, oi_kmin, oi_kmax)"),
    ('CUSP', "Cusp", "d * kappa on the offset side, >= 1 where the offset folds (oi_cusp)"),
    ('OFFSET_ERROR', "Offset Error", "Distance of the approximated offset from the exact one (oi_offset_error)"),
    ('CREASE', "Crease", "Angle between the normals of two surfaces along a common boundary (oi_crease_deg)"),
    ('GAP', "Gap", "Distance between two surfaces along a common boundary (oi_gap)"),
    ('ZEBRA', "Zebra", "Zebra stripes of reflected parallel lines, for continuity"),
    ('DRAFT', "Draft", "Angle of the normal against the pull direction"),
)


class OFFSET_INSPECTOR_OT_paint(UnavailableOperator, bpy.types.Operator):
    """Paint a diagnostic of the selected surfaces onto their meshes"""
    bl_idname = "offset_inspector.paint"
    bl_label = "Paint Diagnostic"
    bl_options = {'REGISTER', 'UNDO'}

    diagnostic: EnumProperty(name="Diagnostic", items=DIAGNOSTIC_ITEMS, default='CURVATURE')
    distance: FloatProperty(name="Distance", default=1.0, unit='LENGTH',
                            description="Offset distance the diagnostic refers to (world units)")
