"""Fitting bicubic patches to the exact offset O = S + d N, and measuring how far a fit is from it:
the exact offset's derivatives, the fold scan, Bernstein and Hermite bases, boundary cubics,
least-squares inner points, patch nets as B-splines, and THE error of every offset result
(`OffsetDistance`, sampled both ways with nearest-point refinement), all on whole batches.
Paper: Satoh et al., Sec. 2 and Sec. 3.2 Steps 1-2 (Farouki 1986, Hoschek et al. 1989).
Notes: docs/methods/fitting.md.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..splines.bspline import BSplineSurface
from ..geometry import nearest
from ..splines.differential import cross, curvatures, norm
from ..geometry.nearest import offset_points
from ..splines.triangular import TriangularBezier, bernstein_values, lattice_points
from ..splines.types import (Array, ArrayLike, ControlPoints, Indices, Interval, Mask, Parameters,
                             Points, Values)

DEGENERATE_NUDGE = 1e-5   # a corner on a collapsed edge is evaluated this fraction inside


def dot(a: Points, b: Points) -> Values:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


# ---------------------------------------------------------------- the exact offset

def offset_derivatives(surface: BSplineSurface, distance: float, u: Parameters, v: Parameters,
                       twist: bool = True, nudge_poles: bool = True) -> tuple[Points, ...]:
    """(O, O_u, O_v, O_uv) of the exact offset at scattered (u, v); (O, O_u, O_v) without the
    twist.

    n = S_u x S_v, N = n / |n|; n_u = S_uu x S_v + S_u x S_uv, n_v = S_uv x S_v + S_u x S_vv,
    n_uv = S_uuv x S_v + S_uu x S_vv + S_u x S_uvv; N_u = (n_u - N (N.n_u)) / |n| and
    N_uv = [n_uv - N_v (N.n_u) - N (N_v.n_u + N.n_uv)] / |n| - N_u (N.n_v) / |n| (the
    derivative of N_u along v). Where |n| vanishes (a pole) the data are taken a step
    DEGENERATE_NUDGE of the domain inside (nudge_poles: Farouki's method needs a non-degenerate
    offset), or else O keeps its exact point S + d N with the limit normal and the derivatives
    of N are taken as 0 there (the pair method: its corner points stay on the exact offset).
    """
    u, v = np.array(u, dtype=float), np.array(v, dtype=float)
    order = 3 if twist else 2
    ders = surface.derivatives(u, v, order)
    bad = _pole(ders)
    if nudge_poles and np.any(bad):
        (u0, u1), (v0, v1) = surface.domain
        u[bad] += np.where(u[bad] < 0.5 * (u0 + u1), 1, -1) * DEGENERATE_NUDGE * (u1 - u0)
        v[bad] += np.where(v[bad] < 0.5 * (v0 + v1), 1, -1) * DEGENERATE_NUDGE * (v1 - v0)
        ders = surface.derivatives(u, v, order)
        bad = np.zeros_like(bad)
    su, sv, suu, suv, svv = ders[1, 0], ders[0, 1], ders[2, 0], ders[1, 1], ders[0, 2]
    n = cross(su, sv)
    length = np.where(bad, 1.0, norm(n))[:, None]
    unit = n / length
    inv = np.where(bad[:, None], 0.0, 1.0 / length)  # at a pole kept in place: N_u = N_v = 0
    if np.any(bad):
        unit[bad] = surface.normals(u, v, ders=ders)[0][bad]  # the limit normal
    n_u = cross(suu, sv) + cross(su, suv)
    n_v = cross(suv, sv) + cross(su, svv)
    unit_u = (n_u - unit * dot(unit, n_u)[:, None]) * inv
    unit_v = (n_v - unit * dot(unit, n_v)[:, None]) * inv
    offset = (ders[0, 0] + distance * unit, su + distance * unit_u, sv + distance * unit_v)
    if not twist:
        return offset
    n_uv = cross(ders[2, 1], sv) + cross(suu, svv) + cross(su, ders[1, 2])
    unit_uv = ((n_uv - unit_v * dot(unit, n_u)[:, None]
                - unit * (dot(unit_v, n_u) + dot(unit, n_uv))[:, None]) * inv
               - unit_u * (dot(unit, n_v)[:, None] * inv))
    return offset + (suv + distance * unit_uv,)


def _pole(ders):
    """Where |S_u x S_v| vanishes (relative to the largest |S_u|^2 + |S_v|^2 of the batch)."""
    scale = dot(ders[1, 0], ders[1, 0]).max(initial=0.0) + dot(ders[0, 1], ders[0, 1]).max(
        initial=0.0)
    return norm(cross(ders[1, 0], ders[0, 1])) <= 1e-10 * max(scale, 1e-300)


FOLD_SAMPLES = 5   # per span and direction (ends included) of the fold search's first pass
FOLD_LEVELS = 3    # refinements (x4 samples per direction) of the spans a fold may hide in
FOLD_MIN_SPANS = 8  # per direction: a surface of fewer knot spans is searched on this many
FOLD_BUDGET = 2 ** 18  # samples per refinement pass: the spans likeliest to fold go first


def _fold_values(surface, distance, u, v, scale=None):
    """max(d kmin, d kmax) at scattered (u, v) (0 at collapsed-edge points, whose curvature is
    the limit from inside; degeneracy judged against `scale`, see BSplineSurface.normals);
    `distance` a number or a function d(u, v). Returns (values, the scale used)."""
    ders = surface.derivatives(u, v, 2)
    if scale is None:
        scale = np.sqrt(max(float(np.max(dot(ders[1, 0], ders[1, 0]))),
                            float(np.max(dot(ders[0, 1], ders[0, 1]))), 1e-300))
    normals, degenerate, _ = surface.normals(u, v, ders=ders, scale=scale)
    _, _, kmin, kmax = curvatures(ders, normals)
    d = distance(u, v) if callable(distance) else distance
    return np.where(degenerate, 0.0, np.maximum(d * kmin, d * kmax)), scale


def _span_samples(breaks, spans, count):
    """(u, v) of a count x count grid (ends included) on every span (i, j) of `spans`."""
    local = np.linspace(0.0, 1.0, count)
    (bu, bv), (i, j) = breaks, spans
    u = bu[i, None] + local * (bu[i + 1] - bu[i])[:, None]
    v = bv[j, None] + local * (bv[j + 1] - bv[j])[:, None]
    return (np.repeat(u, count, axis=1).ravel(), np.tile(v, (1, count)).ravel())


def folded_spans(surface: BSplineSurface, distance: float,
                 breaks: Sequence[Parameters] | None = None) -> tuple[Array, Mask]:
    """Where the offset at distance d folds: d kappa >= 1 for a principal curvature kappa
    (signed along S_u x S_v, so positive d moves along the normal: O_u = (I - d W) S_u is
    singular at d kappa = 1), per span of `breaks` (default: the knot spans, subdivided to at
    least FOLD_MIN_SPANS a direction). Returns (worst, folded): the largest d kappa sampled
    per span and whether it reaches 1.

    An adaptive search, not a fixed grid (a fold in a thin sliver hides between grid points):
    FOLD_SAMPLES^2 samples per span, then every span that might still fold, its largest value
    plus twice its largest change between neighbouring samples reaching 1, is sampled again
    four times finer per direction, up to FOLD_LEVELS times; all spans at once, at most
    FOLD_BUDGET samples a pass (the spans whose largest value plus change is highest first)."""
    if breaks is None:
        breaks = default_fold_breaks(surface)
    shape = (len(breaks[0]) - 1, len(breaks[1]) - 1)
    worst = np.full(shape, -np.inf)
    spans = tuple(a.ravel() for a in np.indices(shape))
    count, scale = FOLD_SAMPLES, None  # degeneracy judged on the first pass's scale throughout
    for _level in range(FOLD_LEVELS + 1):
        values, scale = _fold_values(surface, distance, *_span_samples(breaks, spans, count),
                                     scale)
        grid = values.reshape(len(spans[0]), count, count)
        top = grid.max(axis=(1, 2))
        worst[spans] = np.maximum(worst[spans], top)
        change = np.maximum(np.abs(np.diff(grid, axis=1)).max(axis=(1, 2)),
                            np.abs(np.diff(grid, axis=2)).max(axis=(1, 2)))
        reach = top + 2.0 * change
        keep = np.flatnonzero((top < 1.0) & (reach >= 1.0))
        count = 4 * (count - 1) + 1
        keep = keep[np.argsort(-reach[keep], kind="stable")[:FOLD_BUDGET // count ** 2]]
        spans = tuple(a[keep] for a in spans)
        if not len(spans[0]):
            break
    return worst, worst >= 1.0


def default_fold_breaks(surface: BSplineSurface) -> tuple[Parameters, ...]:
    """The knot spans of the domain, each cut into equal parts so that every direction has at
    least FOLD_MIN_SPANS spans."""
    out = []
    for knots, domain in zip(surface.knots, surface.domain):
        spans = np.unique(np.clip(knots, *domain))
        out.append(subdivide(spans, max(1, -(-FOLD_MIN_SPANS // (len(spans) - 1)))))
    return tuple(out)


def fold_region(surface: BSplineSurface,
                distance: float) -> tuple[float, Interval, Interval] | None:
    """Where the offset folds (folded_spans on default_fold_breaks): None, or (the largest
    d kappa, (u_lo, u_hi), (v_lo, v_hi)) with the parameter box of the folding spans."""
    breaks = default_fold_breaks(surface)
    worst, folded = folded_spans(surface, distance, breaks)
    if not folded.any():
        return None
    iu, iv = np.nonzero(folded)
    return (float(worst.max()), (breaks[0][iu.min()], breaks[0][iu.max() + 1]),
            (breaks[1][iv.min()], breaks[1][iv.max() + 1]))


# ---------------------------------------------------------------- Bezier fitting

def bernstein(t: ArrayLike, nderiv: int = 0) -> Array:
    """Cubic Bernstein polynomials and derivatives at t (any shape, a scalar as one value):
    (nderiv + 1,) + t.shape + (4,)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    s = 1.0 - t
    out = np.empty((nderiv + 1,) + t.shape + (4,))
    out[0, ..., 0], out[0, ..., 1] = s * s * s, 3 * t * s * s
    out[0, ..., 2], out[0, ..., 3] = 3 * t * t * s, t * t * t
    if nderiv >= 1:
        out[1, ..., 0], out[1, ..., 1] = -3 * s * s, 3 * s * (s - 2 * t)
        out[1, ..., 2], out[1, ..., 3] = 3 * t * (2 * s - t), 3 * t * t
    if nderiv >= 2:
        out[2, ..., 0], out[2, ..., 1] = 6 * s, 6 * (t - 2 * s)
        out[2, ..., 2], out[2, ..., 3] = 6 * (s - 2 * t), 6 * t
    return out


