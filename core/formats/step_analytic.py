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
maps exactly, through its ends; any other pcurve is fitted (`fitted_curve`: cubic Hermite
pieces through the mapped curve, NURBS Book Sec. 9.3.4's local cubic interpolation with the
exact derivatives, halved until within FIT_TOLERANCE of the surface's size on the surface) and
the face says so in meta `trims_fitted` (and step.read's report). A face whose one bound is
its surface's whole box (an iso-line on each side) is untrimmed; a sphere bounded by a
VERTEX_LOOP alone is the whole sphere.
"""
from __future__ import annotations

import numpy as np

from ..splines import revolution
from ..splines.bspline import BSplineCurve, BSplineSurface, bounding_box_diagonal
from ..splines.types import ArrayLike, Points, Rectangle, Values
from . import trims as trim_loops
from .skips import Skip, trimmed

SURFACES = ("PLANE", "CYLINDRICAL_SURFACE", "CONICAL_SURFACE", "SPHERICAL_SURFACE",
            "TOROIDAL_SURFACE")
PERIODIC = {"PLANE": (False, False), "CYLINDRICAL_SURFACE": (True, False),
            "CONICAL_SURFACE": (True, False), "SPHERICAL_SURFACE": (True, True),
            "TOROIDAL_SURFACE": (True, True)}  # which parameters are angles
FIT_TOLERANCE = 1e-9  # a fitted trim's distance on the surface, of the surface's size
FIT_SAMPLES = 8  # points per Hermite piece where the fit is measured
FIT_HALVINGS = 10  # at most this many halvings of the pieces
FIT_PIECES = 4096  # and at most this many pieces
JOIN_MERGE = 1e-9  # a join this near a knot (of the curve's domain) is the knot
ISO_TOLERANCE = 1e-12  # a segment is an iso-line when one coordinate moves less (of the box)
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
    `nurbs_parameters` the map of (u, v) onto that form's parameters."""

    def __init__(self, model: object, ref: int, label: str, radians: float) -> None:
        parts = model.get(ref, by=label)
        self.kind = next(name for name in SURFACES if name in parts)
        params = parts[self.kind]
        self.placement = Placement(model, params[1], label)
        self.radius = float(params[2]) if len(params) > 2 else 0.0
        self.semi_angle = float(params[3]) * radians if self.kind == "CONICAL_SURFACE" else 0.0
        self.minor = float(params[3]) if self.kind == "TOROIDAL_SURFACE" else 0.0
        self.periodic = PERIODIC[self.kind]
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

    def nurbs_parameters(self, uv: Points, box: Rectangle) -> Points:
        """The NURBS's (u, v) of analytic (u, v) (radians) in the box: each angle through
        revolution.angle_parameter, heights and plane coordinates as they are."""
        out = np.array(uv, dtype=float)
        for axis, ((low, high), angle) in enumerate(zip(box, self.periodic)):
            if angle:
                out[..., axis] = revolution.angle_parameter(out[..., axis], low, high - low)
        return out

    def nurbs_rates(self, uv: Points, box: Rectangle) -> Points:
        """d(NURBS parameter) / d(analytic parameter) per coordinate at each (u, v)."""
        out = np.ones_like(np.asarray(uv, dtype=float))
        for axis, ((low, high), angle) in enumerate(zip(box, self.periodic)):
            if angle:
                out[..., axis] = revolution.angle_parameter_rate(uv[..., axis], low, high - low)
        return out


class _Parameters:
    """What step's `trims` reads a face's loops against, in the file's own parameters: the
    analytic surface's evaluation (the pcurves' ends against the edges' vertices), a box whose
    centre picks a seam's pcurve, points whose size sets the closure tolerance."""

    def __init__(self, surface: Analytic, box: Rectangle) -> None:
        self.surface, self.domain = surface, box
        self.factor = np.array([surface.radians if a else 1.0 for a in surface.periodic])
        u, v = np.meshgrid(np.linspace(*box[0], 9), np.linspace(*box[1], 9))
        self.points = self.evaluate(u.ravel(), v.ravel())

    def evaluate(self, u: ArrayLike, v: ArrayLike) -> Points:
        return self.surface.evaluate(np.asarray(u) * self.factor[0],
                                     np.asarray(v) * self.factor[1])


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
            geometry = model.get(edge[3], by=label)
            kind = next(iter(geometry))
            refs = geometry[kind][2] if kind in ("SURFACE_CURVE", "SEAM_CURVE") else \
                [edge[3]] if kind == "PCURVE" else []
            for ref in refs:
                pcurve = model.get(ref, by=label)
                if "PCURVE" not in pcurve or pcurve["PCURVE"][1] != basis:
                    continue
                representation = model.get(pcurve["PCURVE"][2], "DEFINITIONAL_REPRESENTATION",
                                           label)["DEFINITIONAL_REPRESENTATION"]
                item = model.curve_2d(representation[1][0], label)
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
        if raw is None:
            raise Skip(f"a {surface.kind} face without pcurves (only a plane's edges are "
                       "mapped into its parameters exactly)")
        span = max(hi - lo for lo, hi in raw) or 1.0
        raw = tuple((lo, hi) if hi > lo else (lo - span, hi + span) for lo, hi in raw)
        parameters = _Parameters(surface, raw)
        loops = [[_scaled(c, parameters.factor) for c in loop]
                 for loop in model.trims(face, parameters, label)]
        result, loops, fitted = _bounded(surface, loops, name)
    result.meta["converted_from"] = (f"{surface.kind}: exact rational NURBS (NURBS Book A8.1 "
                                     "revolution; a plane: its bilinear patch)")
    if loops:
        result = trimmed(result, loops, trim_loops.prepare)
    if fitted:
        result.meta["trims_fitted"] = (
            f"{fitted} trimming curves fitted into the NURBS's parameters within "
            f"{FIT_TOLERANCE:g} of the surface's size (not iso-lines of its angles)")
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
    if surface.periodic[0] and high[0] - low[0] > 2 * np.pi * (1 + revolution.SWEEP_SLACK):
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
    if _is_box_boundary(loops, box):
        return nurbs, [], 0
    if surface.kind == "PLANE":
        return nurbs, loops, 0  # its parameters are the plane's coordinates: nothing to map
    mapped, fitted = [], 0
    size = bounding_box_diagonal(nurbs)
    for loop in loops:
        curves = []
        for curve in loop:
            if _iso_segments(curve, box):
                curves.append(BSplineCurve(curve.degree, curve.knots,
                                           surface.nurbs_parameters(curve.points, box),
                                           curve.weights, curve.name))
            else:
                curves.append(fitted_curve(surface, nurbs, curve, box, FIT_TOLERANCE * size))
                fitted += 1
        mapped.append(curves)
    return nurbs, mapped, fitted


def _iso_segments(curve, box):
    """Whether the curve is degree 1 with every segment along u or along v (within
    ISO_TOLERANCE of the box): then its image in the NURBS's parameters is the polyline through
    its mapped control points, exactly."""
    if curve.degree != 1:
        return False
    steps = np.abs(np.diff(curve.points, axis=0))
    size = max(hi - lo for lo, hi in box)
    return bool(np.all(steps.min(axis=1) <= ISO_TOLERANCE * size))


def _is_box_boundary(loops, box):
    """One loop of iso segments each on a side of the box: the NURBS's natural bounds."""
    if len(loops) != 1:
        return False
    size = max(hi - lo for lo, hi in box)
    sides = np.array([box[0][0], box[0][1], box[1][0], box[1][1]])
    for curve in loops[0]:
        if not _iso_segments(curve, box):
            return False
        p = curve.points
        along_u = np.abs(p[:, 1, None] - sides[None, 2:]).max(axis=0).min() <= ISO_TOLERANCE * \
            size
        along_v = np.abs(p[:, 0, None] - sides[None, :2]).max(axis=0).min() <= ISO_TOLERANCE * \
            size
        if not (along_u or along_v):
            return False
    return True


def fitted_curve(surface: Analytic, nurbs: BSplineSurface, curve: BSplineCurve, box: Rectangle,
                 tolerance: float) -> BSplineCurve:
    """The image of a pcurve (analytic parameters, radians) in the NURBS's parameters, fitted:
    cubic Hermite pieces (the curve's knot spans cut evenly) through the exact mapped points
    m(t) and derivatives m'(t) = rate(c(t)) c'(t) (the Bezier points m0, m0 + dt m0' / 3,
    m1 - dt m1' / 3, m1: NURBS Book Sec. 9.3.4's local cubic interpolation), halved until the
    fit is within `tolerance` of the exact image on the surface, in model space (FIT_SAMPLES
    per piece); the pieces also end where the curve crosses the angle map's joins
    (`_map_joins`). Skip when FIT_HALVINGS (FIT_PIECES) do not reach it."""
    knots = np.unique(curve.knots[curve.degree:len(curve.knots) - curve.degree])
    joins = _map_joins(surface, curve, box)
    # a join at a knot (a file's pcurve broken where the angle map is: 12 digits apart) cuts
    # no sliver of a piece
    near = np.abs(joins[:, None] - knots[None]).min(axis=1, initial=np.inf) <= \
        JOIN_MERGE * (knots[-1] - knots[0])
    breaks = np.unique(np.r_[knots, joins[~near]])
    for halving in range(FIT_HALVINGS + 1):
        if (len(breaks) - 1) * 2 ** halving > FIT_PIECES:
            break
        cuts = np.unique(np.concatenate([np.linspace(a, b, 2 ** halving + 1)
                                         for a, b in zip(breaks[:-1], breaks[1:])]))
        fit = _hermite(surface, curve, cuts, box)
        steps = (np.arange(1, FIT_SAMPLES + 1) - 0.5) / FIT_SAMPLES
        t = (cuts[:-1, None] + np.diff(cuts)[:, None] * steps).ravel()
        exact = surface.nurbs_parameters(curve.evaluate(t), box)
        error = np.linalg.norm(nurbs.evaluate(*fit.evaluate(t).T)
                               - nurbs.evaluate(*exact.T), axis=1).max()
        if error <= tolerance:
            fit.meta["fit_error"] = float(error)
            return fit
    raise Skip(f"a trim on a {surface.kind} not fitted within {FIT_TOLERANCE:g} of the "
               f"surface's size in {FIT_PIECES} cubic pieces")


def _map_joins(surface, curve, box):
    """The curve's parameters where it crosses the angle map's piece joins (where the map's
    second derivative jumps: a Hermite piece across one would converge as h^2 only): sign
    changes on SAMPLES_PER_SPAN-dense samples, then bisection to rounding."""
    breaks = np.unique(curve.knots[curve.degree:len(curve.knots) - curve.degree])
    t = np.unique(np.concatenate([np.linspace(a, b, 4 * FIT_SAMPLES + 1)
                                  for a, b in zip(breaks[:-1], breaks[1:])]))
    found = []
    for axis, ((low, high), angle) in enumerate(zip(box, surface.periodic)):
        if not angle:
            continue
        pieces = revolution.arc_pieces(high - low)
        joins = low + (high - low) * np.arange(1, pieces) / pieces
        values = curve.evaluate(t)[:, axis, None] - joins  # (samples, joins)
        i, j = np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)
        lo, hi = t[i], t[i + 1]
        for _ in range(60):  # bisection, all crossings at once
            middle = 0.5 * (lo + hi)
            below = (curve.evaluate(middle)[:, axis] - joins[j]) * values[i, j] > 0
            lo, hi = np.where(below, middle, lo), np.where(below, hi, middle)
        found.append(0.5 * (lo + hi))
    return np.concatenate(found) if found else np.empty(0)


def _hermite(surface: Analytic, curve: BSplineCurve, cuts: Values, box: Rectangle):
    """The C1 cubic through the mapped curve at the cuts, with its exact derivatives."""
    point, tangent = curve.derivatives(cuts, 1)[:2]
    mapped = surface.nurbs_parameters(point, box)
    rate = surface.nurbs_rates(point, box) * tangent
    step = np.diff(cuts)[:, None]
    inner_a = mapped[:-1] + step * rate[:-1] / 3
    inner_b = mapped[1:] - step * rate[1:] / 3
    pieces = len(step)
    points = np.empty((3 * pieces + 1, 2))
    points[0:-1:3], points[1::3], points[2::3], points[-1] = mapped[:-1], inner_a, inner_b, \
        mapped[-1]
    knots = np.concatenate([[cuts[0]] * 4, np.repeat(cuts[1:-1], 3), [cuts[-1]] * 4])
    return BSplineCurve(3, knots, points, name=curve.name)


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
