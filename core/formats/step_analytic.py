"""STEP's analytic faces (ISO 10303-42: PLANE, CYLINDRICAL_SURFACE, CONICAL_SURFACE,
SPHERICAL_SURFACE, TOROIDAL_SURFACE on an AXIS2_PLACEMENT_3D) as exact rational NURBS, with
their bounds as trims: the analytic part of formats.step's reader (step.read calls
`face_surface` for a face whose surface `converts`).

The surfaces (splines.revolution, NURBS Book A7.1 / A8.1), in ISO 10303-42's parameters: a
plane C + u x + v y; a cylinder C + R e(u) + v z; a cone C + (R + v tan a) e(u) + v z (v the
height); a sphere C + R (cos v e(u) + sin v z); a torus C + (R + r cos v) e(u) + r sin v z, with
e(u) = cos u x + sin u y. The NURBS covers the box of the face's bounds in those parameters (a
plane: the rectangle bounding them in its own axes), S_u x S_v along sigma_u x sigma_v (away
from the axis; x x y on a plane), so step.read's same_sense handling applies as to B-spline
faces. Angles are in the file's plane angle unit (`angle_unit`: radians, or degrees as a
CONVERSION_BASED_UNIT), the cone's semi-angle and the pcurves' angle coordinates alike.

Bounds: a plane's are its edges' 3-D curves mapped exactly into its coordinates ((P - C) . x,
(P - C) . y: an affine map, so a LINE, a CIRCLE or ELLIPSE (revolution.arc between its
vertices, an ellipse the circle's affine image) and a B-spline pcurve on it are exact); the
other surfaces' are their pcurves (step's `trims`, in the analytic (angle, height) parameters)
mapped into the NURBS's parameters: the angle map of revolution (`angle_parameter`) is
monotone and separable, so an iso-line (u or v constant: the circles and seams CAD writes)
maps exactly, through its ends; any other pcurve is fitted (`trims.fitted_curve`: cubic Hermite
pieces through the mapped curve, NURBS Book Sec. 9.3.4's local cubic interpolation with the
exact derivatives, refined until within trims.FIT_TOLERANCE of the surface's size on the
surface) and the face says so in meta `trims_fitted` (and step.read's report). A face whose
one bound is its surface's whole box (an iso-line on each side) is untrimmed; a sphere bounded
by a VERTEX_LOOP alone is the whole sphere. A face without pcurves (not on a plane) takes its
bounds from its 3-D edges where they are iso-lines (`_edge_loop`), exactly.
"""
from __future__ import annotations

import numpy as np

from ..splines import revolution
from ..errors import InputError
from ..splines.bspline import BSplineCurve, BSplineSurface
from ..splines.types import ArrayLike, Points, Rectangle
from . import trims as trim_loops
from .skips import Skip, trimmed

SURFACES = ("PLANE", "CYLINDRICAL_SURFACE", "CONICAL_SURFACE", "SPHERICAL_SURFACE",
            "TOROIDAL_SURFACE")
ANGLES = {"PLANE": (False, False), "CYLINDRICAL_SURFACE": (True, False),
          "CONICAL_SURFACE": (True, False), "SPHERICAL_SURFACE": (True, True),
          "TOROIDAL_SURFACE": (True, True)}  # which parameters are angles
WRAPS = {kind: (angles[0], kind == "TOROIDAL_SURFACE") for kind, angles in ANGLES.items()}
# which angles go round (a sphere's latitude does not: it ends at the poles)
FITTED_NOTE = "trim fitted"


def converts(parts: dict) -> bool:
    """Whether a face's surface instance is one of the analytic SURFACES this module reads."""
    return any(name in parts for name in SURFACES)


def angle_unit(model: object) -> float:
    """Radians per the file's plane angle unit: its GLOBAL_UNIT_ASSIGNED_CONTEXT's
    PLANE_ANGLE_UNIT (an SI_UNIT radian, or a CONVERSION_BASED_UNIT: 'DEGREE' is pi / 180
    exactly, another its PLANE_ANGLE_MEASURE_WITH_UNIT value), radians when none is given."""
    for parts in model.instances.values():
        if "PLANE_ANGLE_UNIT" not in parts:
            continue
        if "CONVERSION_BASED_UNIT" in parts:
            name, measure = parts["CONVERSION_BASED_UNIT"][:2]
            if str(name).upper() in ("DEGREE", "DEGREES", "DEG"):
                return np.pi / 180
            value = model.get(measure, by="PLANE_ANGLE_UNIT")
            (_, [number]) = next(iter(value.values()))[0]
            return float(number)
        return 1.0
    return 1.0


