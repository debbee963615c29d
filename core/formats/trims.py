"""Trimming loops in a surface's (u, v) parameter plane, as the exchange format's version 2
holds them (docs/DESIGN.md, Exchange format): a surface's `trims` is a list of loops, the
outer one first; a loop is a list of 2-D BSplineCurves, each starting where the previous one
ends, the last ending where the first starts. The region kept is left of an outer loop run
counter-clockwise and left of a hole run clockwise (the convention of IGES 5.3 Sec. 4.34
entity 144 and of OpenNURBS's ON_BrepLoop); `orient` makes every reader's loops run so.
Reversal and the (u, v) swap are exact (knots mirrored, points reordered or their
coordinates exchanged); closure is measured on the surface, in model space (CAD files
close loops to their modelling tolerance, not exactly), the domain check samples the curves,
and so does the crossing check (two sampled edges that cross or touch: a loop crossing itself
or another loop, which no region is left of, or touching it, which the mesh cannot cut)."""
from __future__ import annotations

import numpy as np

from ..splines.bspline import (DEFAULT_RELATIVE_TOLERANCE, BSplineCurve, BSplineSurface,
                               bounding_box_diagonal, default_tolerance)
from ..errors import InputError
from ..splines import revolution
from ..splines.types import Interval, Points, Rectangle, Values

CLOSURE_TOLERANCE = DEFAULT_RELATIVE_TOLERANCE  # a loop's gaps on the surface, relative to its
# control net's bounding-box diagonal: the engine's default tolerance (bspline.default_tolerance);
# CAD files carry gaps of their modelling tolerance (the impeller: up to 6e-4)
DOMAIN_TOLERANCE = 1e-7  # how far a loop may leave the domain, relative to the domain's size
THIN_LOOP = 0.1  # a loop whose control polygon's area is below this fraction of its bounding
# box is oriented by its sampled curves (the polygon's sign is sure for fuller loops)
SAMPLES_PER_SPAN = 8  # points per knot span where areas and domain checks sample a curve
NEIGHBOURS = 2  # sampled edges this near along one loop are not tested against each other (a
# joint's gap within CLOSURE_TOLERANCE may make neighbours overlap: not a crossing)
TOUCH = 1e-9  # of the domain's size: edges nearer than this touch
ISO_TOLERANCE = 1e-12  # a segment is an iso-line when one coordinate moves less (of the domain)
FIT_TOLERANCE = 1e-9  # a fitted trim's distance on the surface, of the surface's size
FIT_SAMPLES = 8  # points per Hermite piece where a fit is measured
FIT_HALVINGS = 10  # at most this many halvings of the pieces
FIT_PIECES = 4096  # and at most this many pieces
JOIN_MERGE = 1e-9  # a map's join this near a knot (of the curve's domain) is the knot
NEWTON_STEPS = 8  # Newton's steps to a join's crossing (quadratic: rounding after ~5)

Loop = list[BSplineCurve]  # a closed trimming loop: 2-D curves in (u, v), end to start
AngleMaps = tuple[Interval | None, Interval | None]  # per parameter: None (kept as it is) or
# the (start, sweep) of revolution's angle map (an angle onto a rational arc's parameter)


def reverse_curve(curve: BSplineCurve) -> BSplineCurve:
    """The same point set run backwards: knots a + b - t in reverse order (exact)."""
    knots = curve.knots[0] + curve.knots[-1] - curve.knots[::-1]
    weights = None if curve.weights is None else curve.weights[::-1]
    return BSplineCurve(curve.degree, knots, curve.points[::-1], weights, curve.name,
                        curve.meta)


def reverse_loop(loop: Loop) -> Loop:
    return [reverse_curve(c) for c in loop[::-1]]


def swap_uv_curve(curve: BSplineCurve) -> BSplineCurve:
    return BSplineCurve(curve.degree, curve.knots, curve.points[:, ::-1], curve.weights,
                        curve.name, curve.meta)


