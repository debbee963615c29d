"""Rational triangular Bezier patches of any degree, with trim regions.

A patch of degree n is a(u, v) = sum p_ijk B_ijk(u, v, w), i + j + k = n, w = 1 - u - v,
B_ijk = n!/(i!j!k!) u^i v^j w^k (Bastl et al., Eqs. 1-2); a rational patch is the quotient of
sum w_ijk p_ijk B_ijk by sum w_ijk B_ijk, handled in homogeneous coordinates (w p, w).

Control points are held in the canonical order of `canonical_indices` (sorted by k, then j).
The algorithms work on a dense "net": an (n+1, n+1, c) array with net[i, j] = p_{i, j, n-i-j}
(entries with i + j > n unused), on which a de Casteljau step, a directional difference and a
degree elevation are each a few shifted slices. Formulas: Farin, "Curves and Surfaces for CAGD",
chapter "Triangular Bezier patches" (de Casteljau algorithm, blossoms, derivatives, degree
elevation).

A trim region is a list of polynomials in Bernstein form over the same triangle; the patch is
kept where all of them are >= 0 (DESIGN.md, JSON format).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache
from math import comb, factorial
from typing import Any

import numpy as np

from . import differential
from .bspline import SCATTER_CHUNK, BSplineSurface, rational_derivatives_2d
from ..errors import InputError
from .types import (Array, ArrayLike, ControlPoints, Derivatives, Indices, Mask, Parameters, Points,
                    Values)

DOMAIN_TOLERANCE = 1e-12  # (u, v, w) >= -this counts as inside the domain triangle


# ---------------------------------------------------------------- index triples and nets

def point_count(degree: int) -> int:
    """Number of control points of a degree-n triangle: (n + 1)(n + 2)/2."""
    return (degree + 1) * (degree + 2) // 2


@lru_cache(maxsize=None)
def canonical_indices(degree: int) -> Indices:
    """All (i, j, k) with i + j + k = degree, sorted by k, then j: for degree 2
    (2,0,0), (1,1,0), (0,2,0), (1,0,1), (0,1,1), (0,0,2), DESIGN.md's order. Shape (M, 3).
    Computed once per degree (a read-only array: copy it to change it)."""
    k, j = np.nonzero(np.add.outer(np.arange(degree + 1), np.arange(degree + 1)) <= degree)
    out = np.column_stack([degree - j - k, j, k])
    out.flags.writeable = False
    return out


@lru_cache(maxsize=None)
def multinomials(degree: int) -> Values:
    """n! / (i! j! k!) for the canonical triples (the factors of B_ijk, Bastl Eq. 2), once per
    degree (read-only)."""
    out = np.array([factorial(degree) / (factorial(i) * factorial(j) * factorial(k))
                    for i, j, k in canonical_indices(degree)])
    out.flags.writeable = False
    return out


def canonical_positions(indices: ArrayLike, degree: int) -> Indices:
    """Position of each triple (i, j, k) in `canonical_indices(degree)`: row k starts at
    k(n + 1) - k(k - 1)/2 (rows 0..k-1 hold n + 1, n, ... points), then j along the row."""
    indices = np.asarray(indices, dtype=int)
    j, k = indices[..., 1], indices[..., 2]
    return k * (degree + 1) - k * (k - 1) // 2 + j


def _to_net(coeffs, degree):
    """Canonical coefficients (M, c) -> dense net (n+1, n+1, c), net[i, j] = p_{i,j,n-i-j}."""
    idx = canonical_indices(degree)
    net = np.zeros((degree + 1, degree + 1) + coeffs.shape[1:])
    net[idx[:, 0], idx[:, 1]] = coeffs
    return net


def _from_net(net, degree):
    idx = canonical_indices(degree)
    return net[idx[:, 0], idx[:, 1]]


# ---------------------------------------------------------------- Bernstein form algorithms

def bernstein_values(degree: int, u: ArrayLike, v: ArrayLike) -> Array:
    """B_ijk(u, v, 1 - u - v) for all canonical triples (Bastl Eq. 2): shape (len(u), M)."""
    return _bernstein_rows(degree, u, v).T


def _bernstein_rows(degree, u, v):
    """Bernstein values as rows (M, len(u)): powers by repeated products, one row per triple."""
    u = np.asarray(u, dtype=float).ravel()
    v = np.asarray(v, dtype=float).ravel()
    powers = np.empty((3, degree + 1, len(u)))
    powers[:, 0] = 1.0
    for e in range(1, degree + 1):
        powers[0, e] = powers[0, e - 1] * u
        powers[1, e] = powers[1, e - 1] * v
        powers[2, e] = powers[2, e - 1] * (1.0 - u - v)
    idx = canonical_indices(degree)
    # one product per factor for all triples at once (the same operations, in the same order,
    # as one row at a time: u^i v^j times (n!/(i!j!k!) w^k))
    return (powers[0, idx[:, 0]] * powers[1, idx[:, 1]]) * (
        multinomials(degree)[:, None] * powers[2, idx[:, 2]])


def _difference(net, axis):
    """Directional difference of a degree-n net, a degree n-1 net (Farin, derivatives):
    d/du: p_{i+1,j,k} - p_{i,j,k+1}; d/dv: p_{i,j+1,k} - p_{i,j,k+1} (w = 1 - u - v)."""
    if axis == 0:
        return net[1:, :-1] - net[:-1, :-1]
    return net[:-1, 1:] - net[:-1, :-1]


def _casteljau_step(net, bary):
    """One de Casteljau step at barycentric (r0, r1, r2) (Farin, de Casteljau algorithm):
    p'_ijk = r0 p_{i+1,j,k} + r1 p_{i,j+1,k} + r2 p_{i,j,k+1}, degree n -> n - 1."""
    return bary[0] * net[1:, :-1] + bary[1] * net[:-1, 1:] + bary[2] * net[:-1, :-1]