def hermite_nets(corner: Sequence[Points], du: Values, dv: Values) -> ControlPoints:
    """Bezier control points of bicubic Hermite patches (Farouki 1986): corner = (O, O_u, O_v,
    O_uv) on a grid of nodes (mu + 1, mv + 1, 3) each, du (mu,), dv (mv,) the cell sizes.

    P_10 = O + O_u du / 3, P_01 = O + O_v dv / 3, P_11 = O + (O_u du + O_v dv) / 3
    + O_uv du dv / 9, and the mirror images at the other corners. Returns the C0 net
    (3 mu + 1, 3 mv + 1, 3) holding every patch; neighbours share their corner data, so they
    join C1 (their edge curves and cross derivatives are built from the same Hermite data).
    """
    o, ou, ov, ouv = corner
    mu, mv = len(du), len(dv)
    net = np.zeros((3 * mu + 1, 3 * mv + 1, 3))
    a = (np.asarray(du, dtype=float) / 3.0)[:, None, None]
    b = (np.asarray(dv, dtype=float) / 3.0)[None, :, None]

    def every_third(start, count):
        return slice(start, start + 3 * count, 3)
    # each patch corner: (net offset, node slice, sign into the patch) per direction
    for cu, iu, su in ((0, slice(0, mu), 1), (3, slice(1, mu + 1), -1)):
        for cv, iv, sv in ((0, slice(0, mv), 1), (3, slice(1, mv + 1), -1)):
            step_u, step_v = su * a * ou[iu, iv], sv * b * ov[iu, iv]
            rows, cols = every_third(cu, mu), every_third(cv, mv)
            rows_in, cols_in = every_third(cu + su, mu), every_third(cv + sv, mv)
            net[rows, cols] = o[iu, iv]
            net[rows_in, cols] = o[iu, iv] + step_u
            net[rows, cols_in] = o[iu, iv] + step_v
            net[rows_in, cols_in] = o[iu, iv] + step_u + step_v + su * sv * a * b * ouv[iu, iv]
    return net


