"""Trimming loops in a surface's (u, v) parameter plane, as the exchange format's version 2
holds them (docs/DESIGN.md, Exchange format): a surface's `trims` is a list of loops, the
outer one first; a loop is a list of 2-D BSplineCurves, each starting where the previous one
ends, the last ending where the first starts. The region kept is left of an outer loop run
counter-clockwise and left of a hole run clockwise (the convention of IGES 5.3 Sec. 4.34
entity 144 and of OpenNURBS's ON_BrepLoop); `orient` makes every reader's loops run so.
Reversal and the (u, v) swap are exact (knots mirrored, points reordered or their
coordinates exchanged); closure is measured on the surface, in model space (CAD files
close loops to their modelling tolerance, not exactly), the domain check samples the curves."""
from __future__ import annotations

import numpy as np

from ..splines.bspline import (DEFAULT_RELATIVE_TOLERANCE, BSplineCurve, BSplineSurface,
                               default_tolerance)
from ..errors import InputError
from ..splines.types import Points, Values

CLOSURE_TOLERANCE = DEFAULT_RELATIVE_TOLERANCE  # a loop's gaps on the surface, relative to its
# control net's bounding-box diagonal: the engine's default tolerance (bspline.default_tolerance);
# CAD files carry gaps of their modelling tolerance (the impeller: up to 6e-4)
DOMAIN_TOLERANCE = 1e-7  # how far a loop may leave the domain, relative to the domain's size
THIN_LOOP = 0.1  # a loop whose control polygon's area is below this fraction of its bounding
# box is oriented by its sampled curves (the polygon's sign is sure for fuller loops)
SAMPLES_PER_SPAN = 8  # points per knot span where areas and domain checks sample a curve

Loop = list[BSplineCurve]  # a closed trimming loop: 2-D curves in (u, v), end to start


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


def check_loops(surface: BSplineSurface, loops: list[Loop],
                polygons: list[Points] | None = None) -> float:
    """The largest gap (model space) of the surface's loops; InputError unless every loop is
    made of 2-D curves, closed on the surface within CLOSURE_TOLERANCE of its control net's
    bounding-box diagonal and inside its domain within DOMAIN_TOLERANCE of the domain's size."""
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
    return largest
