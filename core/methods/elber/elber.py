"""Elber-Cohen offsets with a certified global error bound: an approximation A of O = S + d N on
a refinement of S's knots with S's weights (control polygon offset or Greville interpolation),
the certificate of its radial and tangential deviation from exact Bernstein pieces, Alg. 2.1's
refinement on that certificate, and the fold regions of surfaces (`offset_entities`).
Paper: Elber & Cohen, Sec. 2-3, Eqs. 5-7, Alg. 2.1. Notes: docs/methods/elber.md.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from .. import fitting
from ...geometry import surface_distance
from ...splines import basis, bezier, knot_ops
from ...splines.bspline import BSplineCurve, BSplineSurface, default_tolerance
from ...splines.entities import Entity
from ...splines.differential import DEGENERATE_SINE, cross, norm
from ...errors import InputError
from ...splines.knot_ops import Net
from ...splines.types import Array, Derivatives, Indices, Knots, Mask, Parameters, Points, Values

FITS = ("polygon", "interpolate")
MAX_ITERATIONS = 14  # Alg. 2.1 iteration cap
MAX_PIECES = 40000  # no refinement beyond this many spans (curves) / patches (surfaces)
INTERPOLATION_LIMIT = 4000  # control points a direction of the interpolating fit (a dense
                            # n x n solve: 128 MB); a longer net is offset by the polygon fit
STALL_RATIO = 0.9  # Alg. 2.1 stops when STALL_REFINEMENTS iterations in a row keep more of
STALL_REFINEMENTS = 3  # the bound (two were too few: a curve with d kappa = 0.95 near a knot
                       # kept 98 % and 100 % of it over two one-point refinements, then 55 %)
SAMPLES_PER_SPAN = 6  # dense sampling for the reported (uncertified) figures ...
SAMPLES_PER_DIRECTION = 600  # ... fewer per span on finely refined surfaces
PLANAR_TOLERANCE = 1e-9  # relative distance of the control points from their plane


# ---------------------------------------------------------------- the offset problem

class DistanceField(Protocol):
    """A variable distance d(t) or d(u, v) (offset's distance_field: an exchange.ScalarSpline,
    of the formats layer, which the methods do not import): a scalar B-spline of one or two
    parameters with `values`, `degree`, `knots`, `name`."""
    parametric_dim: int
    values: Array


class Problem:
    """One entity to offset: the clamped base as a homogeneous net in 3D, the distance (a
    number or a ScalarSpline) and, for curves, the binormal B_o of the curve's plane."""

    def __init__(self, entity: BSplineCurve | BSplineSurface, distance: float,
                 field: DistanceField | None, binormal: Points | None = None) -> None:
        self.entity = entity
        self.base = knot_ops.clamp(entity)
        self.surface = isinstance(entity, BSplineSurface)
        self.dims = 2 if self.surface else 1
        self.binormal = binormal
        net = knot_ops.as_net(self.base)
        hom = self.base.homogeneous()
        if not self.surface and hom.shape[1] == 3:  # a planar 2D curve: z = 0
            hom = np.concatenate([hom[:, :2], np.zeros((len(hom), 1)), hom[:, 2:]], axis=1)
        # weights scaled to a largest of 1 (the same rational spline): the certificate's
        # products of weights (w^2, d^2 w^2) neither overflow nor underflow for weights
        # of 1e300 or 1e-300
        self.net = Net(net.degrees, net.knots, hom / np.abs(hom[..., -1:]).max())
        self.distance = distance
        self.field = None if field is None else knot_ops.clamp(field.spline)

    # -- evaluation of S, N and d
    def distance_at(self, nodes: Sequence[Parameters]) -> Values:
        if self.field is None:
            return np.full(tuple(len(t) for t in nodes), self.distance)
        if self.surface:
            return self.field.evaluate(nodes[0], nodes[1], grid=True)[..., 0]
        return self.field.evaluate(nodes[0])[:, 0]

    def frame(self, nodes: Sequence[Parameters]) -> tuple[Points, Points, int, Derivatives]:
        """Points S, unit normals N (limit normals on collapsed edges) and the number of
        nodes where the limit normal was needed, on the grid of `nodes` (one array per
        parameter). Undefined normals are refused with the parameters named."""
        if self.surface:
            normals, degenerate, ders = self.base.normals(nodes[0], nodes[1], grid=True)
            collapsed = _collapsed(ders)
            if np.any(degenerate):
                i, j = np.argwhere(degenerate)[0]
                raise InputError(f"{self.entity.name}: the surface normal is undefined at "
                                 f"(u, v) = ({nodes[0][i]:.6g}, {nodes[1][j]:.6g}) "
                                 f"({int(degenerate.sum())} such points): cannot offset it")
            return ders[0, 0], normals, int(collapsed.sum()), ders
        ders = _curve_derivatives(self.base, nodes[0])
        speed = np.linalg.norm(ders[1], axis=1)
        scale = max(float(speed.max()), 1e-300)
        bad = speed <= DEGENERATE_SINE * scale
        if np.any(bad):
            raise InputError(f"{self.entity.name}: the curve is not regular (zero tangent) at "
                             f"t = {nodes[0][np.argmax(bad)]:.6g}: its offset normal is "
                             "undefined there")
        tangents = ders[1] / speed[:, None]
        return ders[0], np.cross(self.binormal, tangents), 0, ders

    def refined(self, knots: Sequence[Knots]) -> Net:
        """S's homogeneous net refined to the knot vectors `knots`."""
        net = self.net
        for direction, target in enumerate(knots):
            net = knot_ops.refine_net(net, knot_ops.knots_to_insert(net.knots[direction],
                                                                    target), direction)
        return net


def _curve_derivatives(curve, t):
    ders = curve.derivatives(t, 1)
    if ders.shape[2] == 2:
        ders = np.concatenate([ders, np.zeros(ders.shape[:2] + (1,))], axis=2)
    return ders


def _collapsed(ders):
    """Points where S_u x S_v vanishes (collapsed edges, poles): the limit normal is used."""
    su, sv = ders[1, 0], ders[0, 1]
    scale = np.sqrt(max(float(np.max(np.sum(su * su, -1))), float(np.max(np.sum(sv * sv, -1))),
                        1e-300))
    return norm(cross(su, sv)) <= DEGENERATE_SINE * scale * scale


# ---------------------------------------------------------------- the approximation A

def greville_nodes(degrees: Sequence[int], knots: Sequence[Knots]) -> tuple[Parameters, ...]:
    return tuple(basis.greville(k, p) for k, p in zip(knots, degrees))