def end_tangent_cubics(t: Parameters, points: Points, p0: Points, p3: Points, d0: Points,
                       d3: Points, edge: Indices | None = None) -> ControlPoints:
    """Hoschek's boundary cubics: control points (k, 4, 3) of cubics through p0 and p3 (k, 3)
    with P1 = p0 + alpha d0, P2 = p3 - beta d3 (the end tangent directions kept), alpha and beta
    by least squares (2 x 2 normal equations, all cubics at once) on `points` (k, m, 3) at the
    local parameters t (m,) in [0, 1], or, given `edge` (M,), on points (M, 3) at t (M,) each
    belonging to cubic edge[i] (any number of samples per cubic)."""
    count = len(p0)
    if edge is None:
        edge = np.repeat(np.arange(count), len(t))
        t, points = np.tile(t, count), points.reshape(-1, 3)
    b = bernstein(t)[0]
    resid = points - (b[:, :1] + b[:, 1:2]) * p0[edge] - (b[:, 2:3] + b[:, 3:]) * p3[edge]
    w0, w1 = b[:, 1:2] * d0[edge], -b[:, 2:3] * d3[edge]

    def total(values):
        return np.bincount(edge, weights=values, minlength=count)
    m00, m01, m11 = total(dot(w0, w0)), total(dot(w0, w1)), total(dot(w1, w1))
    r0, r1 = total(dot(w0, resid)), total(dot(w1, resid))
    # a tiny pull towards the Hermite lengths (alpha = beta = 1) keeps collapsed tangents solvable
    ridge = 1e-12 * (m00 + m11) + 1e-300
    m00, m11, r0, r1 = m00 + ridge, m11 + ridge, r0 + ridge, r1 + ridge
    det = m00 * m11 - m01 * m01
    ok = det > 1e-24 * (m00 * m11 + 1e-300)
    det = np.where(ok, det, 1.0)
    alpha = np.where(ok, (r0 * m11 - r1 * m01) / det, 1.0)  # collapsed edge: Hermite lengths
    beta = np.where(ok, (r1 * m00 - r0 * m01) / det, 1.0)
    return np.stack([p0, p0 + alpha[:, None] * d0, p3 - beta[:, None] * d3, p3], axis=1)


