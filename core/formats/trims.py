"""Trimming loops in a surface's (u, v) parameter plane, as the exchange format's version 2
holds them (docs/DESIGN.md, Exchange format): a surface's `trims` is a list of loops, the
outer one first; a loop is a list of 2-D BSplineCurves, each starting where the previous one
ends, the last ending where the first starts. The region kept is left of an outer loop run
counter-clockwise and left of a hole run clockwise (the convention of IGES 5.3 Sec. 4.34
entity 144 and of OpenNURBS's ON_BrepLoop); `orient` makes every reader's loops run so.
Reversal and the (u, v) swap are exact (knots mirrored, points reordered or their
coordinates exchanged); closure and domain checks sample the curves."""
import numpy as np

from ..bspline import BSplineCurve
from ..errors import InputError

CLOSURE_TOLERANCE = 1e-7  # a loop's gaps, relative to the size of the surface's domain
SAMPLES_PER_SPAN = 8  # points per knot span where areas and domain checks sample a curve


def reverse_curve(curve):
    """The same point set run backwards: knots a + b - t in reverse order (exact)."""
    knots = curve.knots[0] + curve.knots[-1] - curve.knots[::-1]
    weights = None if curve.weights is None else curve.weights[::-1]
    return BSplineCurve(curve.degree, knots, curve.points[::-1], weights, curve.name,
                        curve.meta)


def reverse_loop(loop):
    return [reverse_curve(c) for c in loop[::-1]]


def swap_uv_curve(curve):
    return BSplineCurve(curve.degree, curve.knots, curve.points[:, ::-1], curve.weights,
                        curve.name, curve.meta)


def samples(curve):
    """Points along the curve: SAMPLES_PER_SPAN per non-empty knot span, both ends included."""
    breaks = np.unique(curve.knots[curve.degree:len(curve.knots) - curve.degree])
    t = np.concatenate([np.linspace(a, b, SAMPLES_PER_SPAN, endpoint=False)
                        for a, b in zip(breaks[:-1], breaks[1:])] + [breaks[-1:]])
    return curve.evaluate(t)


def loop_polygon(loop):
    return np.concatenate([samples(c) for c in loop])


def signed_area(loop):
    """The (sampled) area the loop encloses: positive when it runs counter-clockwise."""
    p = loop_polygon(loop)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def gaps(loop):
    """Distance from each curve's end to the next one's start (the last to the first)."""
    ends = np.array([c.evaluate(c.domain[1])[0] for c in loop])
    starts = np.array([c.evaluate(c.domain[0])[0] for c in loop])
    return np.linalg.norm(np.roll(starts, -1, axis=0) - ends, axis=1)


def orient(loops):
    """The loops run outer counter-clockwise, holes clockwise (reversed where they do not)."""
    out = []
    for index, loop in enumerate(loops):
        area = signed_area(loop)
        out.append(reverse_loop(loop) if (area < 0) == (index == 0) else loop)
    return out


def swap_uv(loops):
    """The loops of the surface with u and v exchanged: coordinates swapped, then reversed so
    each keeps its sense (a swap mirrors the plane)."""
    return [reverse_loop([swap_uv_curve(c) for c in loop]) for loop in loops]


def check_loops(name, loops, domain, tolerance=CLOSURE_TOLERANCE):
    """InputError unless every loop is closed and inside the domain, each within `tolerance`
    of the domain's size."""
    (u0, u1), (v0, v1) = domain
    size = max(u1 - u0, v1 - v0)
    for index, loop in enumerate(loops):
        what = f"{name}: trimming loop {index} ({'outer' if index == 0 else 'hole'})"
        if not loop:
            raise InputError(f"{what} has no curves")
        for c in loop:
            if c.points.shape[1] != 2:
                raise InputError(f"{what}: its curves must be 2-D (u, v), got "
                                 f"{c.points.shape[1]}-D points")
        gap = float(gaps(loop).max())
        if gap > tolerance * size:
            raise InputError(f"{what} is not closed: a gap of {gap:.3g} in (u, v) between "
                             f"consecutive curves (domain size {size:.3g})")
        p = loop_polygon(loop)
        outside = np.maximum.reduce([u0 - p[:, 0], p[:, 0] - u1, v0 - p[:, 1], p[:, 1] - v1])
        if outside.max() > tolerance * size:
            raise InputError(f"{what} leaves the surface's domain [{u0:g}, {u1:g}] x "
                             f"[{v0:g}, {v1:g}] by {float(outside.max()):.3g}")