class Placement:
    """An AXIS2_PLACEMENT_3D: its location and the right-handed frame (x, y, z), z its axis
    (default (0, 0, 1)), x its ref_direction made normal to z (default (1, 0, 0))."""

    def __init__(self, model: object, ref: int, label: str) -> None:
        _, location, axis, reference = model.get(ref, "AXIS2_PLACEMENT_3D",
                                                 label)["AXIS2_PLACEMENT_3D"]
        self.origin = np.array(model.point(location, label))
        z = np.array([0.0, 0.0, 1.0]) if axis is None else _direction(model, axis, label)
        x = np.array([1.0, 0.0, 0.0]) if reference is None else _direction(model, reference,
                                                                          label)
        x = x - np.dot(x, z) * z
        if not np.linalg.norm(x) > 1e-12:
            raise Skip("a placement whose ref_direction is along its axis")
        self.x = x / np.linalg.norm(x)
        self.z = z
        self.y = np.cross(z, self.x)

    def coordinates(self, points: Points) -> Points:
        """(P - C) . x, (P - C) . y: a plane's parameters of 3-D points (exact for points on it)."""
        relative = np.asarray(points, dtype=float) - self.origin
        return np.stack([relative @ self.x, relative @ self.y], axis=-1)


def _direction(model, ref, label):
    values = np.array([float(c) for c in model.get(ref, "DIRECTION", label)["DIRECTION"][1]])
    return values / np.linalg.norm(values)


class Analytic:
    """One analytic surface of the file: its kind, placement and sizes (angles in radians),
    `evaluate` its ISO 10303-42 parameterisation, `nurbs` the exact rational form on a box and
    `angle_maps` how (u, v) map onto that form's parameters."""

    def __init__(self, model: object, ref: int, label: str, radians: float) -> None:
        parts = model.get(ref, by=label)
        self.kind = next(name for name in SURFACES if name in parts)
        params = parts[self.kind]
        self.placement = Placement(model, params[1], label)
        self.radius = float(params[2]) if len(params) > 2 else 0.0
        self.semi_angle = float(params[3]) * radians if self.kind == "CONICAL_SURFACE" else 0.0
        self.minor = float(params[3]) if self.kind == "TOROIDAL_SURFACE" else 0.0
        self.angles, self.wraps = ANGLES[self.kind], WRAPS[self.kind]
        self.radians = radians
        if self.kind != "PLANE" and not self.radius > 0:
            raise Skip(f"a {self.kind} of radius {self.radius:g}")
        if self.kind == "TOROIDAL_SURFACE" and not 0 < self.minor < self.radius:
            raise Skip(f"a TOROIDAL_SURFACE with minor radius {self.minor:g} not in (0, major "
                       f"radius {self.radius:g}) (a self-intersecting torus)")

    def evaluate(self, u: ArrayLike, v: ArrayLike) -> Points:
        """sigma(u, v) in radians."""
        p = self.placement
        u, v = np.atleast_1d(np.asarray(u, dtype=float)), np.atleast_1d(np.asarray(v, float))
        if self.kind == "PLANE":
            return p.origin + np.outer(u, p.x) + np.outer(v, p.y)
        radial = np.outer(np.cos(u), p.x) + np.outer(np.sin(u), p.y)
        if self.kind == "SPHERICAL_SURFACE":
            return p.origin + self.radius * (np.cos(v)[:, None] * radial
                                             + np.outer(np.sin(v), p.z))
        if self.kind == "TOROIDAL_SURFACE":
            return p.origin + (self.radius + self.minor * np.cos(v))[:, None] * radial \
                + self.minor * np.outer(np.sin(v), p.z)
        across = self.radius + v * np.tan(self.semi_angle)
        return p.origin + across[:, None] * radial + np.outer(v, p.z)

    def nurbs(self, box: Rectangle, name: str) -> BSplineSurface:
        """The exact rational NURBS over the box of (u, v) (radians)."""
        p, (us, vs) = self.placement, box
        if self.kind == "PLANE":
            return revolution.plane_patch(p.origin, p.x, p.y, us, vs, name)
        if self.kind == "SPHERICAL_SURFACE":
            return revolution.sphere(p.origin, p.z, p.x, self.radius, us, vs, name)
        if self.kind == "TOROIDAL_SURFACE":
            return revolution.torus(p.origin, p.z, p.x, self.radius, self.minor, us, vs, name)
        return revolution.cone(p.origin, p.z, p.x, self.radius, self.semi_angle, us, vs, name)

    def angle_maps(self, box: Rectangle) -> trim_loops.AngleMaps:
        """How the box's (u, v) (radians) map onto the NURBS's parameters: each angle through
        revolution.angle_parameter on its range, heights and plane coordinates as they are."""
        return tuple((low, high - low) if angle else None
                     for (low, high), angle in zip(box, self.angles))


