"""Circles and surfaces of revolution as exact rational B-splines: the one construction of
every analytic surface a CAD reader meets (The NURBS Book, Piegl & Tiller, 2nd ed.).

`unit_arc` is A7.1 "MakeNurbsCircle" on the unit circle: an arc of sweep <= 2 pi in
n = ceil(sweep / 90 degrees) rational quadratic pieces, each of half-angle h = sweep / (2 n),
its middle control point where the end tangents meet (at 1 / cos h from the centre) with the
weight cos h (Eq. 7.33), double interior knots. `arc` places it in 3-D (centre, x and y axes,
radius); `revolve` is A8.1 "MakeRevolvedSurf": every control point P_j of a rational
generatrix is carried round the axis on the arc of its own circle (centre O_j its projection
on the axis, radius |P_j - O_j|), weights w_ij = w_arc_i * w_j; u runs along the arc, v along
the generatrix. Knots in u are the angles themselves at the pieces' ends ([start, start +
sweep]), so a piece's ends and middle are where the angle and the parameter agree.

A rational arc is not parameterised by its angle: within a piece, tan(theta / 2) =
tan(h / 2) (2 t - 1) (theta the angle from the piece's middle, t in [0, 1] across the piece:
the quadratic's stereographic parameterisation, Sec. 7.3 with equal end weights), monotone;
`angle_parameter` and `parameter_angle` are this map and its inverse, exact to rounding, and
`angle_parameter_rate` its derivative. `cylinder`, `cone`, `sphere` and `torus` are the
revolutions of a line or an arc (the generatrix at the angle 0, along x; ISO 10303-42's
parameterisations: u the angle round the axis, v the height / latitude / minor angle, S_u x S_v
pointing away from the axis); `plane_patch` is the bilinear patch of a rectangle of a plane
(degree (1, 1): its parameters are the plane's own coordinates).
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from .bspline import BSplineCurve, BSplineSurface
from .types import ArrayLike, Interval, Knots, Points, Values, Weights

QUARTER = np.pi / 2
FULL_TURN = 2 * np.pi
SWEEP_SLACK = 1e-12  # a sweep this far (relative) above a multiple of 90 degrees needs no
# extra piece; above a full turn by this much is refused


def arc_pieces(sweep: float) -> int:
    """A7.1's number of pieces: 1 for a sweep up to 90 degrees, 2 up to 180, 3 up to 270, else 4
    (InputError for a sweep that is not in (0, 2 pi])."""
    sweep = float(sweep)
    if not 0.0 < sweep <= FULL_TURN * (1 + SWEEP_SLACK):
        raise InputError(f"an arc's sweep must be in (0, 2 pi], got {sweep!r}")
    return max(1, min(4, int(np.ceil(sweep / QUARTER - SWEEP_SLACK))))


def unit_arc(start: float, sweep: float) -> tuple[Knots, Points, Weights]:
    """(knots, control points (2 n + 1, 2), weights) of the unit circle's arc from `start`
    counter-clockwise by `sweep` (A7.1): even points on the circle, odd ones at 1 / cos h on the
    pieces' bisectors with the weight cos h; knots start + 2 h k, the interior ones double."""
    pieces = arc_pieces(sweep)
    half = sweep / (2 * pieces)
    index = np.arange(2 * pieces + 1)
    middle = index % 2 == 1
    angles = start + index * half
    points = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    points[middle] /= np.cos(half)
    weights = np.where(middle, np.cos(half), 1.0)
    joins = start + 2 * half * np.arange(pieces + 1)
    joins[-1] = start + sweep  # the end exactly
    knots = np.concatenate([[joins[0]] * 3, np.repeat(joins[1:-1], 2), [joins[-1]] * 3])
    return knots, points, weights


