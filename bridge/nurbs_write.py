"""Engine B-splines -> Blender NURBS objects, when Blender's knot modes can hold them exactly.

Blender keeps a knot *mode*, not knots (core.formats.blender_knots). A spline goes back to Blender
only
when each direction's knots equal, up to an affine map of the parameter, the vector of some
valid mode (uniform, endpoint, Bezier, cyclic with the wrapped points repeated); otherwise the
functions return None and the caller makes a mesh. The object's geometry is then the entity's
exactly (the parameter is only rescaled); the entity itself is not stored here (see
nurbs_read.store).

A SURFACE spline from `splines.new` has one row of points and no way to add rows from RNA;
extruding the row in edit mode (`bpy.ops.curve.extrude`) adds one row at a time, the new row
selected, which gives any nu x nv grid. The points are then set in one `foreach_set`
(set_points, which also makes Blender re-evaluate where foreach_set alone does not).
"""
import bpy
import numpy as np

from ..core.formats.blender_knots import fit_direction
from . import compat

DEFAULT_RESOLUTION = 4
MAX_RESOLUTION = 1024  # RNA range of resolution_u / resolution_v


def blender_modes(entity):
    """The Blender knot modes of each direction of a BSplineSurface / BSplineCurve, or None."""
    surface = isinstance(entity.knots, tuple)
    hom = entity.homogeneous()
    if not surface:
        found = fit_direction(entity.knots, entity.degree, hom, 0, curve_object=True)
        return None if found is None else [found[0]]
    modes = []
    for axis in (0, 1):
        found = fit_direction(entity.knots[axis], entity.degree[axis], hom, axis)
        if found is None:
            return None
        modes.append(found[0])
    return modes


def surface_object(entity, name=None, collection=None):
    """A new SURFACE object holding the BSplineSurface exactly, or None if Blender cannot."""
    modes = blender_modes(entity)
    if modes is None:
        return None
    mode_u, mode_v = modes
    obj = _new_object(name or entity.name, "SURFACE", collection)
    obj.data.splines.new("NURBS").points.add(mode_u.count - 1)
    _add_rows(obj, mode_v.count - 1)
    spline = obj.data.splines[0]
    co = _blender_points(entity)[:mode_u.count, :mode_v.count]
    # spline.points runs u fastest: index v * point_count_u + u.
    set_points(spline, co.transpose(1, 0, 2))
    _set_modes(spline, modes, _resolutions(entity))
    return obj


def curve_object(entity, name=None, collection=None):
    """A new CURVE object with one NURBS spline holding the BSplineCurve exactly, or None."""
    modes = blender_modes(entity)
    if modes is None:
        return None
    (mode,) = modes
    obj = _new_object(name or entity.name, "CURVE", collection)
    spline = obj.data.splines.new("NURBS")
    spline.points.add(mode.count - 1)
    set_points(spline, _blender_points(entity)[:mode.count])
    _set_modes(spline, modes, _resolutions(entity))
    return obj


def set_points(spline, co, field="co"):
    """Write every point of a NURBS / POLY spline at once: `co` (n, 4) homogeneous points
    (x, y, z, w) in Blender's point order (or (n,) values of another point field such as
    'radius'), then tag the curve datablock for re-evaluation (Blender 4.2's foreach_set does
    not: its evaluated mesh would keep the old points)."""
    spline.points.foreach_set(field, np.ascontiguousarray(co, dtype=float).ravel())
    compat.points_changed(spline.id_data)


def _new_object(name, kind, collection):
    """A new object with empty SURFACE or (3D) CURVE data, linked to collection or the scene."""
    data = bpy.data.curves.new(name, kind)
    if kind == "CURVE":
        data.dimensions = "3D"
    obj = bpy.data.objects.new(name, data)
    (collection or bpy.context.scene.collection).objects.link(obj)
    return obj


def _blender_points(spline):
    """Control points as Blender's co = (x, y, z, w): Euclidean points (2D: z = 0), weight."""
    points = spline.points
    co = np.zeros(points.shape[:-1] + (4,))
    co[..., :points.shape[-1]] = points
    co[..., 3] = 1.0 if spline.weights is None else spline.weights
    return co


def _add_rows(obj, rows):
    """Extrude the (selected) single row of obj's only spline `rows` times, in edit mode."""
    if rows <= 0:
        return
    for point in obj.data.splines[0].points:
        point.select = True
    view_layer = bpy.context.view_layer
    previous_active = view_layer.objects.active
    previous_selected = [o for o in view_layer.objects if o.select_get()]
    if bpy.context.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    for other in previous_selected:
        other.select_set(False)
    view_layer.objects.active = obj
    obj.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        for _ in range(rows):
            bpy.ops.curve.extrude(mode="TRANSLATION")
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")
        obj.select_set(False)
        for other in previous_selected:
            other.select_set(True)
        view_layer.objects.active = previous_active


def _set_modes(spline, modes, resolutions):
    """Flags first, orders last: Blender clamps the order against the point count on set."""
    for axis, mode, resolution in zip("uv", modes, resolutions):
        setattr(spline, f"use_cyclic_{axis}", mode.cyclic)
        setattr(spline, f"use_bezier_{axis}", mode.bezier)
        setattr(spline, f"use_endpoint_{axis}", mode.endpoint)
        setattr(spline, f"order_{axis}", mode.order)
        setattr(spline, f"resolution_{axis}", resolution)


def _resolutions(entity):
    """The resolutions nurbs_read recorded in meta["blender"], else Blender's default."""
    recorded = entity.meta.get("blender")
    resolutions = []
    for axis in "uv":
        direction = recorded.get(axis) if isinstance(recorded, dict) else None
        value = direction.get("resolution") if isinstance(direction, dict) else None
        valid = isinstance(value, int) and 1 <= value <= MAX_RESOLUTION
        resolutions.append(value if valid else DEFAULT_RESOLUTION)
    return tuple(resolutions)


def polyline_object(name, points, collection=None):
    """A new CURVE object with one POLY spline through `points` (n, 2 or 3)."""
    obj = _new_object(name, "CURVE", collection)
    spline = obj.data.splines.new("POLY")
    spline.points.add(len(points) - 1)
    co = np.zeros((len(points), 4))
    co[:, :points.shape[1]] = points
    co[:, 3] = 1.0
    set_points(spline, co)
    return obj