class _Parameters:
    """What step's `trims` reads a face's loops against, in the file's own parameters: the
    analytic surface's evaluation (the pcurves' ends against the edges' vertices), a box whose
    centre picks a seam's pcurve, points whose size sets the closure tolerance."""

    def __init__(self, surface: Analytic, box: Rectangle) -> None:
        self.surface, self.domain = surface, box
        self.factor = np.array([surface.radians if a else 1.0 for a in surface.angles])
        u, v = np.meshgrid(np.linspace(*box[0], 9), np.linspace(*box[1], 9))
        self.points = self.evaluate(u.ravel(), v.ravel())

    def evaluate(self, u: ArrayLike, v: ArrayLike) -> Points:
        return self.surface.evaluate(np.asarray(u) * self.factor[0],
                                     np.asarray(v) * self.factor[1])

    def on_line(self, item: tuple, vertex: Points) -> Points:
        """The foot on a LINE pcurve (kind, origin, direction; the file's units) of a vertex's
        parameters (sigma's inverse; on the axis, a pole or an apex, any angle): its end
        where its neighbours do not give one (two seams meeting at a pole, no edge between)."""
        _, origin, direction = item
        uv = _angles(self.surface, vertex, on_axis=True) / self.factor
        turn = np.where(self.surface.wraps, 2 * np.pi / self.factor, 0.0)
        nearest = np.where(turn > 0, np.round((origin - uv) / np.where(turn > 0, turn, 1))
                           * turn, 0.0)  # the branch of each angle nearest the line's origin
        relative = uv + nearest - origin
        return origin + direction * np.dot(relative, direction) / np.dot(direction, direction)


def _pcurve_box(model, face, label):
    """The box of every pcurve on the face's surface as the file gives them (LINE origins, the
    control points of B-splines and polylines): where the face's parameters lie."""
    basis, found = face[2], []
    for bound_ref in face[1]:
        bound = model.get(bound_ref, ("FACE_OUTER_BOUND", "FACE_BOUND"), label)
        loop = model.get(next(iter(bound.values()))[1], by=label)
        for oriented in loop.get("EDGE_LOOP", [None, []])[1]:
            edge = model.get(model.get(oriented, "ORIENTED_EDGE", label)["ORIENTED_EDGE"][3],
                             "EDGE_CURVE", label)["EDGE_CURVE"]
            for item in model.pcurves_on(edge[3], basis, label) or []:
                found.append(item.points if isinstance(item, BSplineCurve) else item[1][None])
    if not found:
        return None
    points = np.concatenate(found)
    return tuple((float(lo), float(hi)) for lo, hi in zip(points.min(axis=0),
                                                          points.max(axis=0)))


def _bounds_kinds(model, face, label):
    kinds = []
    for bound_ref in face[1]:
        bound = model.get(bound_ref, ("FACE_OUTER_BOUND", "FACE_BOUND"), label)
        kinds.append(next(iter(model.get(next(iter(bound.values()))[1], by=label))))
    return kinds


