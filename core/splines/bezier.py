"""Bezier curves and tensor-product patches given by their control points.

Convention: the Bernstein axis (axes, for a patch) comes FIRST, any trailing shape follows, so
homogeneous points (x, y, z, w), scalar coefficients or whole batches of pieces all work.
A curve of degree p is an array (p + 1, ...); a patch of degree (p, q) is (p + 1, q + 1, ...).
Loops run over the degree only; every step works on all parameters and trailing entries at once.
"""
from __future__ import annotations

from math import comb

import numpy as np

from .types import ArrayLike, ControlPoints, Matrix, Points


def _de_casteljau(points, t):
    """Points of a batch of curves, one parameter each: points (m, p + 1, ...), t (m,) -> (m, ...).

    De Casteljau's algorithm (NURBS Book A1.5), repeated linear interpolation.
    """
    t = t.reshape((-1,) + (1,) * (points.ndim - 1))
    for _ in range(points.shape[1] - 1):
        points = (1.0 - t) * points[:, :-1] + t * points[:, 1:]
    return points[:, 0]


def evaluate(points: ArrayLike, t: ArrayLike) -> Points:
    """Points of the Bezier curve at every t: points (p + 1, ...), t (m,) -> (m, ...)."""
    points = np.asarray(points, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    return _de_casteljau(np.broadcast_to(points, (len(t),) + points.shape), t)


def evaluate_patch(points: ArrayLike, u: ArrayLike, v: ArrayLike, grid: bool = False) -> Points:
    """Points of the patch at (u[i], v[i]) -> (m, ...), or on the grid u x v -> (mu, mv, ...).

    Tensor-product de Casteljau: along u for every column, then along v.
    """
    points = np.asarray(points, dtype=float)
    u = np.atleast_1d(np.asarray(u, dtype=float))
    v = np.atleast_1d(np.asarray(v, dtype=float))
    columns = evaluate(points, u)  # (mu, q + 1, ...)
    if grid:
        return np.moveaxis(evaluate(np.moveaxis(columns, 1, 0), v), 0, 1)
    if u.shape != v.shape:
        raise ValueError("u and v must have the same length")
    return _de_casteljau(columns, v)


def split(points: ArrayLike, t: float) -> tuple[ControlPoints, ControlPoints]:
    """Subdivide the curve at t into the two curves on [0, t] and [t, 1] (de Casteljau, A1.5).

    The left curve takes the first point of every level of the triangle, the right one the last.
    """
    points = np.asarray(points, dtype=float)
    left, right = [points[0]], [points[-1]]
    level = points
    for _ in range(len(points) - 1):
        level = (1.0 - t) * level[:-1] + t * level[1:]
        left.append(level[0])
        right.append(level[-1])
    return np.stack(left), np.stack(right[::-1])


def split_patch(points: ArrayLike, t: float,
                direction: int = 0) -> tuple[ControlPoints, ControlPoints]:
    """Subdivide a patch at u = t (direction 0) or v = t (direction 1) into two patches."""
    points = np.asarray(points, dtype=float)
    left, right = split(np.moveaxis(points, direction, 0), t)
    return np.moveaxis(left, 0, direction), np.moveaxis(right, 0, direction)


def elevation_matrix(degree: int, times: int = 1) -> Matrix:
    """E with (degree + times + 1, degree + 1) such that E @ P elevates a Bezier curve.

    NURBS Book Eq. 5.36: Q_i = sum_j C(p, j) C(t, i - j) / C(p + t, i) P_j.
    """
    p, t = degree, times
    out = np.zeros((p + t + 1, p + 1))
    for i in range(p + t + 1):
        for j in range(max(0, i - t), min(p, i) + 1):
            out[i, j] = comb(p, j) * comb(t, i - j) / comb(p + t, i)
    return out


def elevate(points: ArrayLike, times: int = 1) -> ControlPoints:
    """The same Bezier curve with its degree raised by `times` (Eq. 5.36), Bernstein axis first."""
    points = np.asarray(points, dtype=float)
    return np.tensordot(elevation_matrix(len(points) - 1, times), points, axes=(1, 0))


def _binomials(degree):
    return np.array([comb(degree, i) for i in range(degree + 1)], dtype=float)


def _scale_axes(coeffs, naxes, degrees, power):
    for axis in range(naxes):
        shape = [1] * coeffs.ndim
        shape[axis] = degrees[axis] + 1
        coeffs = coeffs * _binomials(degrees[axis]).reshape(shape) ** power
    return coeffs


def product(a: ArrayLike, b: ArrayLike, naxes: int = 1) -> ControlPoints:
    """Bernstein coefficients of the product of two Bezier curves (naxes=1) or patches (2).

    a: (p + 1, ..., trailing), b: (q + 1, ..., trailing); trailing shapes broadcast, so a batch
    of pieces or a scalar times a vector works. Bernstein product formula (Farouki & Rajan):
    C_k = sum_{i + j = k} C(p, i) C(q, j) / C(p + q, k) a_i b_j, per Bernstein axis.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    pa = [n - 1 for n in a.shape[:naxes]]
    pb = [n - 1 for n in b.shape[:naxes]]
    degrees = [x + y for x, y in zip(pa, pb)]
    scaled_a = _scale_axes(a, naxes, pa, 1)
    scaled_b = _scale_axes(b, naxes, pb, 1)
    trailing = np.broadcast_shapes(a.shape[naxes:], b.shape[naxes:])
    out = np.zeros(tuple(d + 1 for d in degrees) + trailing)
    for index in np.ndindex(*a.shape[:naxes]):
        window = tuple(slice(i, i + n + 1) for i, n in zip(index, pb))
        out[window] += scaled_a[index] * scaled_b
    return _scale_axes(out, naxes, degrees, -1)


def bernstein_to_power(degree: int) -> Matrix:
    """M with c = M @ b: power coefficients c_k (of t^k) of the Bernstein coefficients b.

    B_i^p(t) = sum_k (-1)^(k - i) C(p, k) C(k, i) t^k (NURBS Book Eq. 1.8 expanded).
    """
    p = degree
    out = np.zeros((p + 1, p + 1))
    for k in range(p + 1):
        for i in range(k + 1):
            out[k, i] = (-1) ** (k - i) * comb(p, k) * comb(k, i)
    return out


def power_to_bernstein(degree: int) -> Matrix:
    """The inverse of bernstein_to_power: b_i = sum_{k <= i} C(i, k) / C(p, k) c_k."""
    p = degree
    out = np.zeros((p + 1, p + 1))
    for i in range(p + 1):
        for k in range(i + 1):
            out[i, k] = comb(i, k) / comb(p, k)
    return out