def approximate(problem: Problem, knots: Sequence[Knots], fit: str) -> tuple[Net, Net]:
    """The homogeneous net of A on `knots` (S's weights): polygon transformation or
    interpolation at the Greville nodes (Sec. 2). Returns (A net, S net on the same knots)."""
    refined = problem.refined(knots)
    degrees = refined.degrees
    nodes = greville_nodes(degrees, knots)
    points, normals, _, _ = problem.frame(nodes)
    along = problem.distance_at(nodes)[..., None] * normals
    weights = refined.coeffs[..., 3:]
    if fit == "polygon":
        # the direct control polygon transformation: P_i + d(g_i) N(g_i), weights kept
        homogeneous = (refined.coeffs[..., :3] / weights + along) * weights
    else:
        # interpolation: sum_i N_i(g_j) w_i Q_i = W(g_j) O(g_j), one solve per direction
        weight_at_nodes = _evaluate_net(Net(degrees, knots, weights), nodes)
        homogeneous = (points + along) * weight_at_nodes
        for direction, (k, p, g) in enumerate(zip(knots, degrees, nodes)):
            matrix = basis.basis_matrix(k, p, g)[0]
            moved = np.moveaxis(homogeneous, direction, 0)
            solved = np.linalg.solve(matrix, moved.reshape(len(g), -1)).reshape(moved.shape)
            homogeneous = np.moveaxis(solved, 0, direction)
    return Net(degrees, tuple(knots), np.concatenate([homogeneous, weights], axis=-1)), refined


def _evaluate_net(net, nodes):
    """A net's values on the grid of `nodes`: (len(n_1)[, len(n_2)], c), its coefficients
    evaluated as a polynomial spline (knot_ops.polynomial_spline)."""
    spline = knot_ops.polynomial_spline(net)
    if len(nodes) == 1:
        return spline.evaluate(nodes[0])
    return spline.evaluate(nodes[0], nodes[1], grid=True)


# ---------------------------------------------------------------- the certificate

class Certificate:
    """The local bounds of Eqs. 5-7 on every Bezier piece: pieces' breaks per direction,
    eps_bound (|eps| <= on the piece), bound (the radial distance bound), and eps as Bezier
    pieces (of eps w^2) with w^2's pieces, exact."""

    def __init__(self, breaks: Sequence[Parameters], eps_pieces: Array, w2_pieces: Array,
                 radial: Array, eps_bound: Array, d_low: Array, d_high: Array,
                 d_sign: Array) -> None:
        self.breaks, self.eps_pieces, self.w2_pieces = breaks, eps_pieces, w2_pieces
        self.radial, self.eps_bound = radial, eps_bound
        self.d_low, self.d_high = d_low, d_high  # per piece: min |d|, max |d|
        self.d_sign = d_sign  # per piece: the sign of d (0: mixed)

    @property
    def bound(self) -> float:
        return float(self.radial.max())


def _bernstein_first(pieces, dims):
    return np.moveaxis(pieces, tuple(range(dims, 2 * dims)), tuple(range(dims)))


def _elevate_to(pieces, degrees, dims):
    """Bernstein-first pieces elevated to `degrees` per Bernstein axis (Eq. 5.36)."""
    for axis in range(dims):
        times = degrees[axis] - (pieces.shape[axis] - 1)
        if times:
            pieces = np.moveaxis(bezier.elevate(np.moveaxis(pieces, axis, 0), times), 0, axis)
    return pieces


def certify(problem: Problem, approx: Net, refined: Net) -> Certificate:
    """eps w^2 = ||A_h - S_h||^2 - d^2 w^2 as exact Bezier pieces (Eqs. 5, 6; Sec. 3 for a
    field d) and the local bounds of |eps| and of the radial error (Eq. 7 solved exactly)."""
    dims = problem.dims
    extra = None
    if problem.field is not None:
        extra = [np.unique(k) for k in knot_ops.as_net(problem.field).knots]
    delta = Net(approx.degrees, approx.knots, approx.coeffs[..., :3] - refined.coeffs[..., :3])
    weight = Net(approx.degrees, approx.knots, approx.coeffs[..., 3:])
    delta_pieces, breaks = knot_ops.bezier_net(delta, extra)
    weight_pieces, _ = knot_ops.bezier_net(weight, extra)
    delta_b = _bernstein_first(delta_pieces, dims)
    weight_b = _bernstein_first(weight_pieces, dims)
    psi = bezier.product(delta_b, delta_b, naxes=dims).sum(axis=-1)  # Eq. 5 times w^2
    w2 = bezier.product(weight_b, weight_b, naxes=dims)[..., 0]
    if problem.field is None:
        dw2 = problem.distance ** 2 * w2
        d_low = np.full(psi.shape[dims:], abs(problem.distance))
        d_high = d_low
        d_sign = np.full(psi.shape[dims:], np.sign(problem.distance))
    else:
        field_net = knot_ops.as_net(problem.field)  # the 1-D spline's coefficients (..., 1)
        field_pieces, _ = knot_ops.bezier_net(field_net, [np.unique(k) for k in approx.knots])
        field_b = _bernstein_first(field_pieces, dims)
        dw = bezier.product(field_b, weight_b, naxes=dims)
        dw2 = bezier.product(dw, dw, naxes=dims)[..., 0]
        axes = tuple(range(dims))
        low, high = field_b[..., 0].min(axis=axes), field_b[..., 0].max(axis=axes)
        d_low = np.where(low > 0, low, np.where(high < 0, -high, 0.0))  # min |d| per piece
        d_high = np.maximum(np.abs(low), np.abs(high))  # convex hull: max |d| per piece
        d_sign = np.where(low > 0, 1.0, np.where(high < 0, -1.0, 0.0))
    degrees = tuple(max(a, b) - 1 for a, b in zip(psi.shape[:dims], dw2.shape[:dims]))
    eps = _elevate_to(psi, degrees, dims) - _elevate_to(dw2, degrees, dims)  # Eq. 6 times w^2
    axes = tuple(range(dims))
    w2_low = w2.min(axis=axes)
    eps_bound = np.where(w2_low > 0, np.abs(eps).max(axis=axes) / np.where(w2_low > 0, w2_low,
                                                                            1.0), np.inf)
    return Certificate(breaks, eps, w2, radial_bound(eps_bound, d_low), eps_bound, d_low,
                       d_high, d_sign)