def face_surface(model: object, face: list, label: str, radians: float) -> BSplineSurface:
    """The ADVANCED_FACE on an analytic surface as an exact rational BSplineSurface with its
    trims (in its NURBS parameters) and meta `converted_from` (and `trims_fitted` where a trim
    was fitted); Skip with the reason for what is not converted. Raises step's NoTrims where a
    bound has no pcurve it reads (step.read turns it into a Skip)."""
    surface = Analytic(model, face[2], label, radians)
    name = f"step.{face[2]}"
    kinds = _bounds_kinds(model, face, label)
    if surface.kind == "PLANE":
        loops = [_plane_loop(model, bound, surface.placement, face[2], label)
                 for bound in face[1]]
        result, loops, fitted = _bounded(surface, loops, name)
    elif all(kind == "VERTEX_LOOP" for kind in kinds):
        if surface.kind != "SPHERICAL_SURFACE":
            raise Skip(f"a {surface.kind} bounded by vertices alone (no edges)")
        result = surface.nurbs(((0.0, 2 * np.pi), (-np.pi / 2, np.pi / 2)), name)
        loops, fitted = [], 0
    else:
        if "VERTEX_LOOP" in kinds:
            raise Skip(f"a {surface.kind} face bounded by a VERTEX_LOOP and edges, not "
                       "converted yet")
        raw = _pcurve_box(model, face, label)
        if raw is None:  # no pcurves: the 3-D edges' iso-lines (`_edge_loop`)
            loops = _outer_first([_edge_loop(model, bound, surface, label)
                                  for bound in face[1]], face, model, label)
        else:
            span = max(hi - lo for lo, hi in raw) or 1.0
            raw = tuple((lo, hi) if hi > lo else (lo - span, hi + span) for lo, hi in raw)
            parameters = _Parameters(surface, raw)
            loops = [_closed_at_poles([_scaled(c, parameters.factor) for c in loop], surface)
                     for loop in model.trims(face, parameters, label)]
        result, loops, fitted = _bounded(surface, loops, name)
    result.meta["converted_from"] = (f"{surface.kind}: exact rational NURBS (NURBS Book A8.1 "
                                     "revolution; a plane: its bilinear patch)")
    if loops:
        result = trimmed(result, loops, trim_loops.prepare)
    if fitted:
        result.meta["trims_fitted"] = (
            f"{fitted} trimming curves fitted into the NURBS's parameters within "
            f"{trim_loops.FIT_TOLERANCE:g} of the surface's size (not iso-lines of its angles)")
    return result


def _scaled(curve, factor):
    if np.all(factor == 1.0):
        return curve
    return BSplineCurve(curve.degree, curve.knots, curve.points * factor, curve.weights,
                        curve.name)


def _bounded(surface, loops, name):
    """(NURBS, its loops in its parameters or [] when they are its box's boundary, the count of
    fitted curves) of an analytic surface bounded by loops in its own parameters (radians)."""
    points = np.concatenate([c.points for loop in loops for c in loop])
    low, high = points.min(axis=0), points.max(axis=0)
    if surface.wraps[0] and high[0] - low[0] > 2 * np.pi * (1 + revolution.SWEEP_SLACK):
        raise Skip(f"a {surface.kind} face whose bounds turn by more than a full turn")
    if surface.kind == "SPHERICAL_SURFACE":
        low[1], high[1] = max(low[1], -np.pi / 2), min(high[1], np.pi / 2)
    if surface.kind == "TOROIDAL_SURFACE" and high[1] - low[1] > 2 * np.pi * (
            1 + revolution.SWEEP_SLACK):
        raise Skip("a TOROIDAL_SURFACE face whose bounds turn by more than a full turn")
    if not np.all(high > low):
        raise Skip(f"a {surface.kind} face whose bounds enclose no area")
    box = ((float(low[0]), float(high[0])), (float(low[1]), float(high[1])))
    nurbs = surface.nurbs(box, name)
    if trim_loops.is_box_boundary(loops, box):
        return nurbs, [], 0
    if surface.kind == "PLANE":
        return nurbs, loops, 0  # its parameters are the plane's coordinates: nothing to map
    try:
        mapped, fitted = trim_loops.mapped_loops(loops, surface.angle_maps(box), nurbs)
    except InputError as err:
        raise Skip(str(err).split(": ", 1)[1]) from None
    return nurbs, mapped, fitted