def derivative_values(coeffs: Array, degree: int, u: ArrayLike, v: ArrayLike, order: int,
                      rows: Callable[[int], Array] | None = None) -> Derivatives:
    """d^(k+l)/du^k dv^l of sum c_ijk B_ijk at every (u[m], v[m]) for k + l <= order.

    The derivative is n!/(n-k-l)! sum (Delta_u^k Delta_v^l c)_ijk B^(n-k-l)_ijk (Farin,
    derivatives of triangular patches). Returns (order+1, order+1, len(u), c); zero for k+l > order.
    rows: optionally a function d -> _bernstein_rows(d, u, v) (a cache for fixed points).
    """
    u = np.asarray(u, dtype=float).ravel()
    v = np.asarray(v, dtype=float).ravel()
    out = np.zeros((order + 1, order + 1, len(u)) + coeffs.shape[1:])
    bases = {} if rows is None else {d: rows(d) for d in range(degree - order, degree + 1)
                                     if d >= 0}
    net_k = _to_net(coeffs, degree)
    for k in range(min(order, degree) + 1):
        net_kl = net_k
        for ell in range(min(order - k, degree - k) + 1):
            d = degree - k - ell
            if d not in bases:
                bases[d] = _bernstein_rows(d, u, v)
            scale = factorial(degree) / factorial(d)
            out[k, ell] = bases[d].T @ (scale * _from_net(net_kl, d))
            net_kl = _difference(net_kl, 1)
        net_k = _difference(net_k, 0)
    return out


def restrict_coefficients(coeffs: Array, degree: int, triangle: Array) -> Array:
    """Bernstein coefficients of the same polynomial over the triangle T0, T1, T2 ((u, v) rows).

    q_ijk = blossom(T0^i, T1^j, T2^k) (Farin, blossoms: subdivision of triangular patches), so
    the new patch b(s, t) = a(s T0 + t T1 + (1 - s - t) T2). Computed by de Casteljau steps: k
    steps at T2, then j at T1, then i at T0. The steps are taken on stacks of nets: all the
    nets after k steps at T2 together, then all after j more at T1, then i more at T0, so the
    loops run over the degree only (3 n steps); a net of lower degree padded into the stack
    takes the same steps on its own entries (a step at index (i, j) reads only (i + 1, j),
    (i, j + 1), (i, j)), whatever the padding holds.
    """
    triangle = np.asarray(triangle, dtype=float)
    bary = np.column_stack([triangle[:, 0], triangle[:, 1], 1.0 - triangle.sum(axis=1)])
    n = degree
    net = _to_net(np.asarray(coeffs, dtype=float), n)
    # the nets after k = 0..n steps at T2, padded to (n + 1, n + 1): by_k[k]
    by_k = np.zeros((n + 1,) + net.shape)
    net_k = net
    for k in range(n + 1):
        by_k[k, :n + 1 - k, :n + 1 - k] = net_k
        if k < n:
            net_k = _casteljau_step(net_k, bary[2])
    # then j more steps at T1 on all of them at once (net_jk for j + k <= n)
    pairs_j, pairs_k, nets = [], [], []
    stack = by_k
    for j in range(n + 1):
        nets.append(np.zeros((n + 1 - j,) + net.shape))
        nets[-1][:, :n + 1 - j, :n + 1 - j] = stack[:n + 1 - j]
        pairs_j += [j] * (n + 1 - j)
        pairs_k += list(range(n + 1 - j))
        if j < n:
            stack = _stacked_step(stack[:n - j], bary[1])
    stack = np.concatenate(nets)
    pairs_j, pairs_k = np.array(pairs_j), np.array(pairs_k)
    # then i = n - j - k steps at T0 take each to its point, the finished ones dropped
    out = np.zeros_like(net)
    for i in range(n + 1):
        done = pairs_j + pairs_k == n - i
        out[i, pairs_j[done]] = stack[done, 0, 0]
        if i < n:
            stack, pairs_j, pairs_k = stack[~done], pairs_j[~done], pairs_k[~done]
            stack = _stacked_step(stack, bary[0])
    return _from_net(out, n)