def inner_points(nets: ControlPoints, su: Parameters, sv: Parameters,
                 points: Points) -> ControlPoints:
    """Least-squares inner control points P_11, P_12, P_21, P_22 of bicubic Bezier patches whose
    boundary rows are fixed: nets (k, 4, 4, 3), samples at local (su[i], sv[i]) in [0, 1]^2
    (the same for every patch), points (k, m, 3). Returns the nets with the inner points set.

    Minimises sum |sum_ab B_a(su) B_b(sv) P_ab - X|^2 over the free points (NURBS Book Sec. 9.4):
    one design matrix, all patches as right-hand sides."""
    design = np.einsum("ma,mb->mab", bernstein(su)[0], bernstein(sv)[0]).reshape(len(su), 16)
    free = np.zeros((4, 4), dtype=bool)
    free[1:3, 1:3] = True
    free = free.ravel()
    fixed_part = np.einsum("mf,kfc->kmc", design[:, ~free],
                           nets.reshape(len(nets), 16, 3)[:, ~free])
    rhs = np.moveaxis(points - fixed_part, 0, 1).reshape(len(su), -1)  # (m, k * 3)
    solution, *_ = np.linalg.lstsq(design[:, free], rhs, rcond=None)
    out = nets.reshape(len(nets), 16, 3).copy()
    out[:, free] = np.moveaxis(solution.reshape(4, len(nets), 3), 1, 0)
    return out.reshape(nets.shape)


def patch_view(net: ControlPoints, mu: int, mv: int) -> ControlPoints:
    """The (mu, mv, 4, 4, 3) patches of a C0 net, as a copy."""
    idx_u = 3 * np.arange(mu)[:, None] + np.arange(4)
    idx_v = 3 * np.arange(mv)[:, None] + np.arange(4)
    return net[idx_u[:, None, :, None], idx_v[None, :, None, :]]


def patch_nets(net: ControlPoints, mu: int, mv: int) -> ControlPoints:
    """The (mu * mv, 4, 4, 3) patches of a C0 net, row by row, as a copy."""
    return patch_view(net, mu, mv).reshape(mu * mv, 4, 4, 3)


def subdivide(breaks: Parameters, n: int) -> Parameters:
    """Each interval of `breaks` cut into n equal parts."""
    steps = np.linspace(0.0, 1.0, n + 1)[:-1]
    inner = (breaks[:-1, None] + np.diff(breaks)[:, None] * steps).ravel()
    return np.r_[inner, breaks[-1]]


def bisect(breaks: Parameters, which: Mask) -> Parameters:
    """The breaks with the intervals picked by the mask `which` cut in half (Sec. 3.2 Step 2's
    subdivision of failing patches)."""
    return np.sort(np.r_[breaks, 0.5 * (breaks[:-1] + breaks[1:])[which]])