def _plane_loop(model, bound_ref, placement, basis, label):
    """One bound of a plane's face in the plane's coordinates, run as the bound says: each
    edge's 3-D LINE (between its vertices), CIRCLE or ELLIPSE (the arc between them; a closed
    edge the whole curve) mapped by Placement.coordinates, exactly; another curve through its
    pcurve on the plane (step's curve_2d: B-spline or polyline, already in these coordinates)."""
    bound = model.get(bound_ref, ("FACE_OUTER_BOUND", "FACE_BOUND"), label)
    _, loop_ref, orientation = next(iter(bound.values()))
    loop = model.get(loop_ref, by=label)
    if "EDGE_LOOP" not in loop:
        raise Skip(f"a plane's bound of {'/'.join(sorted(loop))}")
    curves = [_plane_edge(model, ref, placement, basis, label) for ref in loop["EDGE_LOOP"][1]]
    return trim_loops.reverse_loop(curves) if str(orientation) == "F" else curves


def _plane_edge(model, oriented_ref, placement, basis, label):
    oriented = model.get(oriented_ref, "ORIENTED_EDGE", label)["ORIENTED_EDGE"]
    edge = model.get(oriented[3], "EDGE_CURVE", label)["EDGE_CURVE"]
    vertices = [np.array(model.point(model.get(v, "VERTEX_POINT", label)["VERTEX_POINT"][1],
                                     label)) for v in edge[1:3]]
    along = str(edge[4]) == "T"  # the edge runs along its curve's sense
    geometry = model.get(edge[3], by=label)
    kind = next(iter(geometry))
    curve_ref = geometry[kind][1] if kind in ("SURFACE_CURVE", "SEAM_CURVE") else edge[3]
    parts = model.get(curve_ref, by=label)
    if "LINE" in parts:
        ends = placement.coordinates(np.array(vertices))
        curve = revolution.line(*ends, name=f"step.{curve_ref}")
    elif "CIRCLE" in parts or "ELLIPSE" in parts:  # C + a cos t x + b sin t y
        conic = "CIRCLE" if "CIRCLE" in parts else "ELLIPSE"
        frame = Placement(model, parts[conic][1], label)
        axes = np.array([float(r) for r in parts[conic][2:]] * (3 - len(parts[conic][2:])))
        angles = [float(np.arctan2(*(frame.coordinates(p) / axes[:2])[::-1])) for p in vertices]
        first, last = angles if along else angles[::-1]
        sweep = (last - first) % (2 * np.pi)
        if sweep <= 1e-12:
            sweep = 2 * np.pi  # a closed edge: the whole curve
        # the unit circle's arc through the affine map (C, a x, b y): exact for an ellipse too
        arc = revolution.arc(frame.origin, axes[0] * frame.x, axes[1] * frame.y, 1.0, first,
                             sweep, f"step.{curve_ref}")
        curve = BSplineCurve(2, arc.knots, placement.coordinates(arc.points), arc.weights,
                             arc.name)
        if not along:
            curve = trim_loops.reverse_curve(curve)  # from the edge's start to its end
    else:
        pcurves = geometry[kind][2] if kind in ("SURFACE_CURVE", "SEAM_CURVE") else []
        on_plane = [model.get(r, by=label)["PCURVE"] for r in pcurves
                    if "PCURVE" in model.get(r, by=label)
                    and model.get(r, by=label)["PCURVE"][1] == basis]
        if not on_plane:
            raise Skip(f"a plane's edge on {'/'.join(sorted(parts))} without a pcurve on the "
                       "plane")
        representation = model.get(on_plane[0][2], "DEFINITIONAL_REPRESENTATION",
                                   label)["DEFINITIONAL_REPRESENTATION"]
        curve = model.curve_2d(representation[1][0], label)
        if not isinstance(curve, BSplineCurve):
            raise Skip(f"a plane's edge on {'/'.join(sorted(parts))} with a LINE pcurve")
        if not along:
            curve = trim_loops.reverse_curve(curve)
    return curve if (str(oriented[4]) == "T") else trim_loops.reverse_curve(curve)


def _outer_first(loops, face, model, label):
    """The loops with the FACE_OUTER_BOUND's first (else the one enclosing the largest area)."""
    outer = next((k for k, ref in enumerate(face[1])
                  if "FACE_OUTER_BOUND" in model.get(ref, by=label)), None)
    if outer is None:
        outer = int(np.argmax([abs(trim_loops.signed_area(loop)) for loop in loops]))
    return [loops[outer]] + loops[:outer] + loops[outer + 1:]