def samples(curve: BSplineCurve) -> Points:
    """Points along the curve: SAMPLES_PER_SPAN per non-empty knot span, both ends included."""
    breaks = np.unique(curve.knots[curve.degree:len(curve.knots) - curve.degree])
    steps = np.arange(SAMPLES_PER_SPAN) / SAMPLES_PER_SPAN
    t = (breaks[:-1, None] + np.diff(breaks)[:, None] * steps).ravel()
    return curve.evaluate(np.r_[t, breaks[-1]])


def loop_polygon(loop: Loop) -> Points:
    return np.concatenate([samples(c) for c in loop])


def signed_area(loop: Loop) -> float:
    """The (sampled) area the loop encloses: positive when it runs counter-clockwise."""
    return signed_area_of(loop_polygon(loop))


def end_points(curve: BSplineCurve) -> tuple[Points, Points]:
    """(start, end): the end control points of a clamped curve, else evaluated."""
    p, k = curve.degree, curve.knots
    if k[0] == k[p] and k[-1] == k[-p - 1]:
        return curve.points[0], curve.points[-1]
    start, end = curve.evaluate(curve.domain)
    return start, end


def gaps(loop: Loop) -> Values:
    """Distance from each curve's end to the next one's start (the last to the first)."""
    starts, ends = (np.array(a) for a in zip(*(end_points(c) for c in loop)))
    return np.linalg.norm(np.roll(starts, -1, axis=0) - ends, axis=1)


def signed_area_of(polygon: Points) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def orient(loops: list[Loop], polygons: list[Points] | None = None) -> list[Loop]:
    """The loops run outer counter-clockwise, holes clockwise (reversed where they do not)."""
    polygons = polygons or [loop_polygon(loop) for loop in loops]
    return [reverse_loop(loop) if (signed_area_of(polygon) < 0) == (index == 0) else loop
            for index, (loop, polygon) in enumerate(zip(loops, polygons))]


def control_polygon(loop: Loop) -> Points:
    """The loop's control points in order: the curves lie in the convex hull of their control
    points (positive weights), and the polygon's signed area has the loop's sign unless the
    loop is thin (then `polygon_or_samples` samples the curves instead)."""
    return np.concatenate([c.points for c in loop])


def polygon_or_samples(loop: Loop) -> Points:
    """The control polygon where it decides the orientation and the domain check for sure
    enough (its area at least THIN_LOOP of its bounding box's), else the sampled curves."""
    polygon = control_polygon(loop)
    box = np.prod(np.ptp(polygon, axis=0))
    if box > 0 and abs(signed_area_of(polygon)) >= THIN_LOOP * box:
        return polygon
    return loop_polygon(loop)


def prepare(surface: BSplineSurface, loops: list[Loop]) -> tuple[list[Loop], float]:
    """A reader's loops oriented (orient) and checked (check_loops): (loops, largest gap).
    Orientation and domain are judged on the control polygons where they decide (the curves
    lie in their convex hull; a thin loop or a control point outside the domain: sampled)."""
    polygons = [polygon_or_samples(loop) for loop in loops]
    loops = orient(loops, polygons)
    (u0, u1), (v0, v1) = surface.domain
    margin = DOMAIN_TOLERANCE * max(u1 - u0, v1 - v0)
    polygons = [p if (p[:, 0].min() >= u0 - margin and p[:, 0].max() <= u1 + margin
                      and p[:, 1].min() >= v0 - margin and p[:, 1].max() <= v1 + margin)
                else loop_polygon(loop) for loop, p in zip(loops, polygons)]
    return loops, check_loops(surface, loops, polygons)


