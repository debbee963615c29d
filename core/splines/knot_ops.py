"""Knot insertion, refinement, clamping, Bezier extraction and degree elevation of B-splines.

Every operation works on a coefficient *net*: degrees and knot vectors per direction and an
array of coefficients (n_1[, n_2], c). Rational splines are handled in homogeneous form
(w P, w). The kernels below work along axis 0 of a coefficient array and carry every other
axis along, so a surface is processed a whole row of control points at a time; loops run over
the knots to insert and over the degree, never over control points or parameters.

The object-level functions take and return BSplineCurve and bspline.TensorSpline (BSplineSurface
among them: the type is kept), with `direction` 0 (u) or 1 (v) for surfaces.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple, Protocol

import numpy as np

from . import bezier
from .bspline import BSplineCurve, TensorSpline
from ..errors import InputError
from .types import Array, ArrayLike, Knots


class Net(NamedTuple):
    """A spline as coefficients: degrees and knots (tuples, one per direction), coeffs
    (n_1[, n_2], c)."""
    degrees: tuple
    knots: tuple
    coeffs: np.ndarray


class Spline(Protocol):
    """What the operations on objects take and give back: a BSplineCurve, a BSplineSurface or
    algebra's TensorSpline (algebra imports this module, so the three are not named here)."""
    name: str
    degree: int | tuple[int, int]


class BezierPieces(NamedTuple):
    """Bezier pieces of a spline: points (nb_1[, nb_2], p + 1[, q + 1], dim), weights (same
    without dim) or None, intervals: per direction an (nb, 2) array of parameter intervals."""
    points: np.ndarray
    weights: object
    intervals: tuple


# ---------------------------------------------------------------- knot vector helpers

def multiplicity(knots: ArrayLike, value: float) -> int:
    """How often `value` occurs in the knot vector."""
    return int(np.searchsorted(knots, value, "right") - np.searchsorted(knots, value, "left"))


def merge_knot_vectors(*knot_vectors: ArrayLike) -> Knots:
    """The smallest knot vector holding each given one: each value at its largest multiplicity."""
    values = np.unique(np.concatenate([np.asarray(k, dtype=float) for k in knot_vectors]))
    counts = np.zeros(len(values), dtype=int)
    for knots in knot_vectors:
        knots = np.asarray(knots, dtype=float)
        here = np.searchsorted(knots, values, "right") - np.searchsorted(knots, values, "left")
        counts = np.maximum(counts, here)
    return np.repeat(values, counts)


def knots_to_insert(knots: ArrayLike, target: ArrayLike) -> Knots:
    """The multiset difference target - knots (sorted); target must contain knots."""
    knots, target = np.asarray(knots, dtype=float), np.asarray(target, dtype=float)
    values = np.unique(target)
    have = np.searchsorted(knots, values, "right") - np.searchsorted(knots, values, "left")
    want = np.searchsorted(target, values, "right") - np.searchsorted(target, values, "left")
    if np.any(want < have) or len(np.setdiff1d(knots, target)):
        raise InputError("knot vector: the target knot vector is not a refinement of the knots")
    return np.repeat(values, want - have)


def _domain(knots, degree):
    n = len(knots) - degree - 1
    return knots[degree], knots[n]


# ---------------------------------------------------------------- kernels along axis 0

def _insert_axis(knots, p, coeffs, u, times):
    """Insert u `times` times (Boehm's algorithm, NURBS Book A5.1); needs s + times <= p."""
    k = int(np.searchsorted(knots, u, "right")) - 1  # knots[k] <= u < knots[k + 1]
    s = multiplicity(knots, u)
    n = len(coeffs) - 1
    new_knots = np.concatenate([knots[:k + 1], np.full(times, u), knots[k + 1:]])
    out = np.empty((n + times + 1,) + coeffs.shape[1:])
    out[:k - p + 1] = coeffs[:k - p + 1]
    out[k - s + times:] = coeffs[k - s:]
    work = coeffs[k - p:k - s + 1].copy()
    shape = (-1,) + (1,) * (coeffs.ndim - 1)
    last = k - p
    for j in range(1, times + 1):
        last = k - p + j
        i = np.arange(p - j - s + 1)
        alpha = ((u - knots[last + i]) / (knots[i + k + 1] - knots[last + i])).reshape(shape)
        work[:p - j - s + 1] = alpha * work[1:p - j - s + 2] + (1.0 - alpha) * work[:p - j - s + 1]
        out[last] = work[0]
        out[k + times - j - s] = work[p - j - s]
    out[last + 1:k - s] = work[1:k - s - last]
    return new_knots, out