def net_surface(net: ControlPoints, breaks_u: Parameters, breaks_v: Parameters,
                name: str = "patches", meta: dict | None = None,
                multiplicity: int = 3) -> BSplineSurface:
    """A patch net as one bicubic B-spline: interior breaks of multiplicity 3 (the C0 net as it
    is: the shared rows of neighbouring patches are one row of the net) or 2 (a C1 net: the
    joint rows are implied by their neighbours and dropped)."""
    def knots(breaks):
        return np.r_[[breaks[0]] * 4, np.repeat(np.asarray(breaks[1:-1], dtype=float),
                                                multiplicity), [breaks[-1]] * 4]

    def kept_rows(cells):
        rows = np.arange(3 * cells + 1)
        return np.delete(rows, 3 * np.arange(1, cells)) if multiplicity == 2 else rows
    points = net[np.ix_(kept_rows(len(breaks_u) - 1), kept_rows(len(breaks_v) - 1))]
    return BSplineSurface((3, 3), (knots(breaks_u), knots(breaks_v)), points, name=name, meta=meta)


# ---------------------------------------------------------------- distances

MEASURE_GRID = 101  # per direction: the dense grid of offset_distances (plus every knot)
MEASURE = "sampled"  # meta["error_measure"] of the figures below
SETTLE = 1e-9       # nearest points of the measure settle at this fraction of the domain


def distance_to_offset(source: BSplineSurface, distance: float, points: Points,
                       start: Parameters) -> tuple[Values, Parameters]:
    """Distance from each point (m, 3) to the exact offset O = S + d N of `source`: its nearest
    point on O (nearest.distances with the distance, from the parameters `start` (m, 2); it
    never moves farther than the start), and the parameters (m, 2) of that point."""
    return nearest.distances(source, points, start, distance, settle=SETTLE)


def distance_to_surface(surface: BSplineSurface | TriangularBezier, points: Points,
                        start: Parameters) -> tuple[Values, Parameters]:
    """Distance from each point (m, 3) to `surface` (a B-spline or triangular patch, clamped
    to its domain, trims not looked at): nearest points by nearest.distances from the
    parameters `start` (m, 2), and their parameters."""
    return nearest.distances(surface, points, start, settle=SETTLE)


@dataclass
class OffsetDistance:
    """The sampled distances between a result A and the exact offset O = S + d N, both ways:
    to_offset[i] from the result's sample i to O, result_uv[i] the source parameters that
    sample stands for (its own (u, v) for a result on the source's domain); from_offset[j]
    from O(offset_uv[j]) to A. The parameters say where a method must refine (missed)."""
    to_offset: np.ndarray
    result_uv: np.ndarray
    from_offset: np.ndarray
    offset_uv: np.ndarray
    result_part: np.ndarray = None   # piece_distances: the piece of each sample
    offset_part: np.ndarray = None   # piece_distances: the piece nearest to each O sample

    def part(self, k: int) -> OffsetDistance:
        """The samples of piece k (result -> offset: its own; offset -> result: those whose
        nearest piece it is), as an OffsetDistance."""
        mine, near = self.result_part == k, self.offset_part == k
        return OffsetDistance(self.to_offset[mine], self.result_uv[mine],
                              self.from_offset[near], self.offset_uv[near])

    @property
    def max_to_offset(self) -> float:
        return float(self.to_offset.max(initial=0.0))

    @property
    def max_from_offset(self) -> float:
        return float(self.from_offset.max(initial=0.0))

    @property
    def max_error(self) -> float:
        """The sampled Hausdorff distance: the larger direction."""
        return max(self.max_to_offset, self.max_from_offset)

    def missed(self, tolerance: float) -> tuple[Parameters, Values]:
        """(source parameters (k, 2), distances (k,)) of the samples farther than the
        tolerance, both directions."""
        uv = np.concatenate([self.result_uv, self.offset_uv])
        dist = np.concatenate([self.to_offset, self.from_offset])
        bad = dist > tolerance
        return uv[bad], dist[bad]

    def meta(self) -> dict[str, float | str]:
        """The figures every method reports (docs/methods/fitting.md)."""
        return {"max_error": self.max_error, "max_error_to_offset": self.max_to_offset,
                "max_error_from_offset": self.max_from_offset, "error_measure": MEASURE}