# the midpoint subdivision of the domain into four (Farin: subdivision of triangular patches):
# the corner triangles at (1, 0), (0, 1), (0, 0), then the middle one; each counter-clockwise
QUARTERS = (np.array([[1.0, 0.0], [0.5, 0.5], [0.5, 0.0]]),
            np.array([[0.5, 0.5], [0.0, 1.0], [0.0, 0.5]]),
            np.array([[0.5, 0.0], [0.0, 0.5], [0.0, 0.0]]),
            np.array([[0.0, 0.5], [0.5, 0.0], [0.5, 0.5]]))


@lru_cache(maxsize=None)
def quarter_matrices(degree: int) -> Array:
    """The four (M, M) matrices R with restrict_coefficients(c, degree, QUARTERS[q]) = R[q] @ c
    (the blossom is linear in the coefficients), computed once per degree (read-only). Their
    entries are >= 0 with rows summing to 1 (the quarters lie inside the domain)."""
    identity = np.eye(point_count(degree))
    out = tuple(restrict_coefficients(identity, degree, quarter) for quarter in QUARTERS)
    for matrix in out:
        matrix.flags.writeable = False
    return out


def _stacked_step(stack, bary):
    """_casteljau_step on each net of a stack (axis 0)."""
    return (bary[0] * stack[:, 1:, :-1] + bary[1] * stack[:, :-1, 1:]
            + bary[2] * stack[:, :-1, :-1])


def elevate_coefficients(coeffs: Array, degree: int) -> Array:
    """Degree n -> n + 1 (Farin, degree elevation):
    q_ijk = (i p_{i-1,j,k} + j p_{i,j-1,k} + k p_{i,j,k-1}) / (n + 1), i + j + k = n + 1."""
    n = degree
    net = _to_net(coeffs, n)
    shape = (n + 2, n + 2) + net.shape[2:]
    from_i, from_j, from_k = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    from_i[1:, :n + 1] = net
    from_j[:n + 1, 1:] = net
    from_k[:n + 1, :n + 1] = net
    i, j = np.indices((n + 2, n + 2))
    k = n + 1 - i - j
    extra = (1,) * (net.ndim - 2)
    i, j, k = (a.reshape(a.shape + extra) for a in (i, j, k))
    return _from_net((i * from_i + j * from_j + k * from_k) / (n + 1), n + 1)


def power_to_bernstein(power: ArrayLike, degree: int | None = None) -> Array:
    """Bernstein coefficients (canonical order) of sum_{a+b<=n} power[a, b] u^a v^b.

    power: (p+1, p+1, ...) with power[a, b] the coefficient of u^a v^b. Uses
    u^a v^b = sum_{i>=a, j>=b} C(i,a) C(j,b) / (C(n,a) C(n-a,b)) B_ijk, from expanding
    u^a v^b (u + v + w)^(n-a-b) with the multinomial theorem.
    """
    power = np.asarray(power, dtype=float)
    size = power.shape[0]
    a, b = np.indices((size, size))
    used = a + b < size
    if np.any(power[~used] != 0):
        raise InputError("power form: coefficients of u^a v^b with a + b >= rows must be zero")
    n = size - 1 if degree is None else int(degree)
    if n < size - 1 and np.any(power[a + b > n] != 0):
        raise InputError(f"power form: terms above degree {n}")
    idx = canonical_indices(n)
    terms = [(ai, bi) for ai, bi in zip(a[used], b[used]) if ai + bi <= n]
    matrix = np.array([[comb(i, ai) * comb(j, bi) / (comb(n, ai) * comb(n - ai, bi))
                        for ai, bi in terms] for i, j, _ in idx])
    flat = np.array([power[ai, bi] for ai, bi in terms])
    return np.tensordot(matrix, flat, axes=(1, 0))