def _edge_loop(model, bound_ref, surface, label):
    """One bound of a face on a surface of revolution whose edges have no pcurves, in the
    surface's (u, v) (radians), from the 3-D edges where they are iso-lines, exactly: a LINE
    along the axis (a cylinder's or cone's generator: u constant), a CIRCLE about the axis (a
    parallel: v constant) or in a plane through it (a sphere's or torus's meridian: u
    constant); each curve's ends from its vertices (sigma's inverse, `_angles`), its sweep from
    the edge's sense, the angles unwrapped along the loop so that each curve starts where the
    previous one ends. Skip for any other edge, a vertex on a pole or the axis, or a loop that
    does not close in (u, v) (it winds round the axis without a seam)."""
    bound = model.get(bound_ref, ("FACE_OUTER_BOUND", "FACE_BOUND"), label)
    _, loop_ref, orientation = next(iter(bound.values()))
    loop = model.get(loop_ref, by=label)
    if "EDGE_LOOP" not in loop:
        raise Skip(f"a {surface.kind}'s bound of {'/'.join(sorted(loop))}")
    segments = [_edge_segment(model, ref, surface, label) for ref in loop["EDGE_LOOP"][1]]
    turn = np.array([2 * np.pi if wraps else 0.0 for wraps in surface.wraps])
    curves, end, poles = [], None, []
    for start, step, at_pole in segments:
        if end is not None and not (poles and poles[-1] == len(curves)):
            # the branch of each angle that continues the loop
            shift = np.where(turn > 0, np.round((end - start) / np.where(turn > 0, turn, 1))
                             * turn, 0.0)
            start = start + shift
        end = start + step
        curves.append(revolution.line(start, end, name="step.edge"))
        if at_pole:  # after a pole the angle u is free: no continuity to keep
            poles.append(len(curves))
    first = curves[0].points[0]
    if len(poles) > 1:
        raise Skip(f"a {surface.kind} face without pcurves whose bound passes two poles")
    if poles:
        # one pole: the curves after it turned by the whole turns that close the loop, and
        # the pole's iso-line (its v, u from one side to the other) between
        jump = poles[0] % len(curves)
        shift = np.where(turn > 0, np.round((first - end) / np.where(turn > 0, turn, 1))
                         * turn, 0.0)
        shift[1] = 0.0
        if jump:
            curves[jump:] = [revolution.line(c.points[0] + shift, c.points[1] + shift,
                                             name=c.name) for c in curves[jump:]]
            end = curves[-1].points[1]
        before, after = curves[jump - 1].points[1], curves[jump].points[0]
        curves.insert(jump, revolution.line(before, after, name="step.pole"))
        first = curves[0].points[0]
    size = max(float(np.abs(np.diff([c.points for c in curves], axis=1)).max()), 1.0)
    if np.abs(end - first).max() > 1e-9 * size:
        raise Skip(f"a {surface.kind} face without pcurves whose bound does not close in its "
                   "parameters (it winds round the axis without a seam)")
    curves[-1] = revolution.line(curves[-1].points[0], first, name="step.edge")
    return trim_loops.reverse_loop(curves) if str(orientation) == "F" else curves


def _on_axis(surface, point):
    """Whether a 3-D point is on the surface's axis (a pole, an apex)."""
    p = surface.placement
    relative = np.asarray(point, dtype=float) - p.origin
    height = relative @ p.z
    return bool(np.linalg.norm(relative - height * p.z) <= 1e-12 * (surface.radius
                                                                      + abs(height)))


def _angles(surface, point, on_axis=False):
    """sigma's inverse at a 3-D point on the surface: (u, v) in radians, u in (-pi, pi]; on
    the axis (a pole, an apex) u is 0 where `on_axis` allows it, else Skip."""
    p = surface.placement
    relative = np.asarray(point, dtype=float) - p.origin
    x, y, height = relative @ p.x, relative @ p.y, relative @ p.z
    across = float(np.hypot(x, y))
    if across <= 1e-12 * (surface.radius + abs(height)) and not on_axis:
        raise Skip(f"a {surface.kind} face without pcurves with a vertex on its axis")
    u = float(np.arctan2(y, x))
    if surface.kind == "SPHERICAL_SURFACE":
        return np.array([u, np.arctan2(height, across)])
    if surface.kind == "TOROIDAL_SURFACE":
        return np.array([u, np.arctan2(height, across - surface.radius)])
    return np.array([u, height])