def _book_span(knots, p, u):
    """FindSpan of the NURBS Book (A2.1): the domain end belongs to the last span n."""
    n = len(knots) - p - 2
    if u >= knots[n + 1]:
        return n
    return int(np.searchsorted(knots, u, "right")) - 1


def _refine_axis(knots, p, coeffs, new):
    """Insert all knots `new` at once (knot refinement, NURBS Book A5.4)."""
    x = np.sort(np.asarray(new, dtype=float))
    if len(x) == 0:
        return knots.copy(), coeffs.copy()
    n, r = len(coeffs) - 1, len(x) - 1
    m = n + p + 1
    a, b = _book_span(knots, p, x[0]), _book_span(knots, p, x[-1]) + 1
    out = np.empty((n + r + 2,) + coeffs.shape[1:])
    new_knots = np.empty(m + r + 2)
    out[:a - p + 1] = coeffs[:a - p + 1]
    out[b + r:] = coeffs[b - 1:]
    new_knots[:a + 1] = knots[:a + 1]
    new_knots[b + p + r + 1:] = knots[b + p:]
    i, k = b + p - 1, b + p + r
    for j in range(r, -1, -1):
        while x[j] <= knots[i] and i > a:
            out[k - p - 1] = coeffs[i - p - 1]
            new_knots[k] = knots[i]
            k, i = k - 1, i - 1
        out[k - p - 1] = out[k - p]
        for ell in range(1, p + 1):
            ind = k - p + ell
            alpha = new_knots[k + ell] - x[j]
            if alpha == 0.0:
                out[ind - 1] = out[ind]
            else:
                alpha /= new_knots[k + ell] - knots[i - p + ell]
                out[ind - 1] = alpha * out[ind - 1] + (1.0 - alpha) * out[ind]
        new_knots[k] = x[j]
        k -= 1
    return new_knots, out


def _clamp_axis(knots, p, coeffs):
    """The same spline on its domain [a, b] with a and b repeated p + 1 times: the ends raised
    to multiplicity p (A5.4), the basis functions vanishing on [a, b] dropped."""
    a, b = _domain(knots, p)
    extra = np.repeat([a, b], [max(0, p - multiplicity(knots, a)),
                               max(0, p - multiplicity(knots, b))])
    knots, coeffs = _refine_axis(knots, p, coeffs, extra)
    first = int(np.searchsorted(knots, a, "right")) - 1 - p  # basis functions ending at a drop
    stop = int(np.searchsorted(knots, b, "left"))  # and those starting at b
    new_knots = knots[first:stop + p + 1].copy()
    new_knots[0], new_knots[-1] = a, b  # the outermost knots do not act on the domain
    return new_knots, coeffs[first:stop]


def _extract_axis(knots, p, coeffs, extra_breaks=()):
    """Bezier pieces (nb, p + 1, ...) and breakpoints (nb + 1,) (NURBS Book Sec. 5.6, A5.6).

    Every distinct knot (and extra break) inside the domain is raised to multiplicity p by A5.4;
    the p + 1 coefficients over each non-empty span are then its Bezier points.
    """
    knots, coeffs = _clamp_axis(knots, p, coeffs)
    a, b = _domain(knots, p)
    breaks = np.unique(np.concatenate([knots, np.asarray(extra_breaks, dtype=float)]))
    breaks = breaks[(breaks >= a) & (breaks <= b)]
    inner = breaks[1:-1]
    have = np.searchsorted(knots, inner, "right") - np.searchsorted(knots, inner, "left")
    knots, coeffs = _refine_axis(knots, p, coeffs, np.repeat(inner, np.maximum(0, p - have)))
    spans = np.searchsorted(knots, breaks[:-1], "right") - 1
    return coeffs[spans[:, None] - p + np.arange(p + 1)], breaks


def _assemble_axis(pieces, breaks):
    """The B-spline made of Bezier pieces (nb, P + 1, ...): every break repeated P + 1 times."""
    count = pieces.shape[1]
    knots = np.repeat(breaks, count)
    return knots, pieces.reshape((-1,) + pieces.shape[2:])


