"""Rational B-spline curves and tensor-product splines of any dimension: validated data,
evaluation, derivatives, normals.

A spline is held as its degree, complete knot vector(s), control points of any dimension k >= 1
(BSplineCurve (n, k), TensorSpline (nu, nv, k); BSplineSurface is the 3-D TensorSpline, the
geometric surface) and optional weights (None: polynomial). Evaluation works in homogeneous
coordinates (w * P, w), one contraction for every coordinate, and turns the homogeneous
derivatives into rational ones with the Leibniz rule (NURBS Book A4.2 / A4.4).
"""
from __future__ import annotations

from collections.abc import Sequence
from math import comb

import numpy as np

from . import basis
from ..errors import InputError
from .types import (ArrayLike, ControlPoints, Derivatives, Interval, Mask, Parameters, Points,
                    Rectangle)

SCATTER_CHUNK = 16384  # scattered evaluation works through the points in chunks of this size
DENSE_BASIS_BUDGET = 2 ** 24  # entries of a grid's dense basis matrices (128 MB); beyond, the
                              # grid is evaluated as scattered points, chunk by chunk


DEFAULT_RELATIVE_TOLERANCE = 1e-3  # every method's tolerance when none is given: this fraction
                                   # of the model's size (bounding_box_diagonal)


NORMAL_CHECK_GRID = 17  # samples a side where every surface's normal must be defined


def check_normals(surface: BSplineSurface) -> None:
    """A surface whose normal is undefined somewhere (all points at one place, a whole edge
    of zero length where no limit exists) has no offset there: InputError, saying where. The
    rule every method and the quadratic spline approximation apply before any work."""
    (u0, u1), (v0, v1) = surface.domain
    u = np.linspace(u0, u1, NORMAL_CHECK_GRID)
    v = np.linspace(v0, v1, NORMAL_CHECK_GRID)
    _, undefined, _ = surface.normals(u, v, grid=True)
    if undefined.any():
        i, j = np.argwhere(undefined)[0]
        raise InputError(f"{surface.name}: the surface normal is undefined at (u, v) = "
                         f"({u[i]:.4g}, {v[j]:.4g}) ({int(undefined.sum())} of "
                         f"{undefined.size} samples): a degenerate surface has no offset")


def default_tolerance(*entities: object) -> float:
    """The tolerance of a method given none: DEFAULT_RELATIVE_TOLERANCE of the bounding-box
    diagonal of what it offsets together (1e-3 when that has no extent)."""
    return DEFAULT_RELATIVE_TOLERANCE * (bounding_box_diagonal(*entities) or 1.0)


def bounding_box_diagonal(*entities: object) -> float:
    """The diagonal of the bounding box of the entities' control points (curves in the plane
    too; 0.0 when there are none), the length relative tolerances scale with. Coordinates so
    large or small that the squares overflow or underflow are scaled first (inf only for an
    infinite extent)."""
    lows, highs = [], []
    for entity in entities:
        points = np.asarray(getattr(entity, "points", ()), dtype=float)
        if points.size:
            points = points.reshape(-1, points.shape[-1])
            lows.append(np.pad(points.min(axis=0), (0, 3 - points.shape[1])))
            highs.append(np.pad(points.max(axis=0), (0, 3 - points.shape[1])))
    if not lows:
        return 0.0
    with np.errstate(all="ignore"):
        extent = np.max(highs, axis=0) - np.min(lows, axis=0)
        largest = float(extent.max())
        if not 0 < largest < np.inf:
            return largest
        # scaled by the largest extent first: squares of 1e200 overflow, of 1e-200 underflow
        return largest * float(np.linalg.norm(extent / largest))


def _finite(name, field, arr):
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: field '{field}' holds NaN or infinite values")


def _check_knots(name, field, knots, degree, count):
    if knots.ndim != 1:
        raise InputError(f"{name}: field '{field}' must be a flat list of numbers")
    _finite(name, field, knots)
    if len(knots) != count + degree + 1:
        raise InputError(
            f"{name}: field '{field}' has {len(knots)} knots, expected {count + degree + 1}"
            f" ({count} points + degree {degree} + 1)")
    if np.any(np.diff(knots) < 0):
        raise InputError(f"{name}: field '{field}' has decreasing knots")
    if not knots[degree] < knots[count]:
        raise InputError(f"{name}: field '{field}' gives an empty domain")


def _check_weights(name, weights, shape):
    if weights is None:
        return None
    weights = np.asarray(weights, dtype=float)
    if weights.shape != shape:
        raise InputError(f"{name}: field 'weights' has shape {weights.shape}, expected {shape}")
    _finite(name, "weights", weights)
    if np.any(weights <= 0):
        raise InputError(f"{name}: field 'weights' must be positive")
    return weights