# ---------------------------------------------------------------- validation

def _check_degree(name, field, degree, minimum):
    if isinstance(degree, bool) or not np.isscalar(degree):
        raise InputError(f"{name}: field '{field}' must be an integer, got {degree!r}")
    try:
        value = float(degree)
    except (TypeError, ValueError):
        raise InputError(f"{name}: field '{field}' must be an integer, got {degree!r}") from None
    if not value.is_integer() or value < minimum:
        raise InputError(f"{name}: field '{field}' must be an integer >= {minimum}, got {degree!r}")
    return int(value)


def _float_array(name, field, data):
    try:
        arr = np.asarray(data, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: field '{field}' must be an array of numbers of equal "
                         f"lengths") from None
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: field '{field}' holds NaN or infinite values")
    return arr


def _canonical_permutation(name, field, indices, degree):
    """Permutation taking the given rows of `indices` to canonical order; refuses anything but
    exactly the (n+1)(n+2)/2 distinct non-negative integer triples with sum n."""
    arr = _float_array(name, field, indices)
    count = point_count(degree)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"{name}: field '{field}' must be a list of [i, j, k] triples")
    if not np.all(arr == np.round(arr)) or np.any(arr < 0):
        raise InputError(f"{name}: field '{field}' must hold non-negative integers")
    arr = arr.astype(int)
    bad = np.flatnonzero(arr.sum(axis=1) != degree)
    if len(bad):
        raise InputError(f"{name}: field '{field}' entry {bad[0]} {arr[bad[0]].tolist()} does not "
                         f"sum to the degree {degree}")
    positions = canonical_positions(arr, degree)
    if len(arr) != count or len(np.unique(positions)) != count:
        raise InputError(f"{name}: field '{field}' must list each of the {count} triples with "
                         f"sum {degree} exactly once (got {len(arr)} rows, "
                         f"{len(np.unique(positions))} distinct)")
    return np.argsort(positions)


def _values_array(name, field, data, count, ndim):
    arr = _float_array(name, field, data)
    if arr.ndim != ndim or len(arr) != count or (ndim == 2 and arr.shape[1] < 1):
        what = "points of equal dimension" if ndim == 2 else "numbers"
        raise InputError(f"{name}: field '{field}' must hold {count} {what} (one per index "
                         f"triple), got shape {arr.shape}")
    return arr


# ---------------------------------------------------------------- trim polynomials

class TrimPolynomial:
    """A scalar polynomial in Bernstein form over the patch's triangle; the trim keeps >= 0."""

    def __init__(self, indices: ArrayLike, coeffs: ArrayLike, name: str = "trim",
                 field: str = "trim") -> None:
        first = _float_array(name, f"{field}.indices", indices)
        if first.ndim != 2 or first.shape[1] != 3 or len(first) == 0:
            raise InputError(f"{name}: field '{field}.indices' must be a non-empty list of "
                             f"[i, j, k] triples")
        self.degree = _check_degree(name, f"{field}.indices", first[0].sum(), 0)
        order = _canonical_permutation(name, f"{field}.indices", first, self.degree)
        coeffs = _values_array(name, f"{field}.coeffs", coeffs, len(first), 1)
        self.coeffs = coeffs[order]

    @classmethod
    def canonical(cls, degree: int, coeffs: ArrayLike) -> TrimPolynomial:
        """A trim from coefficients already in canonical order (checked: finite, one per
        triple; the general constructor's messages where not)."""
        arr = np.array(coeffs, dtype=float) if isinstance(coeffs, np.ndarray) else None
        if (arr is None or isinstance(degree, bool) or not isinstance(degree, (int, np.integer))
                or degree < 0 or arr.ndim != 1 or len(arr) != point_count(degree)
                or not np.all(np.isfinite(arr))):
            return cls(canonical_indices(degree), coeffs)
        trim = cls.__new__(cls)
        trim.degree, trim.coeffs = int(degree), arr
        return trim

    @property
    def indices(self) -> Indices:
        return canonical_indices(self.degree)

    def values(self, u: ArrayLike, v: ArrayLike) -> Values:
        u = np.asarray(u, dtype=float)
        return (bernstein_values(self.degree, u, v) @ self.coeffs).reshape(u.shape)

    def restrict(self, triangle: Array) -> TrimPolynomial:
        return TrimPolynomial.canonical(
            self.degree, restrict_coefficients(self.coeffs, self.degree, triangle))

    def elevate(self) -> TrimPolynomial:
        return TrimPolynomial.canonical(self.degree + 1,
                                        elevate_coefficients(self.coeffs, self.degree))

    def to_json(self) -> dict:
        return {"indices": self.indices.tolist(), "coeffs": self.coeffs.tolist()}