def _removal_window(knots, p, u):
    """Where removing one copy of u acts: (r, lo, width, system) for _coarsen_axis.

    Boehm's insertion of u into the coarser knots T reads Q_j = a_j P_j + (1 - a_j) P_{j-1},
    a_j = (u - T_j) / (T_{j+p} - T_j), for the p - s + 1 coefficients it changes (s: the
    multiplicity of u before removal), Q_j = P_j to their left and P_{j-1} to their right.
    With the two unchanged neighbours this is a (width + 1) x width system for P_lo ..
    P_{lo + width - 1} in terms of Q_lo .. Q_{lo + width}.
    """
    r = int(np.searchsorted(knots, u, "right")) - 1  # last copy of u
    s = multiplicity(knots, u)
    coarse = np.delete(knots, r)
    k = r - 1  # span of u in the coarse knots
    lo, width = k - p, p - s + 2
    system = np.zeros((width + 1, width))
    system[0, 0] = system[width, width - 1] = 1.0
    j = np.arange(k - p + 1, k - s + 2)
    alpha = (u - coarse[j]) / (coarse[j + p] - coarse[j])
    rows = np.arange(1, width)
    system[rows, rows] = alpha
    system[rows, rows - 1] = 1.0 - alpha
    return r, lo, width, system, coarse


def _coarsen_axis(knots, p, coeffs, target):
    """Coefficients on the coarser knot vector `target` of a spline that lies in its space.

    Knot removal (NURBS Book A5.8) of knots known to be removable, one copy at a time from the
    right: A5.8 solves the removal equations of _removal_window from both ends; here the small
    overdetermined system is solved at once in the least-squares sense (exact for a removable
    knot, using every equation), vectorised over the trailing axes. Coefficients right of a
    removed knot are final, so they are set aside instead of being shifted again.
    """
    head, done = coeffs.copy(), []
    for u in knots_to_insert(target, knots)[::-1]:
        r, lo, width, system, knots = _removal_window(knots, p, u)
        rhs = head[lo:lo + width + 1].reshape(width + 1, -1)
        middle = np.linalg.lstsq(system, rhs, rcond=None)[0]
        end = min(r + 1, len(head))  # coefficients from `end` on are final
        done.append(head[end:])
        head[lo + width:end - 1] = head[lo + width + 1:end].copy()
        head[lo:lo + width] = middle.reshape((width,) + coeffs.shape[1:])
        head = head[:end - 1]
    return np.concatenate([head] + done[::-1])


def elevated_knots(knots: ArrayLike, p: int, times: int) -> Knots:
    """Knots of the degree-(p + times) spline equal to a clamped degree-p one (NURBS Book Sec. 5.5):
    every distinct knot gains `times` in multiplicity (the ends p + times + 1)."""
    values, counts = np.unique(knots, return_counts=True)
    return np.repeat(values, np.minimum(counts + times, p + times + 1))


def _elevate_axis(knots, p, coeffs, times):
    """Degree elevation by `times`: elevate every Bezier piece (Eq. 5.36), then remove the knots
    the elevated spline does not need (exact removal, see _coarsen_axis)."""
    if times == 0:
        return knots.copy(), coeffs.copy()
    knots, coeffs = _clamp_axis(knots, p, coeffs)
    pieces, breaks = _extract_axis(knots, p, coeffs)
    elevated = np.moveaxis(bezier.elevate(np.moveaxis(pieces, 1, 0), times), 0, 1)
    fine_knots, fine = _assemble_axis(elevated, breaks)
    target = elevated_knots(knots, p, times)
    return target, _coarsen_axis(fine_knots, p + times, fine, target)


# ---------------------------------------------------------------- nets

def apply_along(direction: int, net: Net, kernel: Callable[..., tuple[Knots, Array]],
                *args: object) -> Net:
    """Apply a kernel (knots, p, coeffs, *args) -> (knots, coeffs) along one direction."""
    coeffs = np.moveaxis(net.coeffs, direction, 0)
    knots, new = kernel(net.knots[direction], net.degrees[direction], coeffs, *args)
    knot_list = list(net.knots)
    knot_list[direction] = knots
    return Net(net.degrees, tuple(knot_list), np.moveaxis(new, 0, direction))


def with_degree(net: Net, direction: int, degree: int) -> Net:
    degrees = list(net.degrees)
    degrees[direction] = degree
    return Net(tuple(degrees), net.knots, net.coeffs)


def refine_net(net: Net, new_knots: ArrayLike, direction: int = 0) -> Net:
    return apply_along(direction, net, _refine_axis, new_knots)


def clamp_net(net: Net) -> Net:
    for direction in range(len(net.degrees)):
        net = apply_along(direction, net, _clamp_axis)
    return net


def elevate_net(net: Net, times: int, direction: int = 0) -> Net:
    net = apply_along(direction, net, _elevate_axis, times)
    return with_degree(net, direction, net.degrees[direction] + times)