def arc(centre: ArrayLike, x_axis: ArrayLike, y_axis: ArrayLike, radius: float, start: float,
        sweep: float, name: str = "arc") -> BSplineCurve:
    """The circular arc centre + radius (cos a x_axis + sin a y_axis), a from `start` by `sweep`
    (x_axis, y_axis orthonormal; points of their dimension), as an exact rational quadratic
    B-spline (A7.1, `unit_arc`); its parameter at the pieces' ends is the angle. Other axes
    give the affine image of the arc, exactly (an ellipse: semi-axes as the axes' lengths)."""
    knots, unit, weights = unit_arc(start, sweep)
    axes = np.stack([np.asarray(x_axis, dtype=float), np.asarray(y_axis, dtype=float)])
    points = np.asarray(centre, dtype=float) + radius * unit @ axes
    return BSplineCurve(2, knots, points, weights, name)


def revolve(generatrix: BSplineCurve, axis_point: ArrayLike, axis_direction: ArrayLike,
            sweep: float, start: float = 0.0, name: str = "revolution") -> BSplineSurface:
    """The surface the 3-D generatrix sweeps turning about the axis (through axis_point, along
    axis_direction, right-handed) from the angle `start` by `sweep` (A8.1 "MakeRevolvedSurf",
    the generatrix itself at the angle 0): u the angle's arc (knots in [start, start + sweep]),
    v the generatrix's own parameter. A control point on the axis stays there (a pole)."""
    axis = np.asarray(axis_direction, dtype=float)
    length = float(np.linalg.norm(axis))
    if not length > 0:
        raise InputError(f"{name}: the axis of revolution has no direction")
    axis = axis / length
    knots, unit, arc_weights = unit_arc(start, sweep)
    relative = generatrix.points - np.asarray(axis_point, dtype=float)
    centres = np.asarray(axis_point, dtype=float) + np.outer(relative @ axis, axis)  # O_j
    radial = generatrix.points - centres  # X_j (length r_j)
    tangential = np.cross(axis, radial)  # Y_j = T x X_j (length r_j)
    points = (centres[None] + unit[:, 0, None, None] * radial[None]
              + unit[:, 1, None, None] * tangential[None])
    weights = arc_weights[:, None] * (np.ones(generatrix.count) if generatrix.weights is None
                                      else generatrix.weights)[None]
    return BSplineSurface((2, generatrix.degree), (knots, generatrix.knots), points, weights,
                          name)


def _piece(values: Values, start: float, sweep: float) -> tuple[Values, Values, float]:
    """(piece index k, offset from the piece's start, half-angle h) of values in [start,
    start + sweep] (the pieces of `unit_arc`; values beyond the ends go to the end pieces)."""
    pieces = arc_pieces(sweep)
    half = sweep / (2 * pieces)
    local = np.asarray(values, dtype=float) - start
    k = np.clip(np.floor(local / (2 * half)), 0, pieces - 1)
    return k, local - 2 * half * k, half


def angle_parameter(angles: ArrayLike, start: float, sweep: float) -> Values:
    """The arc's parameter (of `unit_arc` / `arc` / `revolve`'s u) at each angle: in the piece
    k, t = (1 + tan(theta / 2) / tan(h / 2)) / 2 with theta the angle from its middle
    (NURBS Book Sec. 7.3, the rational quadratic with end weights 1 and middle cos h)."""
    k, offset, half = _piece(angles, start, sweep)
    t = 0.5 * (1.0 + np.tan(0.5 * (offset - half)) / np.tan(0.5 * half))
    return start + 2 * half * (k + t)


def parameter_angle(parameters: ArrayLike, start: float, sweep: float) -> Values:
    """The angle at each parameter of the arc: the inverse of `angle_parameter`,
    theta = 2 atan(tan(h / 2) (2 t - 1)) from the piece's middle."""
    k, offset, half = _piece(parameters, start, sweep)
    t = offset / (2 * half)
    return start + 2 * half * k + half + 2 * np.arctan(np.tan(0.5 * half) * (2 * t - 1))


def angle_parameter_rate(angles: ArrayLike, start: float, sweep: float) -> Values:
    """d parameter / d angle of `angle_parameter`: h / (2 tan(h / 2) cos^2(theta / 2))."""
    _, offset, half = _piece(angles, start, sweep)
    return half / (2 * np.tan(0.5 * half) * np.cos(0.5 * (offset - half)) ** 2)


