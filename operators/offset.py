"""Offset the selected converted surfaces with one of the methods of core/offset.py.

The exact data of the selected objects (stored by Convert / Import / an earlier offset, or a
NURBS object's own splines read as they are: bridge.nurbs_read.exact_entities) is offset;
each result becomes a new mesh object with its exact data, named after its source, next to it;
the sources are never changed. The tolerance and the figures the method measured (certified bound, gap, crease)
are reported and kept as the panel's last result (common.keep_result).

Variable distance (Elber & Cohen Sec. 3): `distance_source` RAMP_U / RAMP_V runs the distance
linearly from `distance` to `distance_end` along u / v of each surface, RADIUS multiplies
`distance` by the control points' radii (bridge/distance_fields.py). Each entity gets its own
field, so the method is called once per entity then.
"""
import bpy
from bpy.props import EnumProperty, FloatProperty

from ..bridge import distance_fields, entity_objects, nurbs_read
from ..core import offset
from ..core.elber import DEFAULT_RELATIVE_TOLERANCE
from ..core.errors import InputError
from .common import ObjectModeOnly, Progress, keep_result

# (identifier, label, description): shared with the panel's settings (ui/properties.py).
METHOD_ITEMS = (
    ('ELBER', "Elber-Cohen", "Spline approximation with a certified global error bound"),
    ('PAIR', "G1 Pair", "Two G1-joined surfaces offset with no gap and no crease (Satoh et al.)"),
    ('EXACT', "Exact Rational", "Exact rational offset of quadratic triangular patches (Bastl et al.)"),
    ('FAROUKI', "Farouki", "Baseline: Farouki's offset approximation"),
    ('HOSCHEK', "Hoschek", "Baseline: Hoschek's least-squares offset approximation"),
    ('INDEPENDENT', "Independent", "Baseline: each surface offset on its own, gaps and creases allowed"),
)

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
    return FloatProperty(name=name, min=0.0, precision=6, **options,
                         description=f"{description} (0: {DEFAULT_RELATIVE_TOLERANCE:g} of the "
                                     f"bounding-box diagonal of the surfaces offset, as the "
                                     f"batch command without --tolerance)")


def core_tolerance(tolerance):
    """The tolerance core.offset.offset takes for a tolerance setting: None for AUTO_TOLERANCE
    (the method applies its default relative to the model and records it in meta)."""
    return None if tolerance == AUTO_TOLERANCE else float(tolerance)


def distance_end_property():
    return FloatProperty(name="Distance End", default=2.0, unit='LENGTH',
                         description="Distance at the far end of a ramp (Distance is the near "
                                     "end)")


RESULT_FIGURES = ("tolerance", *offset.SUMMARY_KEYS)  # the meta the last result shows


def result_figures(entity):
    """{figure: value} of an offset result for the last result (the tolerance it was made to,
    the figures its method measured)."""
    return {key: entity.meta[key] for key in RESULT_FIGURES if key in entity.meta}


def selected_sources(context):
    """[(object, entities)] of the selected objects that carry exact data
    (nurbs_read.exact_entities: a NURBS object not converted yet is read as it is), by name."""
    sources = []
    for obj in sorted(context.selected_objects, key=lambda o: o.name):
        entities = nurbs_read.exact_entities(obj)
        if entities:
            sources.append((obj, entities))
    return sources


class OFFSET_INSPECTOR_OT_offset(ObjectModeOnly, bpy.types.Operator):
    """Offset the selected surfaces by a distance with the chosen method"""
    bl_idname = "offset_inspector.offset"
    bl_label = "Offset Surfaces"
    bl_options = {'REGISTER', 'UNDO'}

    method: EnumProperty(name="Method", items=METHOD_ITEMS, default='ELBER')
    distance: FloatProperty(name="Distance", default=1.0, unit='LENGTH',
                            description="Signed offset distance along S_u x S_v (world units)")
    tolerance: tolerance_property(default=AUTO_TOLERANCE)
    distance_source: distance_source_property()
    distance_end: distance_end_property()

    def execute(self, context):
        try:
            sources = selected_sources(context)
            if not sources:
                raise InputError("select NURBS surfaces or curves (or imported or offset "
                                 "objects) first: the selection carries no exact spline data")
            with Progress(context) as progress:
                results = self.offset_sources(sources, progress.update)
            plans = [(r, entity_objects.builder(r, exact_nurbs=False)) for r in results]
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        created = entity_objects.create([(r, build) for r, build in plans if build is not None])
        entity_objects.select_only(context, created)
        keep_result(self, context, [(r.name, result_figures(r)) for r in results])
        return {'FINISHED'}

    def distance_field(self, obj, entity):
        """The ScalarSpline for `distance_source` on this entity (None: constant)."""
        if self.distance_source == 'CONSTANT':
            return None
        if self.distance_source == 'RADIUS':
            return distance_fields.from_radius(obj, entity, self.distance)
        direction = self.distance_source[-1]  # RAMP_U / RAMP_V
        return distance_fields.ramp(entity, direction, self.distance, self.distance_end)

    def offset_sources(self, sources, progress):
        """core.offset.offset on every entity: all at once with a constant distance, one
        entity at a time with its own distance field otherwise."""
        method, tolerance = self.method.lower(), core_tolerance(self.tolerance)
        entities = [(obj, entity) for obj, group in sources for entity in group]
        if self.distance_source == 'CONSTANT':
            return offset.offset([e for _, e in entities], method, self.distance, tolerance,
                                 progress=progress)
        results = []
        for index, (obj, entity) in enumerate(entities):
            def part(fraction, message=None, index=index):
                progress((index + fraction) / len(entities), message)
            results += offset.offset([entity], method, self.distance, tolerance,
                                     distance_field=self.distance_field(obj, entity),
                                     progress=part)
        return results