def coarsen_net(net: Net, target_knots: Sequence[ArrayLike]) -> Net:
    """The net on coarser knot vectors (one per direction) that its spline lies on exactly."""
    for direction, target in enumerate(target_knots):
        coeffs = np.moveaxis(net.coeffs, direction, 0)
        new = _coarsen_axis(net.knots[direction], net.degrees[direction], coeffs, target)
        knot_list = list(net.knots)
        knot_list[direction] = np.asarray(target, dtype=float)
        net = Net(net.degrees, tuple(knot_list), np.moveaxis(new, 0, direction))
    return net


def bezier_net(net: Net, extra_breaks: Sequence[ArrayLike] | None = None,
               directions: Sequence[int] | None = None) -> tuple[Array, tuple[Knots, ...]]:
    """Bezier pieces of a net: (pieces, breaks), cut in every direction or only in `directions`.

    pieces: (nb_1[, nb_2], p_1 + 1[, p_2 + 1], c), an uncut direction keeping its n coefficients
    in place of nb; breaks: per cut direction the nb + 1 breakpoints. extra_breaks (one list per
    direction, optional) adds breakpoints, to cut two splines alike.
    """
    coeffs, all_breaks = net.coeffs, []
    for direction in range(len(net.degrees)) if directions is None else directions:
        p, knots = net.degrees[direction], net.knots[direction]
        extra = () if extra_breaks is None else extra_breaks[direction]
        pieces, breaks = _extract_axis(knots, p, np.moveaxis(coeffs, direction, 0), extra)
        coeffs = np.moveaxis(pieces, (0, 1), (direction, -2))
        all_breaks.append(breaks)
    return coeffs, tuple(all_breaks)


def assemble_net(pieces: Array, breaks: Sequence[Knots]) -> Net:
    """The net made of Bezier pieces laid out as bezier_net returns them (every break at full
    multiplicity P + 1, so the pieces need not join)."""
    dims = len(breaks)
    order = [axis for d in range(dims) for axis in (d, dims + d)] + [2 * dims]
    joined = np.transpose(pieces, order)
    counts = pieces.shape[dims:2 * dims]
    shape = tuple(pieces.shape[d] * counts[d] for d in range(dims)) + pieces.shape[2 * dims:]
    knots = tuple(np.repeat(b, c) for b, c in zip(breaks, counts))
    return Net(tuple(c - 1 for c in counts), knots, joined.reshape(shape))


def merge_nets(a: Net, b: Net) -> tuple[Net, Net]:
    """Two nets brought onto the same degrees and knot vectors (clamped, elevated, refined)."""
    if len(a.degrees) != len(b.degrees):
        raise InputError("splines: cannot combine a curve with a surface")
    a, b = clamp_net(a), clamp_net(b)
    for direction in range(len(a.degrees)):
        check_same_domain(a, b, direction)
        degree = max(a.degrees[direction], b.degrees[direction])
        a = elevate_net(a, degree - a.degrees[direction], direction)
        b = elevate_net(b, degree - b.degrees[direction], direction)
        common = merge_knot_vectors(a.knots[direction], b.knots[direction])
        a = refine_net(a, knots_to_insert(a.knots[direction], common), direction)
        b = refine_net(b, knots_to_insert(b.knots[direction], common), direction)
    return a, b


def check_same_domain(a: Net, b: Net, direction: int) -> None:
    da = _domain(a.knots[direction], a.degrees[direction])
    db = _domain(b.knots[direction], b.degrees[direction])
    if da != db:
        raise InputError(f"splines: the domains differ in direction {direction}: "
                         f"[{da[0]}, {da[1]}] and [{db[0]}, {db[1]}]")


# ---------------------------------------------------------------- objects <-> nets

def as_net(spline: Spline) -> Net:
    """The coefficient net of a curve or tensor spline (homogeneous when weighted)."""
    coeffs = spline.points if spline.weights is None else spline.homogeneous()
    degrees = (spline.degree,) if isinstance(spline, BSplineCurve) else spline.degree
    knots = (spline.knots,) if isinstance(spline, BSplineCurve) else spline.knots
    return Net(tuple(degrees), tuple(knots), coeffs)


def polynomial_spline(net: Net, name: str = "net") -> BSplineCurve | TensorSpline:
    """The net's coefficients as a non-rational spline, BSplineCurve or TensorSpline, for the
    one evaluator (a homogeneous net (w P, w) gives the homogeneous spline)."""
    if len(net.degrees) == 1:
        return BSplineCurve(net.degrees[0], net.knots[0], net.coeffs, name=name)
    return TensorSpline(net.degrees, net.knots, net.coeffs, name=name)