def rational_derivatives(homogeneous: Derivatives) -> Derivatives:
    """Derivatives of a rational map from those of its homogeneous form (NURBS Book A4.2).

    homogeneous: (K+1, ..., dim+1) with the weight last. Returns (K+1, ..., dim).
    """
    a, w = homogeneous[..., :-1], homogeneous[..., -1:]
    out = np.empty_like(a)
    for k in range(len(a)):
        v = a[k].copy()
        for i in range(1, k + 1):
            v -= comb(k, i) * w[i] * out[k - i]
        out[k] = v / w[0]
    return out


def rational_derivatives_2d(a: Derivatives, w: Derivatives, order: int) -> Derivatives:
    """Surface version (NURBS Book A4.4): a[k, l], w[k, l] hold d^(k+l)/du^k dv^l of w*P and w.

    Works in any layout in which w[k, l] broadcasts against a[k, l].
    """
    out = np.zeros_like(a)
    for k in range(order + 1):
        for ell in range(order - k + 1):
            v = a[k, ell].copy()
            for j in range(1, ell + 1):
                v -= comb(ell, j) * w[0, j] * out[k, ell - j]
            for i in range(1, k + 1):
                v -= comb(k, i) * w[i, 0] * out[k - i, ell]
                for j in range(1, ell + 1):
                    v -= comb(k, i) * comb(ell, j) * w[i, j] * out[k - i, ell - j]
            out[k, ell] = v / w[0, 0]
    return out