def outer_first(loops: list[Loop]) -> list[Loop]:
    """The loops with the one enclosing the largest area first (a reader's outer loop where
    the file does not say which, as IGES 5.3's 143 does not: the outer loop encloses the
    holes, so its area is the largest), the others in their order."""
    areas = [abs(signed_area_of(polygon_or_samples(loop))) for loop in loops]
    outer = int(np.argmax(areas))
    return [loops[outer]] + loops[:outer] + loops[outer + 1:]


def swap_uv(loops: list[Loop]) -> list[Loop]:
    """The loops of the surface with u and v exchanged: coordinates swapped, then reversed so
    each keeps its sense (a swap mirrors the plane)."""
    return [reverse_loop([swap_uv_curve(c) for c in loop]) for loop in loops]


def model_gaps(surface: BSplineSurface, loop: Loop) -> Values:
    """Distance on the surface, in model space, from each curve's end to the next one's start."""
    starts, ends = (np.array(a) for a in zip(*(end_points(c) for c in loop)))
    both = surface.evaluate(np.r_[np.roll(starts[:, 0], -1), ends[:, 0]],
                            np.r_[np.roll(starts[:, 1], -1), ends[:, 1]])
    return np.linalg.norm(both[:len(loop)] - both[len(loop):], axis=1)