def measure_grid(result: object, source: BSplineSurface,
                 grid: int = MEASURE_GRID) -> list[Parameters]:
    """grid x grid parameters over the source's domain with every knot of the result (if it
    has knots) and of the source inside it (the exact offset is least smooth across the knot
    lines, a fit's error largest along its patch edges): (u, v), each sorted."""
    axes = []
    for axis, (lo, hi) in enumerate(source.domain):
        knots = np.r_[source.knots[axis], getattr(result, "knots", ([], []))[axis]]
        inside = knots[(knots >= lo) & (knots <= hi)]
        axes.append(np.unique(np.r_[np.linspace(lo, hi, grid), inside]))
    return axes


def refined_where_it_matters(bound: Values, nearest: Callable[[Indices], Values],
                             tolerance: float | None = None, floor: float | None = None,
                             rows: int = 1) -> Values:
    """Nearest-point distances of samples whose upper bounds `bound` (m,) are known (the
    same-parameter distances), refined by nearest(indices) -> distances only where that can
    matter: first the samples above 0.9 of the largest bound (above `floor`, a maximum already
    known, when given) and above the tolerance, then any sample whose bound still exceeds the
    largest distance found. A sample left unrefined has a bound at most that maximum, so the
    maximum is the one of refining every sample, and every sample above the tolerance is
    refined (its figure decides a refinement). rows: the samples are that many consecutive
    rows of equal length, each with its own maximum (a quadratic spline's triangles,
    quadratic_spline.offset_deviations). Returns the distances (m,): refined or bounds,
    never above the bounds."""
    dist = np.array(bound, dtype=float)
    if dist.size == 0:
        return dist
    table = dist.reshape(rows, -1)                   # a view: refining writes into dist
    done = np.zeros(table.shape, dtype=bool)
    todo = table >= 0.9 * table.max(axis=1, keepdims=True) if floor is None else table > floor
    if tolerance is not None:
        todo |= table > tolerance
    while np.any(todo):
        idx = np.flatnonzero(todo)
        dist[idx] = np.minimum(nearest(idx), dist[idx])
        done.flat[idx] = True
        top = np.max(table, axis=1, where=done, initial=-np.inf, keepdims=True)
        if floor is not None:
            top = np.maximum(top, floor)
        todo = ~done & (table > top)
    return dist


ZOOM_PEAKS = 16  # local maxima of the grid measure looked at closer
ZOOM = 9         # per direction: the finer grid across a peak's neighbouring grid cells


def grid_peaks(values: Values, shape: tuple[int, int], count: int = ZOOM_PEAKS) -> Indices:
    """Flat indices of the grid's local maxima (no smaller than any of their 8 neighbours) of
    at least half the largest value, the largest `count` of them."""
    grid = values.reshape(shape)
    padded = np.pad(grid, 1, constant_values=-np.inf)
    rows, cols = shape
    neighbours = np.max([padded[1 + a:1 + a + rows, 1 + b:1 + b + cols]
                         for a in (-1, 0, 1) for b in (-1, 0, 1) if a or b], axis=0)
    peaks = np.flatnonzero((grid >= neighbours).ravel() & (values >= 0.5 * values.max()))
    return peaks[np.argsort(values[peaks])[::-1][:count]]


def zoom_parameters(u: Parameters, v: Parameters, peaks: Indices) -> Parameters:
    """(k ZOOM^2, 2) parameters: a ZOOM x ZOOM grid across the grid cells around each peak
    (flat index into the grid u x v)."""
    i, j = np.unravel_index(peaks, (len(u), len(v)))
    local = np.linspace(0.0, 1.0, ZOOM)

    def across(axis, k):
        lo, hi = axis[np.maximum(k - 1, 0)], axis[np.minimum(k + 1, len(axis) - 1)]
        return lo[:, None] + (hi - lo)[:, None] * local        # (k, ZOOM)
    zu, zv = across(u, i), across(v, j)
    shape = (len(peaks), ZOOM, ZOOM)
    return np.column_stack([np.broadcast_to(zu[:, :, None], shape).ravel(),
                            np.broadcast_to(zv[:, None, :], shape).ravel()])


def _both_ways(result, source, distance, uv, approx, exact, tolerance, floors=(None, None)):
    """(to_offset, from_offset) at the samples A(uv), O(uv) (offset_distances)."""
    bound = norm(approx - exact)
    to_offset = refined_where_it_matters(
        bound, lambda i: distance_to_offset(source, distance, approx[i], uv[i])[0], tolerance,
        floors[0])
    from_offset = refined_where_it_matters(
        bound, lambda i: distance_to_surface(result, exact[i], uv[i])[0], tolerance, floors[1])
    return to_offset, from_offset


