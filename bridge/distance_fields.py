"""Variable offset distances on an entity's parameter domain (Elber & Cohen, Section 3).

A distance field is an exchange.ScalarSpline d(u, v) (surfaces) or d(t) (curves) on the
entity's own domain, which the offset methods take as `distance_field`:

- `ramp(entity, 'U' | 'V', d0, d1)`: linear from d0 at the start of u (or v) to d1 at its end,
  constant across: a degree-1 scalar B-spline, exact.
- `from_radius(obj, entity, distance)`: the `radius` of each control point of the Blender
  spline the entity was converted from (an artist scales them in Edit Mode, Alt+S), times
  `distance`, as a scalar B-spline with the entity's own degree and knots: d = sum of
  N_i(u) N_j(v) radius_ij distance. Cyclic directions are unwrapped exactly as
  bridge/nurbs_read.py unwraps the points (core.formats.blender_knots.KnotMode.wrap_indices).

Only `from_radius` needs bpy objects; everything here is plain numpy otherwise.
"""
import numpy as np

from ..core.formats.blender_knots import KnotMode
from ..core.splines.bspline import BSplineCurve, BSplineSurface
from ..core.errors import InputError
from ..core.formats.exchange import ScalarSpline

DIRECTIONS = ("U", "V")


def ramp(entity, direction, d0, d1):
    """d running linearly from d0 to d1 along u ('U') or v ('V') of the entity's domain."""
    if direction not in DIRECTIONS:
        raise InputError(f"{entity.name}: a ramp runs along 'U' or 'V', got {direction!r}")
    name = f"{entity.name}.ramp_{direction.lower()}"
    if isinstance(entity, BSplineCurve):
        if direction != "U":
            raise InputError(f"{entity.name}: a curve has one parameter: ramp along U only")
        a, b = entity.domain
        return ScalarSpline(1, [a, a, b, b], [float(d0), float(d1)], name=name)
    if not isinstance(entity, BSplineSurface):
        raise InputError(f"{entity.name}: a distance ramp needs a B-spline surface or curve")
    (u0, u1), (v0, v1) = entity.domain
    values = np.array([[d0, d0], [d1, d1]], dtype=float)
    if direction == "V":
        values = values.T
    return ScalarSpline((1, 1), ([u0, u0, u1, u1], [v0, v0, v1, v1]), values, name=name)


def spline_of(obj, entity):
    """The spline of `obj` the entity was converted from (by bridge/nurbs_read's naming:
    `<object>` for a one-spline object, `<object>.<index>` otherwise)."""
    splines = list(obj.data.splines) if obj.type in ("SURFACE", "CURVE") else []
    index = None
    if entity.name == obj.name and len(splines) == 1:
        index = 0
    elif entity.name.startswith(f"{obj.name}.") and entity.name[len(obj.name) + 1:].isdigit():
        index = int(entity.name[len(obj.name) + 1:])
    if index is None or index >= len(splines):
        raise InputError(f"{entity.name}: no spline of {obj.name} matches it: a radius "
                         "distance needs the object the entity was converted from")
    spline = splines[index]
    if spline.type != "NURBS":
        raise InputError(f"{entity.name}: radius distances need a NURBS spline, "
                         f"{obj.name} spline {index} is {spline.type}")
    return spline


def _modes(obj, spline):
    count_v = spline.point_count_v if obj.type == "SURFACE" else 1
    modes = [KnotMode(spline.point_count_u, spline.order_u, spline.use_endpoint_u,
                      spline.use_bezier_u, spline.use_cyclic_u)]
    if count_v > 1:
        modes.append(KnotMode(count_v, spline.order_v, spline.use_endpoint_v,
                              spline.use_bezier_v, spline.use_cyclic_v))
    return modes


def radius_grid(obj, spline):
    """The points' radii as Blender stores them, (count_u, count_v) (u fastest in
    spline.points: index v * count_u + u)."""
    radii = np.zeros(len(spline.points))
    spline.points.foreach_get("radius", radii)
    return radii.reshape(-1, spline.point_count_u).T


def from_radius(obj, entity, distance=1.0):
    """d = distance * radius, the radii of the control points of the entity's spline, as a
    scalar B-spline with the entity's degree and knots (cyclic directions unwrapped)."""
    spline = spline_of(obj, entity)
    modes = _modes(obj, spline)
    grid = radius_grid(obj, spline)
    if not np.any(grid):
        raise InputError(f"{entity.name}: every control point of {obj.name} has radius 0 (as "
                         "Blender's primitives are made): scale the radii in Edit Mode "
                         "(Alt+S) first")
    name = f"{entity.name}.radius"
    if isinstance(entity, BSplineSurface) and len(modes) == 2:
        wrap = [mode.wrap_indices() for mode in modes]
        values, degree, knots = grid[np.ix_(*wrap)], entity.degree, entity.knots
    elif isinstance(entity, BSplineCurve) and len(modes) == 1:
        values, degree, knots = grid[modes[0].wrap_indices(), 0], entity.degree, entity.knots
    else:
        raise InputError(f"{entity.name}: the entity and {obj.name}'s spline differ in kind "
                         "(curve / surface): convert the object again")
    expected = entity.points.shape[:values.ndim]
    own_knots = knots if values.ndim == 2 else (knots,)
    if values.shape != expected or not all(
            len(mode.knots()) == len(k) and np.array_equal(mode.knots(), k)
            for mode, k in zip(modes, own_knots)):
        raise InputError(f"{entity.name}: {obj.name}'s spline ({values.shape} control points) "
                         f"no longer matches the entity ({expected}): convert the object again")
    return ScalarSpline(degree, knots, float(distance) * values, name=name,
                        meta={"source": [obj.name], "distance": float(distance)})
