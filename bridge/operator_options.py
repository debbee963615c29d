"""The options the operators take and the panel's settings store (ui/properties.py), in one
place both import: Blender property factories (bpy.props), enum items, the "automatic" values
with the notes the panel shows, and which options a method or a diagnostic takes.

Offset (operators/offset.py): the distance source, the tolerance and the exact method's grid
and quadratic spline; the preferences (ui/preferences.py) take the tolerance's factory too.
Paint Diagnostic (operators/paint.py): the diagnostics and the draft's and zebra's options.
Import CAD / Import JSON (operators/import_cad.py, import_json.py): how a trimmed face is made.
"""
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty, IntProperty,
                       IntVectorProperty)

from ..core.methods.bastl import quadratic_spline
from ..core.splines.bspline import DEFAULT_RELATIVE_TOLERANCE

# ---------------------------------------------------------------- Offset Surfaces

# (identifier, label, description): shared with the panel's settings (ui/properties.py).
DISTANCE_SOURCE_ITEMS = (
    ('CONSTANT', "Constant", "The same distance everywhere"),
    ('RAMP_U', "Ramp along U", "From Distance at the start of u to Distance End at its end"),
    ('RAMP_V', "Ramp along V", "From Distance at the start of v to Distance End at its end"),
    ('RADIUS', "Point Radius", "Distance times each control point's radius (scale the radii "
                               "in Edit Mode with Alt+S)"),
)


def distance_source_property():
    """The variable-distance choice, shared by the operator and the panel's settings."""
    return EnumProperty(name="Distance Source", items=DISTANCE_SOURCE_ITEMS, default='CONSTANT',
                        description="Constant distance, or one varying over the surface")


AUTO_TOLERANCE = 0.0  # the tolerance setting for none given: core.offset's rule (the batch's)
AUTO_TOLERANCE_NOTE = (f"Tolerance 0 = {DEFAULT_RELATIVE_TOLERANCE:g} of the bounding-box "
                       f"diagonal")


def tolerance_property(name="Tolerance", description="Largest allowed distance from the exact "
                                                     "offset (world units)", **options):
    """The tolerance, shared by the operator, the panel's settings and the preferences: a
    length, or AUTO_TOLERANCE (0) for the rule the batch applies when none is given."""
    # soft_min, not min: a negative value typed or set is kept, and refused by the operator
    # in the batch's words (core.offset.check_tolerance), not silently clamped to automatic
    return FloatProperty(name=name, soft_min=0.0, precision=6, **options,
                         description=f"{description} (0: {DEFAULT_RELATIVE_TOLERANCE:g} of the "
                                     f"bounding-box diagonal of the surfaces offset, as the "
                                     f"batch command without --tolerance)")


def distance_end_property():
    return FloatProperty(name="Distance End", default=2.0, unit='LENGTH',
                         description="Distance at the far end of a ramp (Distance is the near "
                                     "end)")


AUTO_GRID = (0, 0)  # the grid setting for none given: the exact method's default (the batch's)
AUTO_GRID_NOTE = "Grid 0 x 0 = the default, as the batch without --grid"


def grid_property(**options):
    """The exact method's criss-cross grid (m, n) of the quadratic spline, shared by the
    operator and the panel's settings: cells in u and v, or AUTO_GRID for the default the batch
    takes without --grid."""
    return IntVectorProperty(name="Grid", size=2, min=0, max=quadratic_spline.MAX_GRID,
                             default=AUTO_GRID, **options,
                             description="Exact: cells (m, n) of the quadratic spline's "
                                         "criss-cross grid in u and v, 4 triangles each; a "
                                         "finer grid follows the surface closer (0 x 0: the "
                                         "default, as the batch command without --grid)")


def keep_approximation_property():
    return BoolProperty(name="Keep Quadratic Spline", default=False,
                        description="Exact: also make the quadratic spline whose triangles "
                                    "were offset, one mesh '<surface>.quadratic' per surface "
                                    "(they approximate the surface; they are not offsets)")


def method_option_names(method):
    """The options a method takes beyond distance and tolerance (what the panel shows for it,
    as it shows each diagnostic's: option_names below)."""
    return ("grid", "keep_approximation") if method == 'EXACT' else ()


# ---------------------------------------------------------------- Paint Diagnostic

# (identifier, label, description): the diagnostics of docs/DESIGN.md's attribute table.
DIAGNOSTIC_ITEMS = (
    ('CURVATURE', "Curvature",
     "Gaussian, mean and principal curvatures (oi_gauss, oi_mean, oi_kmin, oi_kmax)"),
    ('CUSP', "Cusp", "d * kappa on the offset side, >= 1 where the offset folds (oi_cusp)"),
    ('OFFSET_ERROR', "Offset Error",
     "Distance of the approximated offset from the exact one (oi_offset_error)"),
    ('CREASE', "Crease",
     "Angle between the normals of two surfaces along a common boundary (oi_crease_deg)"),
    ('GAP', "Gap", "Distance between two surfaces along a common boundary (oi_gap)"),
    ('ZEBRA', "Zebra", "Zebra stripes of reflected parallel lines, for continuity"),
    ('DRAFT', "Draft", "Angle of the normal against the pull direction"),
)


def pull_direction_property():
    """The draft diagnostic's pull direction, shared by the operator and the panel settings
    (as the zebra options below)."""
    return FloatVectorProperty(name="Pull Direction", size=3, default=(0.0, 0.0, 1.0),
                               subtype='DIRECTION',
                               description="Draft: the direction the part is pulled")


def stripe_count_property():
    return IntProperty(name="Stripes", default=12, min=1, max=200,
                       description="Zebra: light stripes around the stripe direction")


def stripes_follow_view_property():
    return BoolProperty(
        name="Stripes Follow View", default=True,
        description="Zebra: light lines in the view's picture plane, inclined from its vertical, "
                    "so the stripes cross ring-shaped joins and kink where they are only G1 "
                    "(off: lines along Stripe Direction)")


def stripe_direction_property():
    return FloatVectorProperty(name="Stripe Direction", size=3, default=(0.0, 0.0, 1.0),
                               subtype='DIRECTION',
                               description="Zebra: direction of the parallel lines when they "
                                           "do not follow the view")


def option_names(diagnostic, stripes_follow_view=True):
    """The options a diagnostic takes beyond its distance (what the panel shows for it)."""
    if diagnostic == 'DRAFT':
        return ("pull_direction",)
    if diagnostic == 'ZEBRA':
        return ("stripe_count", "stripes_follow_view") + (
            () if stripes_follow_view else ("stripe_direction",))
    return ()


# ---------------------------------------------------------------- Import CAD / Import JSON

# how a trimmed surface becomes an object (bridge.entity_objects.builder's trimmed_as)
TRIMMED_AS_ITEMS = (
    ('MESH', "Mesh (shows the trims)", "A mesh of the trimmed region alone, cut along the trim "
                                       "curves; the exact surface and trims stored on it"),
    ('NURBS', "NURBS (editable, untrimmed)", "A NURBS surface object where Blender can hold it: "
                                             "editable, but shown untrimmed (Blender's NURBS "
                                             "has no trims; they stay in the stored data)"),
)


def trimmed_as_property():
    """How an import makes a trimmed face, shared by Import CAD and Import JSON."""
    return EnumProperty(name="Trimmed Faces", items=TRIMMED_AS_ITEMS, default='MESH',
                        description="Show a trimmed face as a mesh of its trimmed region, or "
                                    "keep an editable NURBS surface shown untrimmed")