def radial_bound(eps_bound: Array, d_low: Array) -> Array:
    """| r - |d| | for r^2 - d^2 in [-b, b] (Eq. 7 solved for r): at most
    b / (|d| + sqrt(max(0, d^2 - b))) and at most sqrt(b); decreasing in |d|, so the smallest
    |d| of the span gives a bound over the span."""
    b = np.asarray(eps_bound, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = b / (d_low + np.sqrt(np.maximum(0.0, d_low * d_low - b)))
    return np.where(np.isfinite(b), np.minimum(np.nan_to_num(ratio, nan=np.inf), np.sqrt(b)),
                    np.inf)


# ---------------------------------------------------------------- the distance certificate

def _derivative_pieces(pieces, axis, breaks, dims):
    """Bernstein coefficients of the derivative along Bernstein axis `axis` of every piece:
    p (b_{i+1} - b_i) / width (the Bezier derivative, NURBS Book Eq. 5.33 per piece)."""
    width = np.diff(breaks[axis])
    shape = [1] * pieces.ndim
    shape[dims + axis] = len(width)
    return (pieces.shape[axis] - 1) * np.diff(pieces, axis=axis) / width.reshape(shape)


def _cross(a, b, dims):
    """a x b of vector-valued Bernstein pieces, exactly (products of components)."""
    i, j = [1, 2, 0], [2, 0, 1]
    return (bezier.product(a[..., i], b[..., j], naxes=dims)
            - bezier.product(a[..., j], b[..., i], naxes=dims))


def _largest_norm(vectors, axes):
    return np.sqrt(np.sum(vectors * vectors, axis=-1)).max(axis=axes)


def _halve(pieces, dims):
    """Every Bernstein piece split at its middle in each direction (de Casteljau, A1.5); the
    halves of piece i become pieces 2i, 2i + 1."""
    for axis in range(dims):
        left, right = bezier.split(np.moveaxis(pieces, axis, 0), 0.5)
        halves = np.stack([np.moveaxis(left, 0, axis), np.moveaxis(right, 0, axis)],
                          axis=dims + axis + 1)
        shape = list(pieces.shape)
        shape[dims + axis] *= 2
        pieces = halves.reshape(shape)
    return pieces


def _lower_bound(pieces, dims, bound, max_pieces=200000):
    """bound(pieces) -> a lower bound per piece; where it is not positive, the pieces are
    halved (up to the size limit) and the sub-pieces' smallest bound taken if better."""
    result = bound(pieces)
    level = 0
    while (result <= 0).any() and result.size * 4 ** ((level + 1) * dims) <= max_pieces:
        level += 1
        pieces = _halve(pieces, dims)
        sub = bound(pieces)
        shape = [n for count in result.shape for n in (count, 2 ** level)]
        sub = sub.reshape(shape).min(axis=tuple(range(1, 2 * dims, 2)))
        result = np.maximum(result, sub)
    return result


def _norm_lower_bound(axes):
    """|m(t)| >= |c| - max_k |m_k - c| on a piece (convex hull about the mean coefficient c)."""
    def bound(m):
        centre = m.mean(axis=axes)
        return np.linalg.norm(centre, axis=-1) - _largest_norm(m - centre, axes)
    return bound


def _dot(a, b, dims):
    return bezier.product(a, b, naxes=dims).sum(axis=-1)


def normal_numerator(problem: Problem, base_pieces: Array, breaks: Sequence[Parameters]) -> Array:
    """m: a positive multiple of the unit normal, as exact Bernstein pieces. Curves: B_o x H,
    surfaces: H_u x H_v, with H = S' (polynomial) or N' w - N w' (S = N / w, quotient rule)."""
    dims = problem.dims
    numerator, weight = base_pieces[..., :3], base_pieces[..., 3:]
    tangents = []
    for axis in range(dims):
        tangent = _derivative_pieces(numerator, axis, breaks, dims)
        if problem.base.rational:
            tangent = (bezier.product(tangent, weight, naxes=dims)
                       - bezier.product(numerator, _derivative_pieces(weight, axis, breaks,
                                                                      dims), naxes=dims))
        tangents.append(tangent)
    if dims == 1:
        return np.cross(problem.binormal, tangents[0])  # B_o is constant: linear
    return _cross(tangents[0], tangents[1], dims)


EDGE_ZERO = 1e-9  # an edge row of m this small against its piece's coefficients is zero
                  # (a collapsed edge: exact zeros, up to rounding)


def without_collapsed_edges(m: Array, dims: int) -> Array:
    """m with the factor t (or 1 - t) of the piece's local parameter divided out along every
    Bernstein axis where a whole edge row of coefficients vanishes: on a collapsed edge S_v = 0
    (H_v = w^2 S_v for rational S), so m = S_u x S_v has that factor. The quotient g is a
    positive multiple of m inside the piece and points along the limit normal on the edge, so
    it serves tau = |D x g| / (w |g|) and the side test D . g where |m| has no positive lower
    bound. Bernstein division (t B_{i-1}^{n-1} = (i / n) B_i^n): f = t g with f_0 = 0 gives
    g_{i-1} = n f_i / i; f = (1 - t) g with f_n = 0 gives g_i = n f_i / (n - i); g is elevated
    back to degree n (Eq. 5.36) so that every piece keeps its shape."""
    axes = tuple(range(dims))
    for axis in range(dims):
        n = m.shape[axis] - 1
        if n < 1:
            continue
        for end in (0, n):
            f = np.moveaxis(m, axis, 0)
            scale = _largest_norm(f, axes)
            row = np.sqrt(np.sum(f[end] * f[end], axis=-1))
            row = row.max(axis=tuple(range(dims - 1))) if dims > 1 else row
            vanishing = row <= EDGE_ZERO * scale
            if not vanishing.any():
                continue
            shape = (n,) + (1,) * (f.ndim - 1)
            if end == 0:
                g = n * f[1:] / np.arange(1, n + 1).reshape(shape)
            else:
                g = n * f[:-1] / (n - np.arange(n)).reshape(shape)
            mask = vanishing.reshape((1,) * dims + vanishing.shape + (1,))
            m = np.moveaxis(np.where(mask, bezier.elevate(g, 1), f), 0, axis)
    return m


CROSS_HALVINGS = 1  # |D x m| bounded on each piece's halves (de Casteljau): a tighter hull


def _subdivided_largest_norm(pieces, dims, halvings):
    """The largest coefficient norm of every piece, taken over its 2^(halvings dims) sub-pieces
    (each still bounds the polynomial there, and the hull of a half is closer to it: subdivided
    control nets converge quadratically to the polynomial, NURBS Book Sec. 5.2)."""
    for _ in range(halvings):
        pieces = _halve(pieces, dims)
    largest = _largest_norm(pieces, tuple(range(dims)))
    factor = 2 ** halvings
    shape = [n for count in largest.shape for n in (count // factor, factor)]
    return largest.reshape(shape).max(axis=tuple(range(1, 2 * dims, 2)))


def distance_bounds(problem: Problem, approx: Net, refined: Net, certificate: Certificate) -> Array:
    """Per piece, a certified bound on ||A - (S + d N)||, or inf where it cannot be given.

    With D = A_h - S_h (delta = D / w) and m the normal numerator: the tangential deviation is
    tau = |D x m| / (w |m|), bounded by the coefficients of D x m (convex hull) over lower
    bounds of w and |m| from theirs (when positive; not at collapsed edges, where m
    vanishes, unless the collapsed edge's factor divides out: without_collapsed_edges); the
    coefficients of D . m having the sign of d put A on the offset's side. Then
    a = delta . N = sign(d) sqrt(r^2 - tau^2), r = ||delta|| >= |d| - R, so
    |a - d| <= R + tau^2 / (|d| - R) and ||A - O|| = sqrt((a - d)^2 + tau^2); on either side
    ||A - O|| <= 2 |d| + R, the smaller of the two is kept."""
    dims = problem.dims
    axes = tuple(range(dims))
    extra = None
    if problem.field is not None:
        extra = [np.unique(k) for k in knot_ops.as_net(problem.field).knots]
    base_pieces, breaks = knot_ops.bezier_net(refined, extra)
    approx_pieces, _ = knot_ops.bezier_net(approx, extra)
    base_pieces = _bernstein_first(base_pieces, dims)
    delta = _bernstein_first(approx_pieces, dims)[..., :3] - base_pieces[..., :3]
    weight = base_pieces[..., 3:]
    m = without_collapsed_edges(normal_numerator(problem, base_pieces, breaks), dims)
    # |D x m| <= the largest coefficient norm (convex hull); |m| >= |c| - max_k |m_k - c| for
    # the mean coefficient c; w >= its smallest coefficient
    cross_max = _subdivided_largest_norm(_cross(delta, m, dims), dims, CROSS_HALVINGS)
    m_low = _lower_bound(m, dims, _norm_lower_bound(axes))
    w_low = weight[..., 0].min(axis=axes)
    low = w_low * m_low
    tau = np.where(low > 0, cross_max / np.where(low > 0, low, 1.0), np.inf)
    side = _dot(delta, m, dims) * certificate.d_sign
    on_side = _lower_bound(side, dims, lambda f: f.min(axis=axes)) > 0
    radial, d_low = certificate.radial, certificate.d_low
    with np.errstate(divide="ignore", invalid="ignore"):
        along = radial + tau * tau / (d_low - radial)
        bound = np.hypot(along, tau)
    sided = np.where(on_side & (d_low > radial) & np.isfinite(bound), bound, np.inf)
    # either side: ||A - O|| <= ||delta|| + |d| <= 2 |d| + R (the triangle inequality), what
    # certifies a span whose A may cross S (a distance under the tolerance, early iterations)
    return np.minimum(sided, 2 * certificate.d_high + radial)


# ---------------------------------------------------------------- Alg. 2.1

def refined_knots(problem: Problem, approx: Net, knots: Sequence[Knots],
                  breaks: Sequence[Parameters], errors: Array,
                  tolerance: float) -> tuple[Knots, ...]:
    """Alg. 2.1, simultaneous refinement: every piece whose error (span_errors) exceeds the
    tolerance is cut into 2 or 3 (the error falls like h^2, so thirds when it is over 4 times the
    tolerance: about an order of magnitude per iteration, the paper's Fig. 1); a surface piece
    is cut in u (v) unless its error varies less than half as much along u (v) as along v (u)
    (error_variation): each direction is refined where its error lives."""
    over = errors / tolerance
    bad = over > 1
    parts = np.where(over > 4, 3, 2)
    if problem.dims == 1:
        return (_cut(knots[0], breaks[0], np.where(bad, parts, 1)),)
    along = error_variation(problem, approx, breaks, bad)
    cut_u = bad & (along[0] >= 0.5 * along[1])
    cut_v = bad & (along[1] >= 0.5 * along[0])
    return (_cut(knots[0], breaks[0], np.where(cut_u, parts, 1).max(axis=1)),
            _cut(knots[1], breaks[1], np.where(cut_v, parts, 1).max(axis=0)))


def _cut(knots, breaks, parts):
    """knots with each span [breaks[i], breaks[i+1]] cut into parts[i] equal pieces."""
    spans = np.repeat(np.arange(len(parts)), parts - 1)
    if not len(spans):
        return np.asarray(knots)
    step = np.concatenate([np.arange(1, n) / n for n in parts if n > 1])
    new = breaks[spans] + step * (breaks[spans + 1] - breaks[spans])
    return np.sort(np.r_[knots, new])


DIRECTION_POINTS = 5  # per direction and span, ends included: where the error varies


def span_error_vectors(problem: Problem, approx: Net, breaks: Sequence[Parameters], mask: Mask,
                       count: int) -> tuple[Array, list[Indices]]:
    """E = A - (S + d N) on a count^dims grid (ends included) of every span in the rows and
    columns of spans holding a span marked in `mask`, sampled together, whole-array. Returns
    (E shaped (rows, count[, columns, count], 3), the chosen row [and column] indices)."""
    chosen = [np.flatnonzero(mask.any(axis=tuple(a for a in range(mask.ndim) if a != axis)))
              for axis in range(mask.ndim)]
    local = np.linspace(0.0, 1.0, count)
    nodes = [(b[c, None] + local * (b[c + 1] - b[c])[:, None]).ravel()
             for b, c in zip(breaks, chosen)]
    points, normals, _, _ = problem.frame(nodes)
    values = _evaluate_net(approx, nodes)
    error = values[..., :3] / values[..., 3:] - points - (
        problem.distance_at(nodes)[..., None] * normals)
    return error.reshape([n for c in chosen for n in (len(c), count)] + [3]), chosen


def error_variation(problem: Problem, approx: Net, breaks: Sequence[Parameters],
                    mask: Mask) -> tuple[Array, Array]:
    """How much the error vector E = A - (S + d N) varies along u and along v across every span
    marked in `mask` (0 elsewhere): the largest change of E between neighbouring samples of a
    DIRECTION_POINTS^2 grid per span. An interpolation error made along u oscillates along u
    (E vanishes at the nodes), so each direction is refined where its error lives."""
    grid, chosen = span_error_vectors(problem, approx, breaks, mask, DIRECTION_POINTS)
    along_u = np.linalg.norm(np.diff(grid, axis=1), axis=-1).max(axis=(1, 3))
    along_v = np.linalg.norm(np.diff(grid, axis=3), axis=-1).max(axis=(1, 3))
    out = np.zeros((2,) + mask.shape)
    out[(slice(None),) + np.ix_(*chosen)] = np.stack([along_u, along_v])
    return out[0], out[1]


MEASURES = ("distance", "radial")  # what Alg. 2.1 drives below the tolerance (radial: the
                                   # paper's measure alone, kept for make bench's comparison)
SAMPLED_SPAN_POINTS = 9  # per direction and span, ends included, where no certificate exists
SAMPLED_SPAN_BUDGET = 2000  # ... fewer per span (at least 3) when many spans are sampled


def sampled_span_distances(problem: Problem, approx: Net, breaks: Sequence[Parameters],
                           mask: Mask) -> Array:
    """max ||A - (S + d N)|| over a dense grid of every span marked in `mask` (others 0)
    (span_error_vectors), fewer samples a span when many are marked."""
    rows = max(int(mask.any(axis=tuple(a for a in range(mask.ndim) if a != axis)).sum())
               for axis in range(mask.ndim))
    count = int(np.clip(SAMPLED_SPAN_BUDGET // rows, 3, SAMPLED_SPAN_POINTS))
    grid, chosen = span_error_vectors(problem, approx, breaks, mask, count)
    per_span = np.linalg.norm(grid, axis=-1).max(axis=tuple(range(1, 2 * mask.ndim, 2)))
    out = np.zeros(mask.shape)
    out[np.ix_(*chosen)] = per_span
    return np.where(mask, out, 0.0)


def span_errors(problem: Problem, approx: Net, refined: Net, certificate: Certificate,
                measure: str = "distance") -> tuple[Array, Mask]:
    """The error of every span that Alg. 2.1 refines on, and where it is certified: the
    distance bound of ||A - (S + d N)|| (distance_bounds) where it exists, else the distance
    sampled densely on the span (sampled_span_distances); measure='radial': the paper's radial
    bound alone (certificate.radial)."""
    if measure == "radial":
        return certificate.radial, np.isfinite(certificate.radial)
    bounds = distance_bounds(problem, approx, refined, certificate)
    certified = np.isfinite(bounds)
    if certified.all():
        return bounds, certified
    sampled = sampled_span_distances(problem, approx, certificate.breaks, ~certified)
    return np.where(certified, bounds, sampled), certified


class Step:
    """One iteration of Alg. 2.1: knots, A's net, its certificate and the error of every span
    (span_errors: certified where `certified`, sampled elsewhere)."""

    def __init__(self, iteration: int, knots: tuple[Knots, ...], approx: Net,
                 certificate: Certificate, errors: Array, certified: Mask) -> None:
        self.iteration, self.knots, self.approx, self.certificate = (iteration, knots, approx,
                                                                     certificate)
        self.errors, self.certified = errors, certified
        self.stop = None  # why Alg. 2.1 stopped short of the tolerance

    @property
    def bound(self) -> float:
        """The largest span error: what Alg. 2.1 drives below the tolerance."""
        return float(self.errors.max())

    @property
    def control_points(self) -> int:
        return int(np.prod(self.approx.coeffs.shape[:-1]))


def _stalled(steps):
    """Refinement that no longer pays: the last STALL_REFINEMENTS iterations each kept more
    than STALL_RATIO of the bound (a fold or a kink in the exact offset, which no refinement
    smooths)."""
    bounds = [step.bound for step in steps[-STALL_REFINEMENTS - 1:]]
    return (len(bounds) == STALL_REFINEMENTS + 1
            and all(b > STALL_RATIO * a for a, b in zip(bounds, bounds[1:])))


def refine(problem: Problem, tolerance: float, fit: str, max_iterations: int = MAX_ITERATIONS,
           measure: str = "distance", max_points: int | None = None) -> list[Step]:
    """Alg. 2.1: offset, certify, refine the spans whose error (span_errors, `measure`) is over
    the tolerance, repeat; never past max_points control points (another fit already met the
    tolerance with that many). Returns the list of Steps (the last one is the result)."""
    knots = tuple(problem.net.knots)
    steps = []
    for iteration in range(max_iterations + 1):
        approx, refined = approximate(problem, knots, fit)
        certificate = certify(problem, approx, refined)
        steps.append(Step(iteration, knots, approx, certificate,
                          *span_errors(problem, approx, refined, certificate, measure)))
        if steps[-1].bound <= tolerance:
            break
        if iteration == max_iterations:
            steps[-1].stop = f"the iteration cap ({max_iterations})"
            break
        if _stalled(steps):
            steps[-1].stop = (f"no progress: {STALL_REFINEMENTS} refinements cut the bound by "
                              f"less than {1 - STALL_RATIO:.0%} each (the offset folds or is "
                              "not smooth there)")
            break
        new = refined_knots(problem, approx, knots, certificate.breaks, steps[-1].errors,
                            tolerance)
        if np.prod([len(np.unique(k)) - 1 for k in new]) > MAX_PIECES:
            steps[-1].stop = f"the size cap ({MAX_PIECES} spans)"
            break
        counts = [len(k) - p - 1 for k, p in zip(new, problem.net.degrees)]
        if fit == "interpolate" and max(counts) > INTERPOLATION_LIMIT:
            steps[-1].stop = (f"the interpolating fit's size cap ({INTERPOLATION_LIMIT} control "
                              "points a direction)")
            break
        if max_points is not None and np.prod(counts) > max_points:
            steps[-1].stop = f"more control points than another fit needs ({max_points})"
            break
        knots = new
    return steps


# ---------------------------------------------------------------- results

def _spline(problem, net, name, meta):
    hom = net.coeffs
    weights = hom[..., 3] if problem.base.rational else None
    points = hom[..., :3] / hom[..., 3:]
    if problem.surface:
        return BSplineSurface(net.degrees, net.knots, points, weights, name=name, meta=meta)
    dim = problem.entity.points.shape[1]
    return BSplineCurve(net.degrees[0], net.knots[0], points[:, :dim], weights, name=name,
                        meta=meta)


def samples_per_span(knots: Sequence[Knots], surface: bool) -> list[int]:
    """Samples per span in each direction: SAMPLES_PER_SPAN, fewer (at least 2) on surfaces
    with many spans."""
    spans = [len(np.unique(k)) - 1 for k in knots]
    if not surface:
        return [SAMPLES_PER_SPAN for _ in spans]
    return [int(np.clip(SAMPLES_PER_DIRECTION // n, 2, SAMPLES_PER_SPAN)) for n in spans]


def sample_parameters(knots: Sequence[Knots], counts: Sequence[int]) -> tuple[Parameters, ...]:
    """counts[i] points per span of direction i, the ends included."""
    return tuple(fitting.subdivide(np.unique(k), count) for k, count in zip(knots, counts))


def sampled_errors(problem: Problem, result: BSplineCurve | BSplineSurface,
                   nodes: Sequence[Parameters]) -> dict[str, Array | int]:
    """Dense-sampled figures of A: radial error | ||A - S|| - |d| |, distance ||A - O|| from
    the exact offset point and tangential deviation |delta - (delta . N) N|."""
    points, normals, collapsed, ders = problem.frame(nodes)
    d = problem.distance_at(nodes)
    if problem.surface:
        approx = result.evaluate(nodes[0], nodes[1], grid=True)
    else:
        approx = _curve_derivatives(result, nodes[0])[0]
    delta = approx - points
    radial = np.abs(np.linalg.norm(delta, axis=-1) - np.abs(d))
    distance = np.linalg.norm(delta - d[..., None] * normals, axis=-1)
    along = np.sum(delta * normals, axis=-1)
    tangential = np.linalg.norm(delta - along[..., None] * normals, axis=-1)
    return {"radial": radial, "distance": distance, "tangential": tangential,
            "collapsed": collapsed, "ders": ders, "normals": normals, "d": d}


def fold_regions(problem: Problem, result: BSplineSurface, nodes: Sequence[Parameters],
                 samples: dict[str, Array | int], breaks: Sequence[Parameters],
                 counts: Sequence[int]) -> tuple[list[dict], list[dict]]:
    """Parameter boxes where the offset folds (Sec. 4, surfaces): N . N_A < 0 (the offset
    normal flips), sampled on the dense grid and gathered per span of the result (a span is
    marked when one of its samples is); d kappa >= 1 for a principal curvature, by the
    adaptive search of fitting.folded_spans on the base's spans (a sliver between grid points
    is found too)."""
    approx_normals, approx_degenerate, _ = result.normals(nodes[0], nodes[1], grid=True)
    flipped = (np.sum(samples["normals"] * approx_normals, axis=-1) < 0) & ~approx_degenerate
    field = problem.field
    distance = problem.distance if field is None else (
        lambda u, v: field.evaluate(u, v)[..., 0])  # d(u, v) of the field
    fold_breaks = fitting.default_fold_breaks(problem.base)
    _, folded = fitting.folded_spans(problem.base, distance, fold_breaks)
    return (_boxes(_per_span(flipped, breaks, counts), breaks, "normal flips"),
            _boxes(folded, fold_breaks, "d * kappa >= 1"))


def _per_span(mask, breaks, counts):
    """A sample-grid mask (counts per span, ends included) reduced to the spans."""
    (nu, nv), (cu, cv) = (len(breaks[0]) - 1, len(breaks[1]) - 1), counts
    inner = mask[:-1, :-1].reshape(nu, cu, nv, cv).any(axis=(1, 3))
    inner[-1, :] |= mask[-1, :-1].reshape(nv, cv).any(axis=1)
    inner[:, -1] |= mask[:-1, -1].reshape(nu, cu).any(axis=1)
    return inner


def _run_minimum(labels, mask):
    """Every run of marked cells along axis 1 takes the smallest label of the run."""
    rows, cols = mask.shape
    edges = np.flatnonzero(np.diff(np.pad(mask, ((0, 0), (1, 1))).ravel().astype(np.int8)))
    starts, stops = edges[::2], edges[1::2]  # run [start, stop) in the padded flat layout
    lengths = stops - starts
    run = np.repeat(np.arange(len(starts)), lengths)
    padded_flat = np.repeat(starts + 1, lengths) + np.arange(lengths.sum()) - np.repeat(
        np.cumsum(lengths) - lengths, lengths)
    flat = padded_flat - 1 - 2 * (padded_flat // (cols + 2))  # back to the unpadded layout
    out = labels.ravel().copy()
    minima = np.full(len(starts), out.max())
    np.minimum.at(minima, run, out[flat])
    out[flat] = minima[run]
    return out.reshape(rows, cols)


def _boxes(mask, breaks, reason):
    """Connected regions of marked spans as parameter boxes: labels spread along rows and
    columns by run minima until they settle (a few whole-array passes)."""
    if not mask.any():
        return []
    labels = np.arange(mask.size).reshape(mask.shape)
    while True:
        new = _run_minimum(_run_minimum(labels, mask).T, mask.T).T
        if np.array_equal(new[mask], labels[mask]):
            break
        labels = new
    boxes = []
    for label in np.unique(labels[mask]):
        i, j = np.nonzero((labels == label) & mask)
        boxes.append({"u": [float(breaks[0][i.min()]), float(breaks[0][i.max() + 1])],
                      "v": [float(breaks[1][j.min()]), float(breaks[1][j.max() + 1])],
                      "reason": reason, "spans": int(len(i))})
    return boxes


LOOP_SAMPLES_PER_DIRECTION = 48  # samples of the loop search over a result's domain (at
                                 # least 2 a span)


def loop_regions(problems: Sequence[Problem], results: Sequence[BSplineSurface],
                 tolerances: Sequence[float]) -> list[list[dict]]:
    """Per surface result, the parameter boxes where its exact offset S + d N is not the true
    offset (issue 13; the surface analogue of Sec. 4's local and global loops of curves):
    closer than |d| - tolerance to the base, every surface of the call (a local loop where it
    folds, a global one where another part, or another face, comes nearer). Sampled on a
    grid over the base's spans (LOOP_SAMPLES_PER_DIRECTION a direction, at least 2 a span,
    ends included), the distance from core.geometry.surface_distance (the bases sampled on
    their own knot spans alike, a bounding-volume hierarchy, the nearest triangle's surface
    refined by Newton: others=False, so a loop shallower than the mesh's chord error `sag`
    can be missed here; the inspection's loops, core.inspection.loops, ask every surface
    within it, on a mesh fine to the tolerance); a grid cell is
    marked when one of its corners is, the regions are the boxes of the connected marked
    cells (as fold_regions' of spans), each with its count of `cells`."""
    bases = [p.base for p in problems]  # clamped: their knots are their domains'
    lines = [sample_parameters(_loop_breaks(b.knots), _loop_counts(b.knots)) for b in bases]
    query = surface_distance.SurfaceDistance(bases, surface_distance.grid_mesh(bases, lines))
    out = []
    for problem, result, tolerance in zip(problems, results, tolerances):
        # S + d N is the base's: sampled on the base's spans (the result's refined ones only
        # multiply the samples; its domain is the base's)
        breaks = _loop_breaks(problem.base.knots)
        counts = _loop_counts(problem.base.knots)
        nodes = sample_parameters(breaks, counts)
        points, normals, _, _ = problem.frame(nodes)
        d = problem.distance_at(nodes)
        offset = points + d[..., None] * normals
        threshold = np.abs(d) - tolerance
        # no mesh point within the threshold + the mesh's chord error: surely not nearer
        reach = np.maximum(threshold + query.sag, 0.0).ravel()
        near = query.distances(offset.reshape(-1, 3), bound=reach, below=threshold.ravel(),
                               others=False).distance.reshape(d.shape)
        looped = near < threshold
        cells = looped[:-1, :-1] | looped[1:, :-1] | looped[:-1, 1:] | looped[1:, 1:]
        boxes = _boxes(cells, nodes, "closer than |d| to the base: not the true offset")
        out.append([{**{k: v for k, v in box.items() if k != "spans"}, "cells": box["spans"]}
                    for box in boxes])
    return out


def _loop_breaks(knots):
    return [np.unique(k) for k in knots]


def _loop_counts(knots):
    spans = [len(np.unique(k)) - 1 for k in knots]
    return [int(max(2, LOOP_SAMPLES_PER_DIRECTION // n)) for n in spans]


def _best_run(runs, tolerance):
    """The fit whose last step meets the tolerance with fewer control points (else the one
    with the smaller bound)."""
    def rank(fit):
        last = runs[fit][-1]
        missed = last.bound > tolerance
        return (missed, last.bound if missed else last.control_points)
    return min(runs, key=rank)


def _sampled_figures(meta, samples):
    meta["max_error"] = float(samples["distance"].max())
    meta["tangential_deviation"] = float(samples["tangential"].max())
    meta["sampled_radial_error"] = float(samples["radial"].max())


def _error_figures(meta, last, tolerance):
    """certified_bound (over the certified spans), the sampled spans and their figure, and the
    flag when the tolerance is missed (never silently)."""
    certified, errors = last.certified, last.errors
    if certified.any():
        meta["certified_bound"] = float(errors[certified].max())
    if not certified.all():
        meta["sampled_spans"] = int((~certified).sum())
        meta["sampled_bound"] = float(errors[~certified].max())
        meta["sampled_regions"] = _sampled_regions(~certified, last.certificate.breaks)
    if last.bound > tolerance:
        what = "certified bound" if certified[errors > tolerance].all() else "error"
        meta["flags"].append(f"tolerance not reached: {what} {last.bound:.3g} > "
                             f"{tolerance:.3g} after {last.iteration} iterations, stopped by "
                             f"{last.stop}")


def _sampled_regions(mask, breaks):
    """Parameter boxes (surfaces) or intervals (curves) of the spans that are only sampled."""
    if mask.ndim == 2:
        return _boxes(mask, breaks, "no certificate (|S_u x S_v| has no lower bound): sampled")
    index = np.flatnonzero(mask)
    return [[float(breaks[0][i]), float(breaks[0][i + 1])] for i in index]


def _surface_figures(meta, problem, result, last, nodes, counts, samples):
    """Collapsed edges (limit normals) and fold regions of a surface offset."""
    _, _, collapsed, _ = problem.frame(greville_nodes(last.approx.degrees, last.knots))
    if collapsed or samples["collapsed"]:
        meta["degenerate_points"] = ("collapsed edge: the limit normal was used at "
                                     f"{collapsed} node(s) and {samples['collapsed']} "
                                     "sample(s)")
    flips, folds = fold_regions(problem, result, nodes, samples,
                                [np.unique(k) for k in last.knots], counts)
    meta["fold_regions"] = flips + folds
    if flips:
        meta["flags"].append(f"offset normal flips (local loops) in {len(flips)} region(s)")
    if folds:
        meta["flags"].append(f"d * kappa >= 1 (the offset folds) in {len(folds)} region(s)")


def _offset_one(problem, tolerance, fits, distance_meta):
    """Alg. 2.1 with each fit, the best kept; its spline with the figures in meta."""
    start = time.perf_counter()
    runs = {}
    for fit in sorted(fits, key=lambda f: f != "interpolate"):  # the one that needs fewer first
        met = [r[-1].control_points for r in runs.values() if r[-1].bound <= tolerance]
        runs[fit] = refine(problem, tolerance, fit, max_points=min(met, default=None))
    fit = _best_run(runs, tolerance)
    steps = runs[fit]
    last = steps[-1]
    meta = {"method": "elber", **distance_meta, "tolerance": float(tolerance),
            "certified_radial_bound": last.certificate.bound, "iterations": last.iteration,
            "control_points": last.control_points, "fit": fit,
            "source": [problem.entity.name], "flags": [],
            "history": [[s.iteration, s.control_points, s.bound] for s in steps],
            "certifies": "||A(u, v) - (S + d N)(u, v)|| <= certified_bound on every span but "
                         "the sampled_regions (an upper bound of the distance from the exact "
                         "offset both ways); | ||A - S|| - |d| | <= certified_radial_bound "
                         "everywhere (Eqs. 5-7); max_error, tangential_deviation and "
                         "sampled_bound are sampled"}
    result = _spline(problem, last.approx, f"{problem.entity.name}.offset", meta)
    meta = result.meta  # the constructor keeps a copy
    _error_figures(meta, last, tolerance)
    counts = samples_per_span(last.knots, problem.surface)
    nodes = sample_parameters(last.knots, counts)
    samples = sampled_errors(problem, result, nodes)
    _sampled_figures(meta, samples)
    if problem.surface:
        _surface_figures(meta, problem, result, last, nodes, counts, samples)
    meta["seconds"] = time.perf_counter() - start
    return result


# ---------------------------------------------------------------- curves

def curve_binormal(curve: BSplineCurve) -> Points:
    """B_o of a planar curve (Eq. 2): +z for 2D curves and curves in a plane z = const, else
    the plane's unit normal with a positive z, else y, else x component (core.curve_loops'
    convention). Non-planar: InputError."""
    points = curve.points
    if points.shape[1] == 2:
        return np.array([0.0, 0.0, 1.0])
    if points.shape[1] != 3:
        raise InputError(f"{curve.name}: an offset curve needs 2D or 3D points, got "
                         f"{points.shape[1]}D")
    centred = points - points.mean(axis=0)
    scale = max(float(np.abs(centred).max()), 1e-300)
    if np.abs(centred[:, 2]).max() <= PLANAR_TOLERANCE * scale:
        return np.array([0.0, 0.0, 1.0])
    _, sigma, vt = np.linalg.svd(centred, full_matrices=False)
    if sigma[2] > PLANAR_TOLERANCE * scale * np.sqrt(len(points)):
        raise InputError(f"{curve.name}: the curve is not planar (its control points lie up to "
                         f"{sigma[2] / np.sqrt(len(points)):.3g} off their best plane): "
                         "Elber-Cohen offsets planar curves only (Eq. 2)")
    if sigma[1] <= PLANAR_TOLERANCE * scale:
        raise InputError(f"{curve.name}: a straight line off the xy plane has no unique offset "
                         "plane")
    normal = vt[2]
    axis = next(a for a in (2, 1, 0) if abs(normal[a]) > 1e-12)
    return normal * np.sign(normal[axis])


def _trim(base, approx, distance):
    """Sec. 4 loop trimming by core.curve_loops (imported when first needed)."""
    try:
        from . import curve_loops
    except ModuleNotFoundError as err:
        if err.name and err.name.endswith("curve_loops"):
            approx.meta["flags"].append("loops not trimmed (curve_loops not available)")
            return [approx]
        raise
    pieces = curve_loops.trim(base, approx, distance)
    if not pieces:
        approx.meta["flags"].append("loop trimming removed the whole curve: the untrimmed "
                                    "approximation is returned")
        return [approx]
    for index, piece in enumerate(pieces):
        piece.meta = {**approx.meta, **piece.meta, "piece": index, "pieces": len(pieces)}
        if len(pieces) > 1:
            piece.name = f"{approx.name}.{index}"
    return pieces


# ---------------------------------------------------------------- entry point

def _fits_for(entity, fits):
    """The fits that can offset `entity`: not the interpolating one on a net longer than
    INTERPOLATION_LIMIT in a direction (its dense solve), refused when it was asked for."""
    if max(entity.points.shape[:-1]) <= INTERPOLATION_LIMIT:
        return fits
    if fits == ("interpolate",):
        raise InputError(f"{entity.name}: {max(entity.points.shape[:-1])} control points in a "
                         f"direction, over the interpolating fit's {INTERPOLATION_LIMIT}: use "
                         "fit polygon")
    return tuple(f for f in fits if f != "interpolate")


def _check_field(entity, field):
    if field is None:
        return
    if not hasattr(field, "parametric_dim"):
        raise InputError("distance_field must be a bspline_scalar (exchange.ScalarSpline)")
    dims = 2 if isinstance(entity, BSplineSurface) else 1
    if field.parametric_dim != dims:
        raise InputError(f"{entity.name}: the distance field {field.name} has "
                         f"{field.parametric_dim} parameter(s), the entity {dims}")
    own = entity.domain if dims == 2 else (entity.domain,)
    theirs = field.domain if dims == 2 else (field.domain,)
    if not np.allclose(np.asarray(own, float), np.asarray(theirs, float), rtol=0, atol=1e-12):
        raise InputError(f"{entity.name}: the distance field {field.name} is defined on "
                         f"{theirs}, the entity on {own}: they must share the domain")


def _distance_meta(distance, field):
    if field is None:
        return {"distance": float(distance)}
    values = np.asarray(field.values, dtype=float)
    return {"distance_field": field.name,
            "distance_range": [float(values.min()), float(values.max())]}


def offset_entities(entities: Sequence[Entity], distance: float, tolerance: float | None = None,
                    fit: str | None = None, trim: bool | None = None,
                    distance_field: DistanceField | None = None,
                    progress: Callable[[float, str], None] | None = None,
                    **unknown: Any) -> list[BSplineCurve | BSplineSurface]:
    """Offset every BSplineSurface / planar BSplineCurve by `distance` (or d(u, v) of
    `distance_field`) with a certified bound (docs/methods/elber.md)."""
    if unknown:
        raise InputError(f"elber: unknown option(s) {', '.join(sorted(unknown))} (it takes "
                         "fit, trim and distance_field)")
    if fit is not None and fit not in FITS:
        raise InputError(f"elber: fit must be one of {', '.join(FITS)}, got {fit!r}")
    if tolerance is not None and not (np.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"elber: tolerance must be a positive length, got {tolerance!r}")
    if not np.isfinite(distance):
        raise InputError(f"elber: distance must be finite, got {distance!r}")
    fits = FITS if fit is None else (fit,)
    results, surfaces = [], []
    for index, entity in enumerate(entities):
        if not isinstance(entity, (BSplineSurface, BSplineCurve)):
            raise InputError(f"{getattr(entity, 'name', entity)}: elber offsets B-spline "
                             f"surfaces and planar curves, not {type(entity).__name__}")
        _check_field(entity, distance_field)
        if distance_field is None and distance == 0:
            raise InputError(f"{entity.name}: distance must not be 0")
        if progress is not None:
            progress(index / len(entities), f"elber: {entity.name}")
        binormal = None if isinstance(entity, BSplineSurface) else curve_binormal(entity)
        problem = Problem(entity, float(distance), distance_field, binormal)
        own_tolerance = tolerance
        if own_tolerance is None:
            own_tolerance = default_tolerance(entity)
        result = _offset_one(problem, own_tolerance, _fits_for(entity, fits),
                             _distance_meta(distance, distance_field))
        if tolerance is None:
            result.meta["tolerance_default"] = "1e-3 of the bounding-box diagonal"
        if problem.surface:
            surfaces.append((problem, result, own_tolerance))
        if problem.surface or trim is False:
            results.append(result)
        else:
            results.extend(_trim(entity, result, distance_field or float(distance)))
    trimmed = [e.name for e in entities if getattr(e, "trims", None)]
    if surfaces and trimmed:
        # a trimmed face's base is its trimmed region only, which this sampled search of the
        # untrimmed surfaces does not know (its trimmed-away parts would make false loops):
        # not looked for, said (the inspection's loops, on the trimmed meshes, do find them)
        for _, result, _ in surfaces:
            result.meta["loop_regions_not_looked_for"] = (
                f"trimmed surfaces in the call ({len(trimmed)}, e.g. {trimmed[0]}): the "
                "inspection's loops (diagnose, Paint) find them on the trimmed meshes")
    elif surfaces:
        if progress is not None:
            progress(1.0, "elber: loop regions")
        for (_, result, _), regions in zip(surfaces, loop_regions(*zip(*surfaces))):
            result.meta["loop_regions"] = regions
            if regions:
                result.meta["flags"].append(f"not the true offset (closer than |d| to the "
                                            f"base) in {len(regions)} region(s)")
    if progress is not None:
        progress(1.0, "elber: done")
    return results
