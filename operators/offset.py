"""Offset the selected converted surfaces with one of the methods of core/offset.py.

The exact data of the selected objects (stored by Convert / Import / an earlier offset, or a
NURBS object's own splines read as they are: bridge.nurbs_read.exact_entities) is offset;
each result becomes a new mesh object with its exact data, named after its source, next to it;
the sources are never changed. The tolerance and the figures the method measured (certified bound,
gap, crease)
are reported and kept as the panel's last result (bridge.last_result.keep_result).

EXACT (Bastl et al.) makes ONE object per source surface, "<surface>.offset": its offset
pieces (rational triangular patches, up to a few per triangle of the quadratic spline) as one
mesh, `oi_patch` = the piece's index, every piece's exact data stored on it
(bridge.result_groups). The spline's triangles are what is offset, not offsets: they are
counted in the result (offset_pieces, approximation_triangles, grid) and get no object unless
`keep_approximation` asks for one "<surface>.quadratic" per surface (the mesh Exact Offset
Patches makes, of the very triangles offset). `grid` is the spline's criss-cross grid, 0 x 0
for the default the batch takes without --grid.

Variable distance (Elber & Cohen Sec. 3): `distance_source` RAMP_U / RAMP_V runs the distance
linearly from `distance` to `distance_end` along u / v of each surface, RADIUS multiplies
`distance` by the control points' radii (bridge/distance_fields.py). Each entity gets its own
field, so the method is called once per entity then.
"""
import bpy
from bpy.props import EnumProperty, FloatProperty

from ..bridge import distance_fields, entity_objects, nurbs_read, result_groups
from ..bridge.last_result import keep_result
from ..bridge.operator_options import (AUTO_GRID, AUTO_TOLERANCE, distance_end_property,
                                       distance_source_property, grid_property,
                                       keep_approximation_property, tolerance_property)
from ..core import methods, offset
from ..core.errors import InputError
from .common import ObjectModeOnly, Progress, reconvert_changed

APPROXIMATION_RESOLUTION = 8  # mesh steps per triangle edge of a kept quadratic spline
# (operators.exact_patches.TRIANGLE_RESOLUTION: the same mesh as Exact Offset Patches makes)


def core_tolerance(tolerance):
    """The tolerance core.offset.offset takes for a tolerance setting: None for AUTO_TOLERANCE
    (the method applies its default relative to the model and records it in meta)."""
    return None if tolerance == AUTO_TOLERANCE else float(tolerance)


def core_grid(grid):
    """The grid core.offset.offset takes for a grid setting: None for AUTO_GRID; InputError
    for a grid with one count 0."""
    m, n = (int(x) for x in grid)
    if (m, n) == AUTO_GRID:
        return None
    if m < 1 or n < 1:
        raise InputError(f"grid {m} x {n}: give both cell counts (at least 1), or 0 x 0 for "
                         f"the default")
    return m, n


RESULT_FIGURES = ("tolerance", *offset.SUMMARY_KEYS)  # the meta the last result shows
GROUP_FIGURES = (result_groups.PIECES, result_groups.TRIANGLES, "grid")  # exact objects


def result_figures(group):
    """{figure: value} of an offset object (a result_groups.Group) for the last result: the
    exact method's counts of pieces and of the spline's triangles first, then the tolerance it
    was made to and the figures its method measured."""
    meta = group.meta
    return {key: meta[key] for key in GROUP_FIGURES + RESULT_FIGURES if key in meta}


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

    method: EnumProperty(name="Method", items=methods.ENUM_ITEMS, default='ELBER')
    distance: FloatProperty(name="Distance", default=1.0, unit='LENGTH',
                            description="Signed offset distance along S_u x S_v (world units)")
    tolerance: tolerance_property(default=AUTO_TOLERANCE)
    distance_source: distance_source_property()
    distance_end: distance_end_property()
    grid: grid_property()
    keep_approximation: keep_approximation_property()

    def execute(self, context):
        try:
            sources = selected_sources(context)
            if not sources:
                raise InputError("select NURBS surfaces or curves (or imported or offset "
                                 "objects) first: the selection carries no exact spline data")
            self.check_lengths([e for _, group in sources for e in group])
            grid = core_grid(self.grid) if self.method == 'EXACT' else None
            with Progress(context) as progress:
                results = self.offset_sources(sources, grid, progress.update)
            groups = result_groups.groups(results)
            plans = [(g, g.entities, self.builder(g)) for g in groups]
            if self.keep_approximation:
                spline_plans = [(g, g.triangles, entity_objects.pieces_builder(
                    f"{'+'.join(g.meta['source'])}.quadratic", g.triangles,
                    APPROXIMATION_RESOLUTION)) for g in groups if g.triangles]
            else:
                spline_plans = []
        except InputError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        reconvert_changed(self, [obj for obj, _ in sources])
        made, kept = (self.create(p) for p in (plans, spline_plans))
        entity_objects.select_only(context, list(made.values()))
        records = []
        for group in groups:
            figures = result_figures(group)
            if id(group) in kept:
                figures = {**figures, "approximation": kept[id(group)].name}
            records.append((group.name, figures))
        keep_result(self, context, records)
        return {'FINISHED'}

    def check_lengths(self, entities):
        """The batch's rule (core.offset's checks), before any work: the distance (and a
        ramp's end) not absurd for the selection, the tolerance automatic or positive."""
        offset.check_distance_scale(entities, self.distance)
        if self.distance_source.startswith('RAMP'):
            offset.check_distance_scale(entities, self.distance_end, "distance end")
        offset.check_tolerance(core_tolerance(self.tolerance))

    @staticmethod
    def create(plans):
        """{id(group): its object} of the planned [(group, entities, build)] (a build None
        makes no object)."""
        plans = [p for p in plans if p[2] is not None]
        objects = entity_objects.create([(entities, build) for _, entities, build in plans])
        return {id(group): obj for (group, _, _), obj in zip(plans, objects)}

    @staticmethod
    def builder(group):
        """The function making the group's object: the exact method's pieces of one surface
        as one mesh (oi_patch per piece), any other result as entity_objects.builder makes it
        (a mesh; None for an entity without geometry, which gets no object)."""
        if group.exact:
            return entity_objects.pieces_builder(group.name, group.entities)
        return entity_objects.builder(group.entities[0], exact_nurbs=False)

    def distance_field(self, obj, entity):
        """The ScalarSpline for `distance_source` on this entity (None: constant)."""
        if self.distance_source == 'CONSTANT':
            return None
        if self.distance_source == 'RADIUS':
            return distance_fields.from_radius(obj, entity, self.distance)
        direction = self.distance_source[-1]  # RAMP_U / RAMP_V
        return distance_fields.ramp(entity, direction, self.distance, self.distance_end)

    def offset_sources(self, sources, grid, progress):
        """core.offset.offset on every entity: all at once with a constant distance, one
        entity at a time with its own distance field otherwise."""
        method, tolerance = self.method.lower(), core_tolerance(self.tolerance)
        entities = [(obj, entity) for obj, group in sources for entity in group]
        if self.distance_source == 'CONSTANT':
            return offset.offset([e for _, e in entities], method, self.distance, tolerance,
                                 grid=grid, progress=progress)
        results = []
        for index, (obj, entity) in enumerate(entities):
            def part(fraction, message=None, index=index):
                progress((index + fraction) / len(entities), message)
            results += offset.offset([entity], method, self.distance, tolerance,
                                     distance_field=self.distance_field(obj, entity),
                                     grid=grid, progress=part)
        return results