def from_net(net: Net, like: Spline) -> Spline:
    """A spline of the same type (and name, meta, rational or not) as `like` with this net."""
    points, weights = net.coeffs, None
    if like.weights is not None:
        points, weights = net.coeffs[..., :-1] / net.coeffs[..., -1:], net.coeffs[..., -1]
    if isinstance(like, BSplineCurve):
        return BSplineCurve(net.degrees[0], net.knots[0], points, weights, like.name, like.meta)
    return type(like)(net.degrees, net.knots, points, weights, name=like.name, meta=like.meta)


def _check_direction(spline, direction):
    if direction not in range(len(as_net(spline).degrees)):
        raise InputError(f"{spline.name}: direction must be 0 (u) or 1 (v) for a surface, "
                         f"0 for a curve; got {direction}")


def _check_new_knots(spline, direction, values, limit):
    """Inserted knots lie in the domain and reach at most multiplicity `limit` (+ existing)."""
    net = as_net(spline)
    knots, p = net.knots[direction], net.degrees[direction]
    a, b = _domain(knots, p)
    if not np.all(np.isfinite(values)) or np.any((values < a) | (values > b)):
        raise InputError(f"{spline.name}: knots to insert must lie in the domain [{a}, {b}]")
    merged = np.sort(np.concatenate([knots, values]))
    for value in np.unique(values):
        if multiplicity(merged, value) > limit(p):
            raise InputError(f"{spline.name}: inserting {value} would raise its multiplicity to "
                             f"{multiplicity(merged, value)}, more than {limit(p)}")


# ---------------------------------------------------------------- public operations

def insert_knot(spline: Spline, u: float, times: int = 1, direction: int = 0) -> Spline:
    """The same spline with knot u inserted `times` times (A5.1); final multiplicity <= degree."""
    _check_direction(spline, direction)
    times = int(times)
    if times < 0:
        raise InputError(f"{spline.name}: times must be >= 0, got {times}")
    _check_new_knots(spline, direction, np.full(times, float(u)), lambda p: p)
    if times == 0:
        return from_net(as_net(spline), spline)
    return from_net(apply_along(direction, as_net(spline), _insert_axis, float(u), times), spline)


def refine_knots(spline: Spline, new_knots: ArrayLike, direction: int = 0) -> Spline:
    """The same spline with all of `new_knots` inserted (A5.4); multiplicities up to degree + 1."""
    _check_direction(spline, direction)
    values = np.sort(np.asarray(new_knots, dtype=float).ravel())
    _check_new_knots(spline, direction, values, lambda p: p + 1)
    return from_net(refine_net(as_net(spline), values, direction), spline)


def clamp(spline: Spline) -> Spline:
    """The same spline with clamped knot vectors (the domain ends of multiplicity degree + 1)."""
    return from_net(clamp_net(as_net(spline)), spline)


def elevate_degree(spline: Spline, times: int = 1, direction: int = 0) -> Spline:
    """The same spline with its degree raised by `times` in one direction (Sec. 5.5)."""
    _check_direction(spline, direction)
    if int(times) < 0:
        raise InputError(f"{spline.name}: times must be >= 0, got {times}")
    return from_net(elevate_net(as_net(spline), int(times), direction), spline)


def bezier_pieces(spline: Spline, direction: int | None = None) -> BezierPieces:
    """The Bezier pieces of a curve or surface with their parameter intervals (Sec. 5.6).

    A surface is cut into patches (nbu, nbv, p + 1, q + 1, k), or with direction 0 / 1 into
    strips (nbu, nv, p + 1, k) / (nu, nbv, q + 1, k); intervals has one (nb, 2) array per cut.
    """
    directions = None
    if direction is not None:
        _check_direction(spline, direction)
        directions = (direction,)
    pieces, breaks = bezier_net(as_net(spline), directions=directions)
    intervals = tuple(np.stack([b[:-1], b[1:]], axis=1) for b in breaks)
    if spline.weights is None:
        return BezierPieces(pieces, None, intervals)
    return BezierPieces(pieces[..., :-1] / pieces[..., -1:], pieces[..., -1], intervals)


def merge_knots(a: Spline, b: Spline) -> tuple[Spline, Spline]:
    """Splines a and b brought onto common degrees and knot vectors in every direction."""
    net_a, net_b = merge_nets(as_net(a), as_net(b))
    return from_net(net_a, a), from_net(net_b, b)
