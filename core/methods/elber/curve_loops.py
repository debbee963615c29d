"""Trimming the self-intersection loops of a planar offset curve (`trim`): local loops where
tau = T . T_d < 0 (roots of an exact B-spline), global loops by intersecting pieces monotone in
x and y, the valid arcs chained into B-spline curves cut from the approximation.
Paper: Elber & Cohen, Sec. 4 (Eq. 15, Fig. 5-8, Appendix A). Notes: docs/methods/elber.md.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
import numpy as np

from ...splines import algebra, bezier, knot_ops
from ...splines.bspline import BSplineCurve
from ...errors import InputError
from ...splines.types import (Array, ArrayLike, ControlPoints, Interval, Knots, Parameters, Points,
                              Values)

RELATIVE_TOLERANCE = 1e-6   # default tolerance: this fraction of the curve's size
ROOT_WIDTH = 1e-13          # roots are isolated to this fraction of the parameter domain
MAX_PAIRS = 200000          # intersection candidates kept per subdivision level
SAMPLES_PER_SPAN = 32       # base-curve samples per knot span for the clearance search


# ------------------------------------------------------------------------------ planarity

def plane_of(curve: BSplineCurve) -> tuple[float, Points, Points]:
    """(deviation, normal, origin) of the plane best fitting the control points (SVD).

    A planar B-spline has planar control points (its basis is linearly independent), so the
    largest distance of a control point from the plane is 0 exactly when the curve is planar.
    The normal is oriented: +z for the xy plane, otherwise positive z, then y, then x part.
    """
    points = np.asarray(curve.points, dtype=float)
    if points.shape[1] == 2:
        return 0.0, np.array([0.0, 0.0, 1.0]), np.zeros(3)
    if points.shape[1] != 3:
        raise InputError(f"{curve.name}: an offset curve needs 2-D or 3-D points, "
                         f"got dimension {points.shape[1]}")
    origin = points.mean(axis=0)
    _, sigma, vt = np.linalg.svd(points - origin)
    normal = vt[-1]
    scale = max(float(np.ptp(points, axis=0).max()), 1e-300)
    if len(sigma) < 2 or sigma[1] <= 1e-12 * scale * np.sqrt(len(points)):
        normal = _normal_of_line(vt[0])  # a straight line: any plane through it, prefer +z
    deviation = float(np.abs((points - origin) @ normal).max())
    return deviation, _oriented(normal), origin


def _normal_of_line(direction):
    for axis in np.eye(3)[::-1]:  # z, then y, then x: the first not along the line
        normal = axis - (axis @ direction) * direction
        if np.linalg.norm(normal) > 1e-6:
            return normal / np.linalg.norm(normal)
    return np.array([0.0, 0.0, 1.0])


def _oriented(normal):
    for axis in (2, 1, 0):
        if abs(normal[axis]) > 1e-12:
            return normal if normal[axis] > 0 else -normal
    return normal


def default_tolerance(curve: BSplineCurve) -> float:
    points = np.asarray(curve.points, dtype=float)
    return RELATIVE_TOLERANCE * max(float(np.linalg.norm(np.ptp(points, axis=0))), 1e-300)


def is_planar(curve: BSplineCurve, tol: float | None = None) -> tuple[bool, Points]:
    """(planar, B_o): whether every control point lies within `tol` (a length; default
    1e-9 of the curve's size) of one plane, and that plane's oriented normal B_o."""
    deviation, normal, _ = plane_of(curve)
    if tol is None:
        tol = 1e-3 * default_tolerance(curve)
    return bool(deviation <= tol), normal


def not_planar_message(curve: BSplineCurve) -> str:
    """The refusal text for a curve that is not planar (for elber.py's InputError)."""
    deviation, normal, _ = plane_of(curve)
    return (f"{curve.name}: the curve is not planar (its control points leave their best "
            f"plane, normal {np.round(normal, 6).tolist()}, by up to {deviation:.3g}); the "
            f"offset of a curve is defined in its plane (N_o = B_o x T, Eq. 2): give a "
            f"planar curve")


def plane_frame(normal: Points) -> tuple[Points, Points]:
    """Orthonormal e1, e2 with e1 x e2 = normal (e1 = x, e2 = y for the +z normal)."""
    axis = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = axis - (axis @ normal) * normal
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(normal, e1)


def to_plane(curve: BSplineCurve, origin: Points, e1: Points, e2: Points) -> BSplineCurve:
    """The curve in the plane's coordinates (x, y) (affine map of the control points)."""
    points = np.asarray(curve.points, dtype=float)
    if points.shape[1] == 2:
        flat = points.copy()
    else:
        flat = np.stack([(points - origin) @ e1, (points - origin) @ e2], axis=1)
    return BSplineCurve(curve.degree, curve.knots, flat, curve.weights, curve.name)


# ------------------------------------------------------------------ roots of scalar splines

def tangent_numerator(curve: BSplineCurve) -> BSplineCurve:
    """A polynomial B-spline positive multiple of C'(t): C' itself, or for C = N / w the
    numerator N' w - N w' of C' = (N' w - N w') / w^2 (the sign is all tau needs)."""
    if curve.rational:
        return algebra.rational_derivative(curve)[0]
    plain = BSplineCurve(curve.degree, curve.knots, curve.points, None, curve.name)
    return algebra.derivative(plain)


def tau_spline(base: BSplineCurve, approx: BSplineCurve) -> BSplineCurve:
    """tau(t) = T(t) . T_d(t) exactly as a scalar B-spline (Sec. 4, Fig. 6 (c)), from the
    unnormalised tangents: its sign is the sign of (1 - kappa d) (Eq. 15)."""
    return algebra.dot(tangent_numerator(base), tangent_numerator(approx))


def spline_roots(f: BSplineCurve) -> Parameters:
    """The parameters where the scalar B-spline f changes sign, from its coefficients.

    Each Bezier piece is kept while its control polygon changes sign and split at its middle
    (de Casteljau, A1.5) until its polygon changes sign once with end values of opposite sign
    (then exactly one root: variation diminishing), which bisection and Newton's method
    locate; a piece narrower than ROOT_WIDTH still holding sign changes gives its midpoint.
    """
    pieces = knot_ops.bezier_pieces(knot_ops.clamp(f))
    coeffs = pieces.points[..., 0].copy()
    coeffs[np.abs(coeffs) <= 1e-14 * np.abs(coeffs).max(initial=0)] = 0.0  # round-off is 0
    lo, hi = pieces.intervals[0][:, 0], pieces.intervals[0][:, 1]
    a, b = f.domain
    min_width = ROOT_WIDTH * (b - a)
    singles, tiny = [], []
    while len(coeffs):
        keep = ~(np.all(coeffs > 0, axis=1) | np.all(coeffs < 0, axis=1)
                 | np.all(coeffs == 0, axis=1))
        coeffs, lo, hi = coeffs[keep], lo[keep], hi[keep]
        changes = np.count_nonzero(np.diff(np.where(coeffs >= 0, 1, -1), axis=1), axis=1)
        single = (changes == 1) & (coeffs[:, 0] * coeffs[:, -1] < 0)
        singles.append((coeffs[single], lo[single], hi[single]))
        narrow = ~single & (hi - lo <= min_width)
        tiny.append(0.5 * (lo[narrow] + hi[narrow]))
        split = ~single & ~narrow
        coeffs, lo, hi = coeffs[split], lo[split], hi[split]
        if len(coeffs):
            left, right = bezier.split(coeffs.T, 0.5)
            mid = 0.5 * (lo + hi)
            coeffs = np.concatenate([left.T, right.T])
            lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
    roots = [_single_roots(*group) for group in singles]
    return np.unique(np.concatenate(roots + tiny + [np.zeros(0)]))


def _single_roots(coeffs, lo, hi):
    """The one root of each Bezier piece (m, p + 1) on [lo, hi]: bisection, then Newton."""
    if len(coeffs) == 0:
        return np.zeros(0)
    left, right = np.zeros(len(coeffs)), np.ones(len(coeffs))
    start_negative = coeffs[:, 0] < 0
    for _ in range(40):  # bisection on the local parameter: 2^-40 of the piece
        mid = 0.5 * (left + right)
        negative = bezier._de_casteljau(coeffs, mid) < 0
        move_left = negative == start_negative
        left, right = np.where(move_left, mid, left), np.where(move_left, right, mid)
    s = 0.5 * (left + right)
    degree = coeffs.shape[1] - 1
    slope = degree * np.diff(coeffs, axis=1)
    for _ in range(3):  # Newton's method polishes, kept inside the bracket
        value, derivative = bezier._de_casteljau(coeffs, s), bezier._de_casteljau(slope, s)
        step = np.divide(value, derivative, out=np.zeros_like(value), where=derivative != 0)
        s = np.clip(s - step, left, right)
    return lo + s * (hi - lo)


def negative_regions(f: BSplineCurve) -> list[Interval]:
    """The parameter intervals [t0, t1] on which the scalar spline f is negative: between
    consecutive sign changes (and the domain ends), classified by f at their middles."""
    a, b = f.domain
    bounds = np.unique(np.concatenate([[a], spline_roots(f), [b]]))
    if len(bounds) < 2:
        return []
    middle = 0.5 * (bounds[:-1] + bounds[1:])
    negative = f.evaluate(middle)[:, 0] < 0
    regions = []
    for lo, hi, neg in zip(bounds[:-1], bounds[1:], negative):
        if not neg:
            continue
        if regions and regions[-1][1] == lo:
            regions[-1][1] = hi
        else:
            regions.append([lo, hi])
    return [tuple(r) for r in regions]


def monotone_breaks(curve2d: BSplineCurve) -> Parameters:
    """Parameters where x'(t) or y'(t) of a planar curve changes sign (from coefficients)."""
    tangent = tangent_numerator(curve2d)
    roots = []
    for axis in range(2):
        component = BSplineCurve(tangent.degree, tangent.knots, tangent.points[:, axis:axis + 1])
        if np.abs(component.points).max() <= 1e-12 * np.abs(tangent.points).max():
            continue  # x (or y) constant: monotone everywhere
        roots.append(spline_roots(component))
    return np.unique(np.concatenate(roots)) if roots else np.zeros(0)


# ------------------------------------------------------------------------- intersections

def intersect_monotone(curve2d: BSplineCurve, pieces: Sequence[Interval], scale: float) -> Array:
    """All points where two of the given monotone pieces [s, e] of the planar curve meet.

    Recursive subdivision (Sec. 4, "curve-curve intersection"): a monotone piece lies in the
    box spanned by its end points, so pairs of sub-pieces whose boxes overlap are halved in
    parameter until tiny, then C(s) = C(t) is solved by Newton's method. Returns an (m, 2)
    array of parameter pairs s < t; pieces meeting only at a shared end are not listed.
    """
    pieces = np.asarray(pieces, dtype=float).reshape(-1, 2)
    i, j = np.triu_indices(len(pieces), 1)
    # Neighbours meeting at a regular point (C' != 0 there: one coordinate keeps its strict
    # monotonicity across the joint) share only that point: no need to intersect them.
    joint = pieces[i, 1] == pieces[j, 0]
    if np.any(joint):
        speed = np.linalg.norm(curve2d.derivatives(pieces[i[joint], 1], 1)[1], axis=1)
        width = curve2d.domain[1] - curve2d.domain[0]
        regular = np.zeros(len(i), dtype=bool)
        regular[joint] = speed > 1e-6 * scale / width
        i, j = i[~regular], j[~regular]
    a0, a1, b0, b1 = pieces[i, 0], pieces[i, 1], pieces[j, 0], pieces[j, 1]
    slack, small = 1e-9 * scale, 1e-7 * scale
    found = []
    for _ in range(200):
        if len(a0) == 0:
            break
        pa0, pa1, pb0, pb1 = np.split(curve2d.evaluate(np.concatenate([a0, a1, b0, b1])), 4)
        lo_a, hi_a = np.minimum(pa0, pa1), np.maximum(pa0, pa1)
        lo_b, hi_b = np.minimum(pb0, pb1), np.maximum(pb0, pb1)
        overlap = np.all((lo_a <= hi_b + slack) & (lo_b <= hi_a + slack), axis=1)
        a0, a1, b0, b1 = a0[overlap], a1[overlap], b0[overlap], b1[overlap]
        split_a = (hi_a - lo_a)[overlap].max(axis=1, initial=0) > small
        split_b = (hi_b - lo_b)[overlap].max(axis=1, initial=0) > small
        done = ~split_a & ~split_b
        found.append(np.stack([a0[done], a1[done], b0[done], b1[done]], axis=1))
        a0, a1, b0, b1 = a0[~done], a1[~done], b0[~done], b1[~done]
        split_a, split_b = split_a[~done], split_b[~done]
        # halve the sub-pieces still larger than `small` (a small one is kept whole)
        ma = np.where(split_a, 0.5 * (a0 + a1), a1)
        mb = np.where(split_b, 0.5 * (b0 + b1), b1)
        keep = np.concatenate([np.ones_like(split_a), split_b, split_a, split_a & split_b])
        a0, a1, b0, b1 = (np.concatenate(parts)[keep] for parts in (
            [a0, a0, ma, ma], [ma, ma, a1, a1], [b0, mb, b0, mb], [mb, b1, mb, b1]))
        if len(a0) > MAX_PAIRS:
            raise InputError(f"{curve2d.name}: the offset overlaps itself along a whole "
                             "stretch; its self-intersections cannot be isolated")
    boxes = np.concatenate(found + [np.zeros((0, 4))])
    return _unique_pairs(_newton_pairs(curve2d, *boxes.T, scale), curve2d.domain)


def _newton_pairs(curve2d, a0, a1, b0, b1, scale):
    """Solve C(s) - C(t) = 0 from the middles of tiny box pairs (Newton, 2x2 systems)."""
    s, t = 0.5 * (a0 + a1), 0.5 * (b0 + b1)
    if len(s) == 0:
        return np.zeros((0, 2))
    for _ in range(8):
        ds, dt = curve2d.derivatives(s, 1), curve2d.derivatives(t, 1)
        residual = ds[0] - dt[0]
        jac = np.stack([ds[1], -dt[1]], axis=2)  # (m, 2, 2): columns C'(s), -C'(t)
        det = np.linalg.det(jac)
        ok = np.abs(det) > 1e-300
        step = np.zeros_like(residual)
        step[ok] = np.linalg.solve(jac[ok], residual[ok][..., None])[..., 0]
        s, t = s - step[:, 0], t - step[:, 1]
        s, t = np.clip(s, *curve2d.domain), np.clip(t, *curve2d.domain)
    gap = np.linalg.norm(curve2d.evaluate(s) - curve2d.evaluate(t), axis=1)
    width = curve2d.domain[1] - curve2d.domain[0]
    inside = ((s >= a0 - 1e-6 * width) & (s <= a1 + 1e-6 * width)
              & (t >= b0 - 1e-6 * width) & (t <= b1 + 1e-6 * width))
    distinct = np.abs(t - s) > 1e-7 * width  # not the end shared by neighbouring pieces
    keep = (gap <= 1e-9 * scale) & inside & distinct
    return np.stack([np.minimum(s, t), np.maximum(s, t)], axis=1)[keep]


def _unique_pairs(hits, domain):
    if len(hits) == 0:
        return hits
    hits = hits[np.lexsort((hits[:, 1], hits[:, 0]))]
    close = 1e-7 * (domain[1] - domain[0])
    out = [hits[0]]
    for pair in hits[1:]:
        if np.any(np.all(np.abs(np.array(out) - pair) <= close, axis=1)):
            continue
        out.append(pair)
    return np.array(out)


# ------------------------------------------------------------------------------ clearance

def distance_function(distance: object) -> Callable[[ArrayLike], Values]:
    """t -> d(t) (array) for a number, a ScalarSpline (anything with evaluate) or a callable."""
    if isinstance(distance, (int, float, np.floating, np.integer)):
        value = float(distance)
        return lambda t: np.full(np.shape(t), value)
    if hasattr(distance, "evaluate"):
        return lambda t: np.asarray(distance.evaluate(np.asarray(t, dtype=float)), float).ravel()
    if callable(distance):
        return lambda t: np.broadcast_to(np.asarray(distance(np.asarray(t, float)), float),
                                         np.shape(t)).astype(float)
    raise InputError(f"distance must be a number, a scalar spline or a function of t, "
                     f"got {type(distance).__name__}")


def clearance(base2d: BSplineCurve, points: Points, radii: ArrayLike) -> Values:
    """min over s of |P - C(s)| - radius for each point P (its own |d(t)|): >= 0 when P is
    no closer to the base curve than the offset distance (a valid offset point), < 0 in a
    loop. The nearest point is bracketed by dense samples of the base curve
    (SAMPLES_PER_SPAN per knot span) and located by golden-section search in the bracket.
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    a, b = base2d.domain
    breaks = np.unique(np.clip(base2d.knots, a, b))
    steps = np.linspace(0, 1, SAMPLES_PER_SPAN, endpoint=False)
    s = np.append((breaks[:-1, None] + steps * np.diff(breaks)[:, None]).ravel(), b)
    samples = base2d.evaluate(s)
    best = np.empty(len(points), dtype=int)
    chunk = max(1, 2_000_000 // len(s))
    for start in range(0, len(points), chunk):
        block = points[start:start + chunk]
        best[start:start + chunk] = np.linalg.norm(block[:, None, :] - samples[None],
                                                   axis=2).argmin(axis=1)
    lo, hi = s[np.maximum(best - 1, 0)], s[np.minimum(best + 1, len(s) - 1)]

    def gap(t):
        return np.linalg.norm(points - base2d.evaluate(t), axis=1)

    ratio = (np.sqrt(5) - 1) / 2  # golden-section search (unimodal inside the bracket)
    x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    g1, g2 = gap(x1), gap(x2)
    for _ in range(40):
        left = g1 < g2  # the minimum lies in [lo, x2]: x2 becomes x1's old point, and so on
        hi, lo = np.where(left, x2, hi), np.where(left, lo, x1)
        fresh = np.where(left, hi - ratio * (hi - lo), lo + ratio * (hi - lo))
        g_fresh = gap(fresh)
        x1, x2 = np.where(left, fresh, x2), np.where(left, x1, fresh)
        g1, g2 = np.where(left, g_fresh, g2), np.where(left, g1, g_fresh)
    nearest = np.minimum(np.minimum(g1, g2), gap(s[best]))
    return nearest - np.abs(np.asarray(radii, dtype=float))


# --------------------------------------------------------------------------- sub-curves

def subcurve(curve: BSplineCurve, s: float, e: float) -> tuple[Knots, ControlPoints]:
    """The part of the curve on [s, e], exactly (knots s and e raised to multiplicity p, A5.4)."""
    p = curve.degree
    c = knot_ops.clamp(curve)
    new = [value for value in (s, e)
           for _ in range(max(0, p - knot_ops.multiplicity(c.knots, value)))]
    if new:
        c = knot_ops.refine_knots(c, new)
    k = int(np.searchsorted(c.knots, s, "right")) - p
    last = int(np.searchsorted(c.knots, e, "left"))
    hom = c.homogeneous()[k - 1:last]
    knots = np.concatenate([[s], c.knots[k:last + p], [e]])
    return knots, hom


def _chain_curve(approx, intervals, closed):
    """One C0 curve through sub-curves of approx on the intervals, in order; the k-th interval
    shifted to follow the previous one; end points of neighbours averaged at each join (and at
    the closing join of a closed chain). Returns (curve, shifts)."""
    p = approx.degree
    knots, hom = subcurve(approx, *intervals[0])
    shifts = [0.0]
    for s, e in intervals[1:]:
        k2, h2 = subcurve(approx, s, e)
        shift = knots[-1] - s
        h2 = h2 * (hom[-1, -1] / h2[0, -1])  # same weight at the join (projective scaling)
        hom[-1] = 0.5 * (hom[-1] + h2[0])
        knots = np.concatenate([knots[:-1], k2[p + 1:] + shift])
        hom = np.concatenate([hom, h2[1:]])
        shifts.append(shift)
    if closed:
        joint = 0.5 * (hom[0, :-1] / hom[0, -1] + hom[-1, :-1] / hom[-1, -1])
        hom[0, :-1], hom[-1, :-1] = joint * hom[0, -1], joint * hom[-1, -1]
    weights = hom[:, -1] if approx.weights is not None else None
    curve = BSplineCurve(p, knots, hom[:, :-1] / hom[:, -1:], weights, approx.name,
                         dict(approx.meta))
    return curve, shifts


# ------------------------------------------------------------------------------ trimming

def _arcs(cuts, regions):
    """Consecutive cut intervals outside the dropped regions: (n, 2)."""
    lo, hi = cuts[:-1], cuts[1:]
    mid = 0.5 * (lo + hi)
    inside = np.zeros(len(mid), dtype=bool)
    for r0, r1 in regions:
        inside |= (mid > r0) & (mid < r1)
    return np.stack([lo, hi], axis=1)[~inside]


def _chains(arcs, valid, partners, closed):
    """Follow valid arcs: contiguously when the next arc is valid, else across the
    intersection at the arc's end to the valid arc leaving the other branch (whose arriving
    arc is purged), and across the seam of a closed curve. Returns [(arc indices, cycle)]."""
    starts = {round_key(s): i for i, (s, _) in enumerate(arcs)}
    ends = {round_key(e): i for i, (_, e) in enumerate(arcs)}

    def is_valid(index):
        return index is not None and valid[index]

    successor = {}
    for i in np.flatnonzero(valid):
        e = arcs[i][1]
        nxt = starts.get(round_key(e))
        if is_valid(nxt) and arcs[nxt][0] == e:
            successor[i] = (nxt, False)
            continue
        for other in partners.get(round_key(e), []):
            out, arriving = starts.get(round_key(other)), ends.get(round_key(other))
            if is_valid(out) and not is_valid(arriving):
                successor[i] = (out, True)
                break
    has_predecessor = {nxt for nxt, _ in successor.values()}
    chains, used = [], set()
    order = [i for i in np.flatnonzero(valid) if i not in has_predecessor]
    order += [i for i in np.flatnonzero(valid) if i in has_predecessor]
    for first in order:
        if first in used:
            continue
        chain, i, jump, cycle = [], first, False, False
        while True:
            used.add(i)
            chain.append((i, jump))
            if i not in successor:
                break
            i, jump = successor[i]
            if i == first:
                cycle = True
                break
            if i in used:
                break
        chains.append((chain, cycle))
    return chains


def round_key(value: float) -> float:
    return float(np.round(value, 12))


def _intervals_of(arcs, chain):
    """Merge contiguous arcs of a chain into parameter intervals, in chain order."""
    intervals = []
    for index, jump in chain:
        s, e = arcs[index]
        if intervals and not jump and intervals[-1][1] == s:
            intervals[-1][1] = e
        else:
            intervals.append([float(s), float(e)])
    return intervals


def trim(base: BSplineCurve, approx: BSplineCurve, distance: object,
         tolerance: float | None = None) -> list[BSplineCurve]:
    """The valid pieces of the offset approximation `approx` of the planar curve `base`.

    distance: the offset distance d (a number, or a ScalarSpline / callable d(t) for a
    variable distance), tolerance: a length (default: the largest of approx.meta's
    "tolerance" and "max_error" and 1e-6 of the curve's size): an arc is purged when it
    comes closer than |d(t)| - tolerance to the base curve. Returns a list of
    BSplineCurves with meta["trimmed"] = {local_loops, intersections ({t: [t1, t2],
    paper_sign: sign(d) T(t1) . N_o(t2), loop_purged, paper_rule_agrees}), cuts, removed,
    intervals, shifts, closed, tolerance}; a curve with nothing to trim comes back as one
    piece equal to approx.
    """
    planar, normal = is_planar(base)
    if not planar:
        raise InputError(not_planar_message(base))
    if approx.domain != base.domain:
        raise InputError(f"{approx.name}: the offset approximation's domain {approx.domain} "
                         f"differs from its base curve's {base.domain}")
    _, _, origin = plane_of(base)
    e1, e2 = plane_frame(normal)
    base2, approx2 = to_plane(base, origin, e1, e2), to_plane(approx, origin, e1, e2)
    distance_of = distance_function(distance)
    scale = max(float(np.linalg.norm(np.ptp(approx2.points, axis=0))), 1e-300)
    if tolerance is None:  # the approximation's own accuracy, when its maker recorded it
        tolerance = max([default_tolerance(approx2)] + [float(approx.meta[key]) for key in
                        ("tolerance", "max_error") if key in approx.meta])
    tolerance = float(tolerance)
    a, b = base.domain
    regions = negative_regions(tau_spline(base2, approx2))  # Sec. 4: local loops
    breaks = np.unique(np.concatenate([[a, b], [x for r in regions for x in r],
                                       monotone_breaks(approx2)]))
    breaks = _merge_close(breaks, 1e-10 * (b - a), keep=[a, b])
    pieces = _arcs(breaks, regions)
    hits = intersect_monotone(approx2, pieces, scale)  # Sec. 4: global loops
    cuts = _merge_close(np.unique(np.concatenate([breaks, hits.ravel()])), 1e-10 * (b - a),
                        keep=np.concatenate([[a, b], hits.ravel()]))
    arcs = _arcs(cuts, regions)
    valid = _valid_arcs(base2, approx2, distance_of, arcs, tolerance)
    partners = {}
    for t1, t2 in hits:
        partners.setdefault(round_key(t1), []).append(t2)
        partners.setdefault(round_key(t2), []).append(t1)
    closed = bool(np.linalg.norm(approx2.evaluate(a) - approx2.evaluate(b)) <= 1e-9 * scale)
    if closed:
        partners.setdefault(round_key(b), []).append(a)
    record = {
        "local_loops": [list(map(float, r)) for r in regions],
        "intersections": [_intersection_record(approx2, arcs, valid, t1, t2, distance_of)
                          for t1, t2 in hits],
        "cuts": [float(c) for c in cuts],
        "removed": [list(map(float, r)) for r in regions]
                   + [list(map(float, arc)) for arc, ok in zip(arcs, valid) if not ok],
        "tolerance": tolerance,
    }
    if not regions and len(hits) == 0 and np.all(valid):
        result = BSplineCurve(approx.degree, approx.knots, approx.points, approx.weights,
                              approx.name, dict(approx.meta))
        result.meta["trimmed"] = dict(record, intervals=[[a, b]], shifts=[0.0], closed=closed)
        return [result]
    out = []
    for chain, cycle in _chains(arcs, valid, partners, closed):
        intervals = _intervals_of(arcs, chain)
        curve, shifts = _chain_curve(approx, intervals, cycle)
        curve.meta["trimmed"] = dict(record, intervals=intervals, shifts=shifts, closed=cycle)
        out.append(curve)
    for index, curve in enumerate(out):
        if len(out) > 1:
            curve.name = f"{approx.name}.{index}"
    return out


def _merge_close(values, gap, keep):
    """Sorted values with neighbours closer than `gap` merged (preferring those in keep)."""
    out = []
    keep_keys = {round_key(k) for k in keep}
    for value in values:
        if out and value - out[-1] <= gap:
            if round_key(value) in keep_keys:
                out[-1] = value
            continue
        out.append(value)
    return np.array(out)


def _valid_arcs(base2, approx2, distance_of, arcs, tolerance):
    """An arc is valid unless one of 5 inner points comes closer to the base curve than
    |d(t)| - tolerance, d(t) the distance at the point's own parameter (the whole loop is
    then closer: Sec. 4, Fig. 8)."""
    if len(arcs) == 0:
        return np.zeros(0, dtype=bool)
    fractions = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
    params = (arcs[:, :1] + fractions * (arcs[:, 1:] - arcs[:, :1])).ravel()
    gaps = clearance(base2, approx2.evaluate(params), distance_of(params))
    gaps = gaps.reshape(len(arcs), -1)
    return gaps.min(axis=1) >= -tolerance


def _intersection_record(approx2, arcs, valid, t1, t2, distance_of):
    """What happened at one self-intersection C(t1) = C(t2), t1 < t2: whether the arc
    leaving t1 (the loop's start) was purged, and whether the paper's sign rule agrees."""
    sign = _paper_sign(approx2, t1, t2, distance_of)
    leaving = np.flatnonzero(arcs[:, 0] == t1)
    purged = bool(len(leaving) and not valid[leaving[0]])
    return {"t": [float(t1), float(t2)], "paper_sign": sign, "loop_purged": purged,
            "paper_rule_agrees": (sign < 0) == purged}


def _paper_sign(approx2, t1, t2, distance_of):
    """sign(d) * T(t1) . N_o(t2) at an intersection (Fig. 8): negative means the loop
    starting at t1 runs closer to the base curve than the offset amount."""
    tangent = approx2.derivatives(np.array([t1, t2]), 1)[1]
    normal = np.array([-tangent[1, 1], tangent[1, 0]])  # B_o x T with B_o = +z
    return float(np.sign(distance_of(np.array([t2]))[0]) * np.sign(tangent[0] @ normal))