def _parse_trim(name, trim):
    """None, {"inequalities": [...]}, or a list of TrimPolynomial / {"indices", "coeffs"} /
    (indices, coeffs) items -> list of TrimPolynomial."""
    if trim is None:
        return []
    if isinstance(trim, dict):
        if "inequalities" not in trim:
            raise InputError(f"{name}: field 'trim' must hold a list 'inequalities'")
        trim = trim["inequalities"]
    if not isinstance(trim, (list, tuple)):
        raise InputError(f"{name}: field 'trim' must be a list of inequalities")
    polys = []
    for number, item in enumerate(trim):
        field = f"trim.inequalities[{number}]"
        if isinstance(item, TrimPolynomial):
            polys.append(item)
        elif isinstance(item, dict) and "indices" in item and "coeffs" in item:
            polys.append(TrimPolynomial(item["indices"], item["coeffs"], name, field))
        elif isinstance(item, (list, tuple)) and len(item) == 2:
            polys.append(TrimPolynomial(item[0], item[1], name, field))
        else:
            raise InputError(f"{name}: field '{field}' must have 'indices' and 'coeffs'")
    return polys


# ---------------------------------------------------------------- the patch

class TriangularBezier:
    """A (rational) triangular Bezier patch of degree n over the triangle u, v, w >= 0.

    indices (M, 3), points (M, dim), weights (M,) or None, in any row order (stored canonically),
    trim: see `_parse_trim`. Orientation (DESIGN.md): the normal is a_u x a_v, u and v being the
    weights of p_n00 and p_0n0.
    """

    kind = "triangular_bezier"

    def __init__(self, degree: int, indices: ArrayLike, points: ArrayLike,
                 weights: ArrayLike | None = None, trim: dict | Sequence | None = None,
                 name: str = "triangle", meta: dict | None = None) -> None:
        self.name = str(name)
        self.meta = dict(meta or {})
        self.degree = _check_degree(self.name, "degree", degree, 1)
        order = _canonical_permutation(self.name, "indices", indices, self.degree)
        count = point_count(self.degree)
        self.points = _values_array(self.name, "points", points, count, 2)[order]
        self.weights = None
        if weights is not None:
            weights = _values_array(self.name, "weights", weights, count, 1)
            if np.any(weights <= 0):
                raise InputError(f"{self.name}: field 'weights' must be positive")
            self.weights = weights[order]
        self.trim = _parse_trim(self.name, trim)

    @classmethod
    def canonical(cls, degree: int, points: ArrayLike, weights: ArrayLike | None = None,
                  **kwargs: Any) -> TriangularBezier:
        """A patch from control points already in canonical order."""
        return cls(degree, canonical_indices(degree), points, weights, **kwargs)

    @property
    def indices(self) -> Indices:
        return canonical_indices(self.degree)

    @property
    def count(self) -> int:
        return len(self.points)

    @property
    def dim(self) -> int:
        return self.points.shape[1]

    @property
    def rational(self) -> bool:
        return self.weights is not None and not np.allclose(self.weights, 1.0, rtol=0, atol=1e-15)

    def homogeneous(self) -> ControlPoints:
        """Control points as (w p, w), shape (M, dim + 1)."""
        w = np.ones(self.count) if self.weights is None else self.weights
        return np.concatenate([self.points * w[:, None], w[:, None]], axis=1)

    def control_point(self, i: int, j: int, k: int) -> Points:
        return self.points[canonical_positions((i, j, k), self.degree)]

    # -------------------------------------------------------- evaluation

    def derivatives(self, u: ArrayLike, v: ArrayLike, order: int = 1) -> Derivatives:
        """[k, l] = d^(k+l) a / du^k dv^l (w = 1 - u - v) for k + l <= order, at every (u, v)
        (any equal shapes): shape (order+1, order+1, *u.shape, dim). Rational patches take the
        quotient rule on the homogeneous derivatives (NURBS Book A4.4, bspline module)."""
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        if u.shape != v.shape:
            raise ValueError("u and v must have the same shape")
        flat_u, flat_v = u.ravel(), v.ravel()
        coeffs = self.homogeneous() if self.rational else self.points
        out = np.zeros((order + 1, order + 1, flat_u.size, self.dim))
        for lo in range(0, flat_u.size, SCATTER_CHUNK):
            sl = slice(lo, lo + SCATTER_CHUNK)
            ders = derivative_values(coeffs, self.degree, flat_u[sl], flat_v[sl], order)
            if self.rational:
                ders = rational_derivatives_2d(ders[..., :-1], ders[..., -1:], order)
            out[:, :, sl] = ders
        return out.reshape((order + 1, order + 1) + u.shape + (self.dim,))

    def evaluate(self, u: ArrayLike, v: ArrayLike) -> Points:
        return self.derivatives(u, v, 0)[0, 0]

    def normals(self, u: ArrayLike, v: ArrayLike) -> tuple[Points, Mask]:
        """Unit normals a_u x a_v / |a_u x a_v| and the mask where they stay undefined.

        Where a_u x a_v vanishes (a collapsed edge or corner) the normal is its limit along the
        ray from the centroid: N(p + h d) = h D_d N + O(h^2) with N = a_u x a_v, d = (1/3, 1/3)
        - (u, v), so the limit is D_d N = (d_u a_uu + d_v a_uv) x a_v + a_u x (d_u a_uv +
        d_v a_vv). This covers all three edges (on w = 0 neither a_u nor a_v need vanish).
        Undefined normals are (0, 0, 1), flagged True (as differential.unit_normals).
        """
        if self.dim != 3:
            raise ValueError(f"{self.name}: normals need 3D control points, not {self.dim}D")
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        ders = self.derivatives(u, v, 2)
        scale = np.sqrt(max(float(np.max(np.sum(ders[1, 0] ** 2, axis=-1), initial=0.0)),
                            float(np.max(np.sum(ders[0, 1] ** 2, axis=-1), initial=0.0)),
                            1e-300))
        normals, degenerate = differential.unit_normals(ders[:2, :2], scale=scale)
        if np.any(degenerate):
            d_u = (1.0 / 3.0 - u)[degenerate][:, None]
            d_v = (1.0 / 3.0 - v)[degenerate][:, None]
            su, sv, suu, suv, svv = (ders[k, ell][degenerate] for k, ell in
                                     ((1, 0), (0, 1), (2, 0), (1, 1), (0, 2)))
            limit = (differential.cross(d_u * suu + d_v * suv, sv)
                     + differential.cross(su, d_u * suv + d_v * svv))
            length = differential.norm(limit)
            defined = length > differential.DEGENERATE_SINE * scale * scale
            fixed = normals[degenerate]
            fixed[defined] = limit[defined] / length[defined][:, None]
            normals[degenerate] = fixed
            degenerate[degenerate] = ~defined
        return normals, degenerate

    # -------------------------------------------------------- trim

    def trim_values(self, u: ArrayLike, v: ArrayLike) -> Values:
        """Every trim polynomial at every (u, v): shape (len(trim), *u.shape). The Bernstein
        values are computed once per degree, for all the trims of that degree together."""
        u = np.asarray(u, dtype=float)
        out = np.empty((len(self.trim), u.size))
        degrees = [poly.degree for poly in self.trim]
        for degree in set(degrees):
            which = [k for k, d in enumerate(degrees) if d == degree]
            coeffs = np.column_stack([self.trim[k].coeffs for k in which])
            out[which] = (coeffs.T @ _bernstein_rows(degree, u, v))
        return out.reshape((len(self.trim),) + u.shape)

    def inside(self, u: ArrayLike, v: ArrayLike, tolerance: float = DOMAIN_TOLERANCE) -> Mask:
        """True where (u, v) is in the domain triangle and every trim polynomial is >= 0."""
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        mask = (u >= -tolerance) & (v >= -tolerance) & (1.0 - u - v >= -tolerance)
        if self.trim:
            mask &= np.all(self.trim_values(u, v) >= -tolerance, axis=0)
        return mask

    # -------------------------------------------------------- blossoming, subdivision, elevation

    def restrict(self, triangle: Array, name: str | None = None) -> TriangularBezier:
        """The patch over the triangle T0, T1, T2 (three (u, v) rows): b(s, t) = a(s T0 + t T1 +
        (1 - s - t) T2), control points by blossoming (`restrict_coefficients`). A counter-
        clockwise triangle keeps the orientation. meta['domain_triangle'] holds the triangle
        in the (u, v) of the original (unrestricted) patch."""
        triangle = np.asarray(triangle, dtype=float)
        if triangle.shape != (3, 2) or not np.all(np.isfinite(triangle)):
            raise InputError(f"{self.name}: a sub-triangle needs three finite (u, v) vertices")
        hom = restrict_coefficients(self.homogeneous(), self.degree, triangle)
        weights = hom[:, -1]
        if np.any(weights <= 0):
            raise InputError(f"{self.name}: the sub-triangle leaves the region where the "
                             f"weights stay positive")
        meta = dict(self.meta)
        meta["domain_triangle"] = _compose_triangle(self.meta.get("domain_triangle"), triangle)
        return TriangularBezier.canonical(
            self.degree, hom[:, :-1] / weights[:, None],
            weights if self.weights is not None else None,
            trim=[poly.restrict(triangle) for poly in self.trim],
            name=name or f"{self.name}/sub", meta=meta)

    def split_at(self, u: float, v: float) -> list[TriangularBezier]:
        """De Casteljau subdivision at an interior point P into (P, V, W), (U, P, W), (U, V, P),
        U = (1, 0), V = (0, 1), W = (0, 0): each keeps the orientation."""
        bary = _barycentric(u, v)
        if np.any(bary <= DOMAIN_TOLERANCE):
            raise InputError(f"{self.name}: split point ({u}, {v}) is not inside the triangle")
        return self._split((u, v), [0, 1, 2])

    def split_edge(self, u: float, v: float) -> list[TriangularBezier]:
        """Subdivision at a point E on an edge into the two triangles that replace one of that
        edge's end vertices by E (the opposite vertex joined to E)."""
        bary = _barycentric(u, v)
        on_edge = np.abs(bary) <= DOMAIN_TOLERANCE
        if on_edge.sum() != 1 or np.any(bary < -DOMAIN_TOLERANCE):
            raise InputError(f"{self.name}: split point ({u}, {v}) is not inside an edge")
        return self._split((u, v), np.flatnonzero(~on_edge))

    def _split(self, point, replaced):
        corners = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
        pieces = []
        for number, vertex in enumerate(replaced):
            triangle = corners.copy()
            triangle[vertex] = point
            pieces.append(self.restrict(triangle, name=f"{self.name}/{number}"))
        return pieces

    def elevate(self, times: int = 1) -> TriangularBezier:
        """The same patch in degree n + times (Farin's degree elevation on (w p, w))."""
        hom, degree, trim = self.homogeneous(), self.degree, self.trim
        for _ in range(times):
            hom = elevate_coefficients(hom, degree)
            degree += 1
        return TriangularBezier.canonical(
            degree, hom[:, :-1] / hom[:, -1:], hom[:, -1] if self.weights is not None else None,
            trim=trim, name=self.name, meta=self.meta)

    def tensor_patch(self) -> BSplineSurface:
        """The same patch as a degenerate tensor-product Bezier patch of degree (n, n) on
        [0, 1]^2, exactly: S(s, t) = a(s, (1 - s) t). With u = s, v = (1 - s) t, w = (1 - s)
        (1 - t), B^n_ijk(u, v, w) = B^n_i(s) B^(n-i)_j(t) (the collapsing map of Hu, "Conversion
        between triangular and rectangular Bezier patches", CAGD 18 (2001)), so row i of the
        net is p_{i, j, n-i-j}, j = 0..n-i, a degree n - i Bezier row in t, elevated to n (NURBS
        Book Eq. 5.36), on (w p, w) for a rational patch. The edge s = 1 is the point p_n00;
        S_s x S_t = (1 - s) a_u x a_v: the same normal elsewhere. Untrimmed patches only."""
        if self.trim:
            raise InputError(f"{self.name}: a trimmed triangular patch has no tensor form here "
                             "(its trim polynomials are not (u, v) curve loops)")
        n = self.degree
        net = _to_net(self.homogeneous(), n)
        rows = np.stack([elevation_matrix(n - i, n) @ net[i, :n - i + 1] for i in range(n + 1)])
        knots = np.r_[np.zeros(n + 1), np.ones(n + 1)]
        weights = rows[..., -1] if self.weights is not None else None
        return BSplineSurface((n, n), (knots, knots), rows[..., :-1] / rows[..., -1:], weights,
                              self.name, dict(self.meta))

    def __repr__(self):
        return (f"TriangularBezier({self.name!r}, degree={self.degree}, dim={self.dim}, "
                f"rational={self.rational}, trim={len(self.trim)})")