def crossing(polygons: list[Points], size: float) -> tuple[int, int] | None:
    """The loops (k, l), k <= l, of two edges of the closed polygons that cross or touch (each
    one's ends on both sides of the other's line or within TOUCH * size of it, their boxes
    overlapping), or None. Edges within NEIGHBOURS of each other along one loop, and edges of
    no length, are not tested. A sweep along u: edges sorted by their smallest u, each tested
    against the edges starting before it ends (de Berg et al., Computational Geometry, Sec. 2.1,
    on the u axis alone)."""
    a = np.concatenate(polygons)
    b = np.concatenate([np.roll(p, -1, axis=0) for p in polygons])
    loop = np.concatenate([np.full(len(p), k) for k, p in enumerate(polygons)])
    index = np.concatenate([np.arange(len(p)) for p in polygons])
    length = np.concatenate([np.full(len(p), len(p)) for p in polygons])
    eps = TOUCH * size
    edge = np.linalg.norm(b - a, axis=1)
    low, high = np.minimum(a, b) - eps, np.maximum(a, b) + eps
    order = np.argsort(low[:, 0], kind="stable")
    starts = low[order, 0]
    count = np.searchsorted(starts, high[order, 0], side="right") - np.arange(len(order)) - 1
    count = np.maximum(count, 0)
    first = np.repeat(np.arange(len(order)), count)
    second = first + 1 + np.arange(len(first)) - np.repeat(np.cumsum(count) - count, count)
    i, j = order[first], order[second]
    apart = np.abs(index[i] - index[j])
    near = (loop[i] == loop[j]) & (np.minimum(apart, length[i] - apart) <= NEIGHBOURS)
    keep = ((low[i, 1] <= high[j, 1]) & (low[j, 1] <= high[i, 1]) & ~near
            & (edge[i] > eps) & (edge[j] > eps))
    i, j = i[keep], j[keep]

    def meets(p, q, r, s, along):  # r and s on both sides of the line p q, or on it
        d = ((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]),
             (q[:, 0] - p[:, 0]) * (s[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (s[:, 0] - p[:, 0]))
        return (d[0] * d[1] <= 0) | (np.minimum(np.abs(d[0]), np.abs(d[1])) <= eps * along)

    touches = meets(a[i], b[i], a[j], b[j], edge[i]) & meets(a[j], b[j], a[i], b[i], edge[j])
    if not touches.any():
        return None
    k = int(np.flatnonzero(touches)[0])
    return tuple(sorted((int(loop[i[k]]), int(loop[j[k]]))))


def check_loops(surface: BSplineSurface, loops: list[Loop],
                polygons: list[Points] | None = None) -> float:
    """The largest gap (model space) of the surface's loops; InputError unless every loop is
    made of 2-D curves, closed on the surface within CLOSURE_TOLERANCE of its control net's
    bounding-box diagonal, inside its domain within DOMAIN_TOLERANCE of the domain's size, and
    no loop crossing itself or another (`crossing`, on the sampled curves)."""
    (u0, u1), (v0, v1) = surface.domain
    size = max(u1 - u0, v1 - v0)
    allowed = default_tolerance(surface)
    largest = 0.0
    for index, loop in enumerate(loops):
        what = f"{surface.name}: trimming loop {index} ({'outer' if index == 0 else 'hole'})"
        if not loop:
            raise InputError(f"{what} has no curves")
        for c in loop:
            if c.points.shape[1] != 2:
                raise InputError(f"{what}: its curves must be 2-D (u, v), got "
                                 f"{c.points.shape[1]}-D points")
        p = loop_polygon(loop) if polygons is None else polygons[index]
        outside = np.maximum.reduce([u0 - p[:, 0], p[:, 0] - u1, v0 - p[:, 1], p[:, 1] - v1])
        if outside.max() > DOMAIN_TOLERANCE * size:
            raise InputError(f"{what} leaves the surface's domain [{u0:g}, {u1:g}] x "
                             f"[{v0:g}, {v1:g}] by {float(outside.max()):.3g}")
        gap = float(model_gaps(surface, loop).max())
        if gap > allowed:
            raise InputError(f"{what} is not closed: a gap of {gap:.3g} on the surface between "
                             f"consecutive curves, more than {CLOSURE_TOLERANCE:g} of the "
                             f"surface's size ({allowed:.3g})")
        largest = max(largest, gap)
    crossed = crossing([loop_polygon(loop) for loop in loops], size)
    if crossed is not None:
        k, m = crossed
        names = [f"trimming loop {n} ({'outer' if n == 0 else 'hole'})" for n in (k, m)]
        raise InputError(f"{surface.name}: {names[0]} crosses or touches "
                         f"{'itself' if k == m else names[1]}")
    return largest


# ------------------------------------------- loops into the parameters of a rational arc

def angle_mapped(uv: Points, maps: AngleMaps) -> Points:
    """(u, v) pairs through the maps: an angle coordinate onto the arc's parameter
    (revolution.angle_parameter), the others kept."""
    out = np.array(uv, dtype=float)
    for axis, arc_range in enumerate(maps):
        if arc_range is not None:
            out[..., axis] = revolution.angle_parameter(out[..., axis], *arc_range)
    return out


def angle_rates(uv: Points, maps: AngleMaps) -> Points:
    """d(mapped parameter) / d(parameter) per coordinate at each (u, v)."""
    out = np.ones_like(np.asarray(uv, dtype=float))
    for axis, arc_range in enumerate(maps):
        if arc_range is not None:
            out[..., axis] = revolution.angle_parameter_rate(uv[..., axis], *arc_range)
    return out


def turned_into_ranges(loops: list[Loop], maps: AngleMaps) -> list[Loop]:
    """The loops, each moved by whole turns along each angle coordinate so that its middle lies
    in the map's range (a file may give an angle 2 pi away from its surface's range: the same
    point). Exact: whole turns of 2 pi added to control points."""
    moved = []
    for loop in loops:
        points = np.concatenate([c.points for c in loop])
        shift = np.zeros(2)
        for axis, arc_range in enumerate(maps):
            if arc_range is not None:
                start, sweep = arc_range
                middle = 0.5 * (points[:, axis].min() + points[:, axis].max())
                shift[axis] = 2 * np.pi * np.round((start + 0.5 * sweep - middle) / (2 * np.pi))
        moved.append(loop if not shift.any() else [
            BSplineCurve(c.degree, c.knots, c.points + shift, c.weights, c.name, c.meta)
            for c in loop])
    return moved


def is_box_boundary(loops: list[Loop], box: Rectangle) -> bool:
    """Whether the loops are one loop of iso segments each on a side of the box: a surface's
    natural bounds when the box is its domain."""
    if len(loops) != 1:
        return False
    size = max(hi - lo for lo, hi in box)
    sides = np.array([box[0][0], box[0][1], box[1][0], box[1][1]])
    tolerance = ISO_TOLERANCE * size
    for curve in loops[0]:
        if not iso_segments(curve, size):
            return False
        p = curve.points
        along_u = np.abs(p[:, 1, None] - sides[None, 2:]).max(axis=0).min() <= tolerance
        along_v = np.abs(p[:, 0, None] - sides[None, :2]).max(axis=0).min() <= tolerance
        if not (along_u or along_v):
            return False
    return True


def iso_segments(curve: BSplineCurve, size: float) -> bool:
    """Whether the curve is degree 1 with every segment along u or along v (within
    ISO_TOLERANCE of `size`): then its image under separable monotone maps is the polyline
    through its mapped control points, exactly."""
    if curve.degree != 1:
        return False
    steps = np.abs(np.diff(curve.points, axis=0))
    return bool(np.all(steps.min(axis=1) <= ISO_TOLERANCE * size))


def mapped_loops(loops: list[Loop], maps: AngleMaps,
                 surface: BSplineSurface) -> tuple[list[Loop], int]:
    """(the loops in the surface's parameters, how many curves were fitted) of loops given in
    angles: iso segments exactly (their control points mapped), other curves `fitted_curve`
    within FIT_TOLERANCE of the surface's size."""
    size = max(hi - lo for lo, hi in surface.domain)
    tolerance = FIT_TOLERANCE * bounding_box_diagonal(surface)
    mapped, fitted = [], 0
    for loop in loops:
        curves = []
        for curve in loop:
            if iso_segments(curve, size) or all(m is None for m in maps):
                curves.append(BSplineCurve(curve.degree, curve.knots,
                                           angle_mapped(curve.points, maps), curve.weights,
                                           curve.name))
            else:
                curves.append(fitted_curve(curve, maps, surface, tolerance))
                fitted += 1
        mapped.append(curves)
    return mapped, fitted


def fitted_curve(curve: BSplineCurve, maps: AngleMaps, surface: BSplineSurface,
                 tolerance: float) -> BSplineCurve:
    """The image m(t) = maps(c(t)) of a 2-D curve, fitted: cubic Hermite pieces (the curve's
    knot spans cut evenly) through the exact mapped points and derivatives m'(t) =
    rate(c(t)) c'(t) (Bezier points m0, m0 + dt m0' / 3, m1 - dt m1' / 3, m1: NURBS Book Sec.
    9.3.4's local cubic interpolation), the pieces halved (as many times at once as the error's
    order seen so far says the tolerance needs) until the fit is within `tolerance` of the
    exact image on the surface, in model space (FIT_SAMPLES per piece); the pieces also end
    where the curve crosses a map's joins (`_map_joins`). InputError when FIT_HALVINGS
    (FIT_PIECES) do not reach it. Meta `fit_error`: the distance reached."""
    knots = np.unique(curve.knots[curve.degree:len(curve.knots) - curve.degree])
    joins = _map_joins(curve, maps)
    # a join at a knot (a file's pcurve broken where the map is: 12 digits apart) cuts no
    # sliver of a piece
    near = np.abs(joins[:, None] - knots[None]).min(axis=1, initial=np.inf) <= \
        JOIN_MERGE * (knots[-1] - knots[0])
    breaks = np.unique(np.r_[knots, joins[~near]])
    steps = (np.arange(1, FIT_SAMPLES + 1) - 0.5) / FIT_SAMPLES
    halving, previous = 0, None  # previous: (halving, error) of the last fit measured
    while halving <= FIT_HALVINGS and (len(breaks) - 1) * 2 ** halving <= FIT_PIECES:
        cuts = np.unique(np.concatenate([np.linspace(a, b, 2 ** halving + 1)
                                         for a, b in zip(breaks[:-1], breaks[1:])]))
        fit = _hermite(curve, cuts, maps)
        t = (cuts[:-1, None] + np.diff(cuts)[:, None] * steps).ravel()
        exact = angle_mapped(curve.evaluate(t), maps)
        error = np.linalg.norm(surface.evaluate(*fit.evaluate(t).T)
                               - surface.evaluate(*exact.T), axis=1).max()
        if error <= tolerance:
            fit.meta["fit_error"] = float(error)
            return fit
        # the halvings still needed at the order seen so far (4 for a smooth image): the
        # pieces the tolerance needs are made at once, not through every halving between
        order = 4.0 if previous is None else float(np.clip(
            np.log2(previous[1] / error) / (halving - previous[0]), 1.0, 4.0))
        previous = (halving, error)
        halving += max(1, int(np.ceil(np.log2(error / tolerance) / order)))
    raise InputError(f"{surface.name}: a trim (not an iso-line of its angles) not fitted within "
                     f"{FIT_TOLERANCE:g} of the surface's size in {FIT_PIECES} cubic pieces")


def _map_joins(curve, maps):
    """The curve's parameters where it crosses the angle maps' piece joins (where a map's
    second derivative jumps: a Hermite piece across one would converge as h^2 only): sign
    changes on dense samples, then Newton's steps kept inside each bracket (a bisection where
    a step leaves it), all crossings at once."""
    breaks = np.unique(curve.knots[curve.degree:len(curve.knots) - curve.degree])
    t = np.unique(np.concatenate([np.linspace(a, b, 4 * FIT_SAMPLES + 1)
                                  for a, b in zip(breaks[:-1], breaks[1:])]))
    found = [np.empty(0)]
    for axis, arc_range in enumerate(maps):
        if arc_range is None:
            continue
        start, sweep = arc_range
        pieces = revolution.arc_pieces(sweep)
        joins = start + sweep * np.arange(1, pieces) / pieces
        values = curve.evaluate(t)[:, axis, None] - joins  # (samples, joins)
        i, j = np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)
        lo, hi = t[i], t[i + 1]
        x = lo + (hi - lo) * values[i, j] / (values[i, j] - values[i + 1, j])  # the secant
        for _ in range(NEWTON_STEPS):
            point, tangent = curve.derivatives(x, 1)[:2, :, axis]
            gap = point - joins[j]
            low_side = gap * values[i, j] > 0
            lo, hi = np.where(low_side, x, lo), np.where(low_side, hi, x)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = x - gap / tangent
            x = np.where((step >= lo) & (step <= hi), step, 0.5 * (lo + hi))
        found.append(x)
    return np.concatenate(found)


def _hermite(curve, cuts, maps):
    """The piecewise cubic through the mapped curve at the cuts, with its exact derivatives
    (interior knots triple: each piece a Bezier segment); each piece's end derivative taken
    from inside it (one ulp before the cut: a curve's own C0 knots keep their corners)."""
    point, tangent = curve.derivatives(cuts, 1)[:2]
    before = np.nextafter(cuts[1:], -np.inf)
    tangent_before = curve.derivatives(before, 1)[1]
    mapped = angle_mapped(point, maps)
    leaving = angle_rates(point[:-1], maps) * tangent[:-1]
    arriving = angle_rates(point[1:], maps) * tangent_before
    step = np.diff(cuts)[:, None]
    pieces = len(step)
    points = np.empty((3 * pieces + 1, 2))
    points[0:-1:3], points[-1] = mapped[:-1], mapped[-1]
    points[1::3] = mapped[:-1] + step * leaving / 3
    points[2::3] = mapped[1:] - step * arriving / 3
    knots = np.concatenate([[cuts[0]] * 4, np.repeat(cuts[1:-1], 3), [cuts[-1]] * 4])
    return BSplineCurve(3, knots, points, name=curve.name)