def offset_distances(result: BSplineSurface, source: BSplineSurface, distance: float,
                     grid: int = MEASURE_GRID, tolerance: float | None = None) -> OffsetDistance:
    """Both directions of the distance between a result living on its source's parameter
    domain (pair, the baselines: A(u, v) ~ O(u, v)) and the exact offset O = S + d N, on the
    dense measure_grid and, around its ZOOM_PEAKS largest local maxima, on ZOOM x ZOOM grids
    across the neighbouring cells (a peak between grid lines is found, not cut off): A(u, v)
    to its nearest point on O, and O(u, v) to its nearest point on A, both started at the
    same (u, v), whose distance |A(u, v) - O(u, v)| bounds both (refined_where_it_matters:
    the samples that can neither raise the maximum nor pass the tolerance keep that bound)."""
    u, v = measure_grid(result, source, grid)
    uu, vv = (a.ravel() for a in np.meshgrid(u, v, indexing="ij"))
    uv = np.column_stack([uu, vv])
    approx = result.derivatives(u, v, 0, grid=True)[0, 0].reshape(-1, 3)
    exact = offset_points(source, distance, u, v, grid=True).reshape(-1, 3)
    to_offset, from_offset = _both_ways(result, source, distance, uv, approx, exact, tolerance)
    peaks = grid_peaks(np.maximum(to_offset, from_offset), (len(u), len(v)))
    zoom = zoom_parameters(u, v, peaks)
    more = _both_ways(result, source, distance, zoom,
                      result.derivatives(zoom[:, 0], zoom[:, 1], 0)[0, 0],
                      offset_points(source, distance, zoom[:, 0], zoom[:, 1]), tolerance,
                      (to_offset.max(), from_offset.max()))
    uv = np.concatenate([uv, zoom])
    return OffsetDistance(np.concatenate([to_offset, more[0]]), uv,
                          np.concatenate([from_offset, more[1]]), uv)


def offset_error(result: BSplineSurface, source: BSplineSurface, distance: float,
                 grid: int = MEASURE_GRID) -> float:
    """The sampled Hausdorff distance between a result on its source's domain and the exact
    offset of the source (offset_distances(...).max_error)."""
    return offset_distances(result, source, distance, grid).max_error


# ---------------------------------------------------------------- trimmed pieces

PIECE_LATTICE = 12   # steps per edge of the barycentric lattice each piece is sampled on


def barycentric_lattice(resolution: int = PIECE_LATTICE) -> Parameters:
    """(M, 2): the (s, t) of a barycentric grid with `resolution` steps per edge
    (triangular.lattice_points)."""
    return np.column_stack(lattice_points(int(resolution)))


def _into_trim(piece, inside_st, st):
    """st moved back along the segment from inside_st (inside the piece's trim) until it is
    inside too (bisection, 16 steps: to 1.5e-5 of the way), where it is not already."""
    out = st.copy()
    outside = ~piece.inside(st[:, 0], st[:, 1])
    if np.any(outside):
        a, b = inside_st[outside], st[outside]
        lo, hi = np.zeros(len(a)), np.ones(len(a))
        for _ in range(16):
            mid = 0.5 * (lo + hi)
            point = a + mid[:, None] * (b - a)
            ok = piece.inside(point[:, 0], point[:, 1])
            lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        out[outside] = a + lo[:, None] * (b - a)
    return out


def trimmed_lattice(piece: TriangularBezier, lattice: Parameters) -> Parameters:
    """The lattice points inside the piece's trim, and for each one outside, the point where
    the way to it from the nearest inside one (in (s, t)) leaves the trim (_into_trim): the
    piece's boundary is sampled too (a piece's error is often largest there)."""
    inside = piece.inside(lattice[:, 0], lattice[:, 1])
    kept, outside = lattice[inside], lattice[~inside]
    if len(kept) == 0 or len(outside) == 0:
        return kept
    gap = np.sum((outside[:, None, :] - kept[None, :, :]) ** 2, axis=2)
    return np.concatenate([kept, _into_trim(piece, kept[np.argmin(gap, axis=1)], outside)])