@lru_cache(maxsize=None)
def elevation_matrix(degree: int, target: int) -> Array:
    """E (target + 1, degree + 1): a Bezier row's control points elevated from `degree` to
    `target`, Q_l = sum_j C(degree, j) C(target - degree, l - j) / C(target, l) P_j (NURBS Book
    Eq. 5.36); read-only, once per pair."""
    out = np.array([[comb(degree, j) * comb(target - degree, row - j) / comb(target, row)
                     if 0 <= row - j <= target - degree else 0.0 for j in range(degree + 1)]
                    for row in range(target + 1)])
    out.flags.writeable = False
    return out


def _barycentric(u, v):
    return np.array([u, v, 1.0 - u - v], dtype=float)


def _compose_triangle(outer, triangle):
    """Vertices of `triangle` (in a sub-patch's (s, t)) in the original patch's (u, v)."""
    if outer is None:
        return np.asarray(triangle, dtype=float).tolist()
    outer = np.asarray(outer, dtype=float)
    bary = np.column_stack([triangle[:, 0], triangle[:, 1], 1.0 - triangle.sum(axis=1)])
    return (bary @ outer).tolist()


NORMAL_CHECK_STEPS = 16  # lattice steps an edge where a patch's normal must be defined


def check_normals(patch: TriangularBezier) -> None:
    """The rule of bspline.check_normals for a triangular patch, and one more: InputError,
    saying where, when its normal a_u x a_v is undefined at a lattice point inside it (all
    points at one place, collinear points: no surface), or turns back between neighbouring
    lattice points (a patch folded over itself, such as a planar one whose a_u x a_v changes
    sign: its offset would lie on both sides). Applied before any work."""
    s, t = lattice_points(NORMAL_CHECK_STEPS)
    normals, undefined = patch.normals(s, t)
    inside = patch.inside(s, t)
    if np.any(undefined & inside):
        k = np.flatnonzero(undefined & inside)[0]
        raise InputError(f"{patch.name}: the surface normal is undefined at (u, v) = "
                         f"({s[k]:.4g}, {t[k]:.4g}) ({int(np.sum(undefined & inside))} of "
                         f"{int(inside.sum())} samples): a degenerate patch has no offset")
    n = NORMAL_CHECK_STEPS
    i, j = np.rint(s * n).astype(int), np.rint(t * n).astype(int)
    index = np.full((n + 1, n + 1), -1)
    index[i, j] = np.arange(len(s))
    pairs = []  # the lattice's edges: neighbours along s, along t and along s + t = const
    for di, dj in ((1, 0), (0, 1), (-1, 1)):
        a, b = i + di, j + dj
        ok = (a >= 0) & (b >= 0) & (a + b <= n)
        pairs.append(np.column_stack([np.flatnonzero(ok), index[a[ok], b[ok]]]))
    pairs = np.concatenate(pairs)
    pairs = pairs[inside[pairs[:, 0]] & inside[pairs[:, 1]]]
    turned = np.einsum("ij,ij->i", normals[pairs[:, 0]], normals[pairs[:, 1]]) < 0
    if np.any(turned):
        a, b = pairs[np.flatnonzero(turned)[0]]
        raise InputError(f"{patch.name}: the patch folds over itself (its normal a_u x a_v "
                         f"turns back between (u, v) = ({s[a]:.4g}, {t[a]:.4g}) and "
                         f"({s[b]:.4g}, {t[b]:.4g})): a folded patch has no offset; split it "
                         f"where it folds")


def lattice_points(steps: int) -> tuple[Parameters, Parameters]:
    """(s, t) of the barycentric lattice with `steps` steps per edge, edges included."""
    i, j = np.indices((steps + 1, steps + 1))
    keep = i + j <= steps
    return i[keep] / steps, j[keep] / steps