def _edge_segment(model, oriented_ref, surface, label):
    """(start (u, v), step (du, dv), whether it ends on the axis) of one ORIENTED_EDGE as the
    loop runs it, an iso-line."""
    oriented = model.get(oriented_ref, "ORIENTED_EDGE", label)["ORIENTED_EDGE"]
    edge = model.get(oriented[3], "EDGE_CURVE", label)["EDGE_CURVE"]
    vertices = [np.array(model.point(model.get(v, "VERTEX_POINT", label)["VERTEX_POINT"][1],
                                     label)) for v in edge[1:3]]
    # +1 where the loop runs along the curve's own sense (ISO 10303-42 Sec. 4.4.5)
    sense = 1.0 if (str(edge[4]) == "T") == (str(oriented[4]) == "T") else -1.0
    if str(oriented[4]) != "T":
        vertices = vertices[::-1]
    geometry = model.get(edge[3], by=label)
    kind = next(iter(geometry))
    parts = model.get(geometry[kind][1] if kind in ("SURFACE_CURVE", "SEAM_CURVE")
                      else edge[3], by=label)
    start, finish = (_angles(surface, v, on_axis=True) for v in vertices)
    on_axis = [_on_axis(surface, v) for v in vertices]
    if all(on_axis):
        raise Skip(f"a {surface.kind} face without pcurves with an edge along its axis")
    if on_axis[0]:
        start[0] = finish[0]  # a pole's u: the other end's (the edge is a u = const line)
    if on_axis[1]:
        finish[0] = start[0]
    p = surface.placement
    if "LINE" in parts and surface.kind in ("CYLINDRICAL_SURFACE", "CONICAL_SURFACE"):
        if abs(np.angle(np.exp(1j * (finish[0] - start[0])))) > 1e-9:
            raise Skip(f"a {surface.kind} face without pcurves with a LINE edge off its "
                       "generators")
        return start, np.array([0.0, finish[1] - start[1]]), on_axis[1]
    if "CIRCLE" not in parts:
        raise Skip(f"a {surface.kind} face without pcurves with an edge on "
                   f"{'/'.join(sorted(parts))} (only its iso-lines are read from 3-D edges)")
    circle = Placement(model, parts["CIRCLE"][1], label)
    # the angle the loop runs on the circle, from its start vertex to its end vertex
    a, b = (float(np.arctan2(*circle.coordinates(v)[::-1])) for v in vertices)
    sweep = ((b - a) * sense) % (2 * np.pi) or 2 * np.pi  # a closed edge: the whole circle
    along_axis = float(np.dot(circle.z, p.z))
    centre_off_axis = np.linalg.norm(np.cross(circle.origin - p.origin, p.z))
    if abs(abs(along_axis) - 1) <= 1e-9 and centre_off_axis <= 1e-9 * surface.radius:
        return start, np.array([sense * np.sign(along_axis) * sweep, 0.0]), False  # parallel
    if surface.kind in ("SPHERICAL_SURFACE", "TOROIDAL_SURFACE") and abs(along_axis) <= 1e-9:
        radial = np.cos(start[0]) * p.x + np.sin(start[0]) * p.y
        tangent = np.cross(p.z, radial)  # e'(u): a meridian's v grows about -e'(u)
        return start, np.array([0.0, -sense * np.sign(np.dot(circle.z, tangent)) * sweep]), \
            on_axis[1]
    raise Skip(f"a {surface.kind} face without pcurves with a CIRCLE edge that is no "
               "iso-line of it")


def _closed_at_poles(loop, surface):
    """The loop with an iso-line inserted wherever a curve ends and the next starts at two
    parameters of one point of the surface (a pole, an apex: no edge runs there, the file's
    seams end at its vertex), so that it closes in (u, v) as well as on the surface."""
    size = max(float(np.ptp(np.concatenate([c.points for c in loop]), axis=0).max()), 1.0)
    closed = []
    for curve, following in zip(loop, loop[1:] + loop[:1]):
        closed.append(curve)
        end, start = trim_loops.end_points(curve)[1], trim_loops.end_points(following)[0]
        if np.abs(end - start).max() > 1e-9 * size:
            a, b = surface.evaluate(*np.array([end, start]).T)
            if np.linalg.norm(a - b) <= 1e-9 * (surface.radius or 1.0):
                closed.append(revolution.line(end, start, name="step.pole"))
    return closed