class BSplineCurve:
    """A (rational) B-spline curve: points (n, k) for any k >= 1, knots (n + degree + 1,),
    weights (n,) or None."""

    kind = "bspline_curve"

    def __init__(self, degree: int, knots: ArrayLike, points: ArrayLike,
                 weights: ArrayLike | None = None, name: str = "curve",
                 meta: dict | None = None) -> None:
        self.name = str(name)
        self.degree = int(degree)
        self.points = np.asarray(points, dtype=float)
        self.knots = np.asarray(knots, dtype=float)
        self.meta = dict(meta or {})
        if self.degree < 1:
            raise InputError(f"{name}: field 'degree' must be at least 1, got {degree}")
        if (self.points.ndim != 2 or self.points.shape[1] < 1
                or len(self.points) < self.degree + 1):
            raise InputError(f"{name}: field 'points' needs at least degree + 1 = "
                             f"{self.degree + 1} points of equal dimension")
        _finite(name, "points", self.points)
        _check_knots(name, "knots", self.knots, self.degree, len(self.points))
        self.weights = _check_weights(name, weights, (len(self.points),))

    @property
    def count(self) -> int:
        return len(self.points)

    @property
    def dim(self) -> int:
        """k, the dimension of the points."""
        return self.points.shape[1]

    @property
    def rational(self) -> bool:
        return self.weights is not None and not np.allclose(self.weights, 1.0, rtol=0, atol=1e-15)

    @property
    def domain(self) -> Interval:
        return basis.domain(self.knots, self.degree)

    def homogeneous(self) -> ControlPoints:
        """Control points as (w * P, w), shape (n, dim + 1)."""
        w = np.ones(self.count) if self.weights is None else self.weights
        return np.concatenate([self.points * w[:, None], w[:, None]], axis=1)

    def derivatives(self, t: ArrayLike, order: int = 1) -> Derivatives:
        """Point and derivatives up to `order` at each t: shape (order + 1, len(t), dim)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ders, spans = basis.basis_functions(self.knots, self.degree, t, order)
        idx = spans[:, None] - self.degree + np.arange(self.degree + 1)
        hom = np.einsum("kmr,mrc->kmc", ders, self.homogeneous()[idx])
        return rational_derivatives(hom)

    def evaluate(self, t: ArrayLike) -> Points:
        return self.derivatives(t, 0)[0]

    def __repr__(self):
        return f"BSplineCurve({self.name!r}, degree={self.degree}, points={self.count})"


class TensorSpline:
    """A (rational) tensor-product B-spline map (u, v) -> R^k for any k >= 1: the one surface
    evaluator (splipy's model: the basis per direction, one contraction for any dimension).

    points (nu, nv, k) with i along u and j along v, knots (ku, kv), weights (nu, nv) or None.
    A scalar function is k = 1 (exchange.ScalarSpline holds one); the spline algebra's
    functions are non-rational ones (their coefficients are `coeffs`); BSplineSurface is the
    3-D one, a geometric surface. Normals need k = 3 (InputError otherwise).
    """

    kind = "tensor_spline"
    points_field = "coeffs"  # what validation messages call the coefficients

    def __init__(self, degree: Sequence[int], knots: Sequence[ArrayLike], points: ArrayLike,
                 weights: ArrayLike | None = None, name: str = "tensor spline",
                 meta: dict | None = None) -> None:
        self.name = str(name)
        try:
            self.degree = (int(degree[0]), int(degree[1]))
        except (TypeError, IndexError, ValueError):
            raise InputError(f"{name}: field 'degree' must be two integers [p, q]") from None
        self.points = np.asarray(points, dtype=float)
        self.meta = dict(meta or {})
        if min(self.degree) < 1:
            raise InputError(f"{name}: field 'degree' must be at least 1 in u and v")
        self._check_dimension()
        _finite(name, self.points_field, self.points)
        if len(knots) != 2:
            raise InputError(f"{name}: field 'knots' must hold two knot vectors [u, v]")
        self.knots = (np.asarray(knots[0], dtype=float), np.asarray(knots[1], dtype=float))
        for axis, field in enumerate(("knots[0] (u)", "knots[1] (v)")):
            if self.points.shape[axis] < self.degree[axis] + 1:
                raise InputError(f"{name}: field '{self.points_field}' needs at least degree + 1"
                                 f" = {self.degree[axis] + 1} points along {'uv'[axis]}")
            _check_knots(name, field, self.knots[axis], self.degree[axis], self.points.shape[axis])
        self.weights = _check_weights(name, weights, self.points.shape[:2])

    def _check_dimension(self):
        if self.points.ndim != 3 or self.points.shape[2] < 1:
            raise InputError(f"{self.name}: field '{self.points_field}' must be an nu x nv grid "
                             "of k-D points, shape (nu, nv, k) with k >= 1")

    @property
    def coeffs(self) -> ControlPoints:
        """The control points under the algebra's name (a non-rational function's coefficients)."""
        return self.points

    @property
    def dim(self) -> int:
        """k, the dimension of the points."""
        return self.points.shape[2]

    @property
    def shape(self) -> tuple[int, int]:
        return self.points.shape[:2]

    def swapped(self) -> TensorSpline:
        """The same spline with u and v exchanged: S'(v, u) = S(u, v), so S'_u x S'_v =
        -(S_u x S_v): its normal is the other one (readers use it for faces the file reverses)."""
        return type(self)(self.degree[::-1], self.knots[::-1], self.points.transpose(1, 0, 2),
                          None if self.weights is None else self.weights.T, name=self.name,
                          meta=self.meta)

    @property
    def rational(self) -> bool:
        return self.weights is not None and not np.allclose(self.weights, 1.0, rtol=0, atol=1e-15)

    @property
    def domain(self) -> Rectangle:
        """((u0, u1), (v0, v1))."""
        return (basis.domain(self.knots[0], self.degree[0]),
                basis.domain(self.knots[1], self.degree[1]))

    def homogeneous(self) -> ControlPoints:
        """Control points as (w * P, w), shape (nu, nv, k + 1)."""
        w = np.ones(self.shape) if self.weights is None else self.weights
        return np.concatenate([self.points * w[..., None], w[..., None]], axis=2)

    def _contracted(self):
        """The coefficients the evaluation contracts: (w P, w) of a rational spline, else w P
        alone (the points; weights all 1 within 1e-15 scale them as the rational form would)."""
        if self.rational:
            return self.homogeneous()
        return self.points if self.weights is None else self.points * self.weights[..., None]

    def derivatives_grid(self, u: Parameters, v: Parameters, order: int = 1) -> Derivatives:
        """Derivatives on the grid u x v: shape (order+1, order+1, len(u), len(v), k).

        [k, l] is d^(k+l) S / du^k dv^l (filled for k + l <= order): a tensor contraction of
        dense basis matrices with the homogeneous control net, one matrix product per
        coordinate. The result is a view of a coordinate-first array (fast per-coordinate rows).
        A grid whose dense matrices would pass DENSE_BASIS_BUDGET entries (a long net sampled
        at as many points) is evaluated as scattered points instead, in bounded memory.
        """
        (nu, nv), mu, mv, dim = self.shape, len(u), len(v), self.dim
        if (order + 1) * max(mu * nu, mv * nv) > DENSE_BASIS_BUDGET:
            uu, vv = (a.ravel() for a in np.meshgrid(u, v, indexing="ij"))
            return self.derivatives_at(uu, vv, order).reshape(order + 1, order + 1, mu, mv, dim)
        bu = basis.basis_matrix(self.knots[0], self.degree[0], u, order)
        bv = basis.basis_matrix(self.knots[1], self.degree[1], v, order)
        net = np.ascontiguousarray(np.moveaxis(self._contracted(), 2, 0))  # (k [+ 1], nu, nv)
        hom = np.empty((order + 1, order + 1, len(net), bu.shape[1], bv.shape[1]))
        for k in range(order + 1):
            hom[k, order - k + 1:] = 0.0  # the slots with k + l > order
            half = np.matmul(bu[k], net)  # (k [+ 1], mu, nv)
            for ell in range(order - k + 1):
                np.matmul(half, bv[ell].T, out=hom[k, ell])
        return np.moveaxis(self._rational(hom[:, :, :dim], hom[:, :, dim:], order), 2, -1)

    def derivatives_at(self, u: ArrayLike, v: ArrayLike, order: int = 1) -> Derivatives:
        """Derivatives at scattered (u[i], v[i]): shape (order+1, order+1, len(u), k)."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        v = np.atleast_1d(np.asarray(v, dtype=float))
        if u.shape != v.shape or u.ndim != 1:
            raise ValueError("u and v must be flat arrays of the same length")
        out = np.zeros((order + 1, order + 1, len(u), self.dim))
        for lo in range(0, len(u), SCATTER_CHUNK):
            sl = slice(lo, lo + SCATTER_CHUNK)
            out[:, :, sl] = self._derivatives_chunk(u[sl], v[sl], order)
        return out

    def _derivatives_chunk(self, u, v, order):
        """The (p+1)(q+1) control points around each point, contracted with its basis values."""
        (p, q), (nu, nv) = self.degree, self.shape
        net = self._contracted()
        width = net.shape[2]
        du, su = basis.basis_functions(self.knots[0], p, u, order)
        dv, sv = basis.basis_functions(self.knots[1], q, v, order)
        corner = (su - p) * nv + (sv - q)  # flat index of each point's first control point
        offsets = (np.arange(p + 1)[:, None] * nv + np.arange(q + 1)).ravel()
        local = net.reshape(nu * nv, width).take(corner[:, None] + offsets, axis=0)
        local = local.reshape(len(u), p + 1, (q + 1) * width)  # (m, p+1, (q+1) * width)
        hom = np.zeros((order + 1, order + 1, len(u), width))
        for k in range(order + 1):
            half = np.einsum("mr,mrx->mx", du[k], local).reshape(len(u), q + 1, width)
            for ell in range(order - k + 1):
                hom[k, ell] = np.einsum("ms,msc->mc", dv[ell], half)
        return self._rational(hom[..., :self.dim], hom[..., self.dim:], order)

    def _rational(self, a, w, order):
        if not self.rational:
            return a  # all weights 1: homogeneous and Euclidean derivatives coincide
        return rational_derivatives_2d(a, w, order)

    def derivatives(self, u: ArrayLike, v: ArrayLike, order: int = 1,
                    grid: bool = False) -> Derivatives:
        return (self.derivatives_grid if grid else self.derivatives_at)(u, v, order)

    def evaluate(self, u: ArrayLike, v: ArrayLike, grid: bool = False) -> Points:
        return self.derivatives(u, v, 0, grid)[0, 0]

    def normals(self, u: ArrayLike, v: ArrayLike, grid: bool = False,
                ders: Derivatives | None = None,
                scale: float | None = None) -> tuple[Points, Mask, Derivatives]:
        """Unit normals S_u x S_v / |S_u x S_v| with the limit normal on collapsed edges
        (3-D points only: InputError for any other k).

        Returns (normals, degenerate mask, ders); pass order-2 `ders` to reuse them, and the
        derivative scale degeneracy is judged against (differential.unit_normals; default:
        the largest |S_u|, |S_v| of these points) to judge every batch alike.
        """
        from .differential import inward_sides, unit_normals  # differential: arrays only
        if self.dim != 3:
            raise InputError(f"{self.name}: normals need 3-D points, this spline's points are "
                             f"{self.dim}-D")
        u = np.atleast_1d(np.asarray(u, dtype=float))
        v = np.atleast_1d(np.asarray(v, dtype=float))
        if ders is None:
            ders = self.derivatives(u, v, 2, grid)
        side_u, side_v = inward_sides(u, v, self.domain)
        if grid:
            side_u, side_v = side_u[:, None], side_v[None, :]
        normals, degenerate = unit_normals(ders, scale, inward=(side_u, side_v))
        return normals, degenerate, ders

    def __repr__(self):
        return (f"{type(self).__name__}({self.name!r}, degree={self.degree}, "
                f"points={self.shape}, dim={self.dim})")


class BSplineSurface(TensorSpline):
    """A (rational) tensor-product B-spline surface in 3-D: a TensorSpline with k = 3, the
    geometric entity every method offsets (file readers make these).

    points (nu, nv, 3) with i along u and j along v, knots (ku, kv), weights (nu, nv) or None.
    """

    kind = "bspline_surface"
    points_field = "points"

    def __init__(self, degree: Sequence[int], knots: Sequence[ArrayLike], points: ArrayLike,
                 weights: ArrayLike | None = None, name: str = "surface",
                 meta: dict | None = None) -> None:
        super().__init__(degree, knots, points, weights, name, meta)

    def _check_dimension(self):
        if self.points.ndim != 3 or self.points.shape[2] != 3:
            raise InputError(f"{self.name}: field 'points' must be an nu x nv grid of 3D points")