def piece_distances(source: BSplineSurface, distance: float, pieces: Sequence[TriangularBezier],
                    base_parameters: Callable[[int, Values, Values], tuple[Values, Values]],
                    base: nearest.Surface, patch_of: Indices, grid: int = MEASURE_GRID,
                    tolerance: float | None = None,
                    resolution: int = PIECE_LATTICE) -> OffsetDistance:
    """Both directions of the distance between trimmed triangular pieces and the exact offset
    O = S + d N of `source`, for pieces that together are the exact offset of `base`, a
    surface on the source's domain (the exact method: Bastl's pieces of the offsets of a
    quadratic spline's triangles, Algorithms 1-3; base: that spline as one surface,
    quadratic_spline.SplineSurface, base.locate(u, v)[0] the triangle holding (u, v), and
    piece k a part of the offset of triangle patch_of[k]):
    - result -> offset: each piece on a barycentric lattice of `resolution` steps, inside its
      trim and on its trim's boundary (trimmed_lattice), to the nearest points on O
      (footpoints with the distance) from the source parameters base_parameters(k, s, t) ->
      (u, v) its point at (s, t) stands for;
    - offset -> result: O on the measure_grid of the source's domain, zoomed around its peaks,
      to the nearest points of the base's exact offset (footpoints with the distance on the
      base, clamped to the domain): the union of the pieces, which are exact (parts the
      construction leaves out are flagged in the pieces' meta; this direction does not see
      them).
    The OffsetDistance's parts: piece k's samples result -> offset, and offset -> result the
    samples whose nearest point lies in its triangle (shared by the pieces of one triangle)."""
    lattice = barycentric_lattice(resolution)
    groups = {}     # pieces with the same trim polynomials and degree (moved copies) share
    for k, piece in enumerate(pieces):  # their samples and the Bernstein values there
        groups.setdefault((tuple(id(poly) for poly in piece.trim), piece.degree), []).append(k)
    part, uv, samples = ([None] * len(pieces) for _ in range(3))
    for (_, degree), members in groups.items():   # loop over the groups: samples in the trims
        st = trimmed_lattice(pieces[members[0]], lattice)
        # the pieces at st: their homogeneous points by one Bernstein matrix (TriangularBezier.
        # evaluate's product, all the group's pieces at once)
        values = bernstein_values(degree, st[:, 0], st[:, 1]) @ np.array(
            [pieces[k].homogeneous() for k in members])
        for k, value in zip(members, values):
            part[k] = np.full(len(st), k)
            uv[k] = np.column_stack(base_parameters(k, st[:, 0], st[:, 1]))
            samples[k] = value[:, :-1] / value[:, -1:]
    part, uv, samples = (np.concatenate(x) for x in (part, uv, samples))
    bound = norm(samples - offset_points(source, distance, uv[:, 0], uv[:, 1]))
    to_offset = refined_where_it_matters(
        bound, lambda i: distance_to_offset(source, distance, samples[i], uv[i])[0], tolerance)

    def from_offset(at, floor=None):
        """O at the parameters `at` to the base's offset: distances and the feet."""
        exact = offset_points(source, distance, at[:, 0], at[:, 1])
        feet = at.copy()

        def refine(i):
            dist, feet[i] = distance_to_offset(base, distance, exact[i], at[i])
            return dist
        bound = norm(exact - offset_points(base, distance, at[:, 0], at[:, 1]))
        return refined_where_it_matters(bound, refine, tolerance, floor), feet
    u, v = measure_grid(None, source, grid)
    grid_uv = np.column_stack([a.ravel() for a in np.meshgrid(u, v, indexing="ij")])
    on_grid, feet = from_offset(grid_uv)
    zoom = zoom_parameters(u, v, grid_peaks(on_grid, (len(u), len(v))))
    on_zoom, zoom_feet = from_offset(zoom, on_grid.max())
    owner = base.locate(*np.concatenate([feet, zoom_feet]).T)[0]
    distances, offset_uv = np.concatenate([on_grid, on_zoom]), np.concatenate([grid_uv, zoom])
    # an O sample belongs to every piece of the triangle its nearest point lies in
    patch_of = np.asarray(patch_of)
    counts = np.bincount(patch_of, minlength=owner.max(initial=0) + 1)
    grouped = np.argsort(patch_of, kind="stable")          # the pieces, triangle by triangle
    first = np.r_[0, np.cumsum(counts)[:-1]]
    repeat = counts[owner]
    within = np.arange(repeat.sum()) - np.repeat(np.cumsum(repeat) - repeat, repeat)
    offset_part = grouped[np.repeat(first[owner], repeat) + within]
    return OffsetDistance(to_offset, uv, np.repeat(distances, repeat),
                          np.repeat(offset_uv, repeat, axis=0), part, offset_part)