def line(start: ArrayLike, end: ArrayLike, domain: Interval = (0.0, 1.0),
         name: str = "line") -> BSplineCurve:
    """The segment from start to end as a degree-1 B-spline on `domain` (its parameter affine in
    the length)."""
    a, b = (float(x) for x in domain)
    return BSplineCurve(1, [a, a, b, b], np.array([start, end], dtype=float), name=name)


def _frame(axis: ArrayLike, x_direction: ArrayLike) -> tuple[Points, Points, Points]:
    """(x, y, z): z the unit axis, x the unit part of x_direction across it, y = z x x
    (ISO 10303-42's axis2_placement_3d)."""
    z = np.asarray(axis, dtype=float)
    z = z / np.linalg.norm(z)
    x = np.asarray(x_direction, dtype=float)
    x = x - np.dot(x, z) * z
    norm = float(np.linalg.norm(x))
    if not norm > 0:
        raise InputError("a placement's reference direction is parallel to its axis")
    x = x / norm
    return x, np.cross(z, x), z


def cylinder(origin: ArrayLike, axis: ArrayLike, x_direction: ArrayLike, radius: float,
             angles: Interval, heights: Interval, name: str = "cylinder") -> BSplineSurface:
    """origin + radius (cos u x + sin u y) + v z for u in `angles`, v in `heights`: the line at
    u = 0 revolved (its v the height itself)."""
    return cone(origin, axis, x_direction, radius, 0.0, angles, heights, name)


def cone(origin: ArrayLike, axis: ArrayLike, x_direction: ArrayLike, radius: float,
         semi_angle: float, angles: Interval, heights: Interval,
         name: str = "cone") -> BSplineSurface:
    """origin + (radius + v tan(semi_angle)) (cos u x + sin u y) + v z (ISO 10303-42's
    conical_surface: v the height along the axis): the line at u = 0 revolved."""
    x, y, z = _frame(axis, x_direction)
    origin = np.asarray(origin, dtype=float)
    (u0, u1), (v0, v1) = angles, heights
    ends = [origin + (radius + v * np.tan(semi_angle)) * x + v * z for v in (v0, v1)]
    return revolve(line(*ends, (v0, v1)), origin, z, u1 - u0, u0, name)


def sphere(origin: ArrayLike, axis: ArrayLike, x_direction: ArrayLike, radius: float,
           angles: Interval, latitudes: Interval, name: str = "sphere") -> BSplineSurface:
    """origin + radius (cos v (cos u x + sin u y) + sin v z), v the latitude in [-pi/2, pi/2]:
    the meridian arc at u = 0 revolved."""
    x, y, z = _frame(axis, x_direction)
    (u0, u1), (v0, v1) = angles, latitudes
    meridian = arc(origin, x, z, radius, v0, v1 - v0, f"{name}.meridian")
    return revolve(meridian, origin, z, u1 - u0, u0, name)


def torus(origin: ArrayLike, axis: ArrayLike, x_direction: ArrayLike, major_radius: float,
          minor_radius: float, angles: Interval, minor_angles: Interval,
          name: str = "torus") -> BSplineSurface:
    """origin + (R + r cos v) (cos u x + sin u y) + r sin v z: the minor circle's arc at u = 0
    revolved."""
    x, y, z = _frame(axis, x_direction)
    (u0, u1), (v0, v1) = angles, minor_angles
    section = arc(np.asarray(origin, dtype=float) + major_radius * x, x, z, minor_radius, v0,
                  v1 - v0, f"{name}.section")
    return revolve(section, origin, z, u1 - u0, u0, name)


def plane_patch(origin: ArrayLike, x_direction: ArrayLike, y_direction: ArrayLike,
                us: Interval, vs: Interval, name: str = "plane") -> BSplineSurface:
    """origin + u x + v y on the rectangle us x vs (x, y the plane's axes): a bilinear patch
    whose parameters are the plane's coordinates, so S_u x S_v = x x y."""
    origin = np.asarray(origin, dtype=float)
    x, y = (np.asarray(d, dtype=float) for d in (x_direction, y_direction))
    (u0, u1), (v0, v1) = us, vs
    points = np.array([[origin + u * x + v * y for v in (v0, v1)] for u in (u0, u1)])
    return BSplineSurface((1, 1), ([u0, u0, u1, u1], [v0, v0, v1, v1]), points, None, name)
