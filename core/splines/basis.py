"""Knot spans and B-spline basis functions with derivatives, vectorised over parameters.

The loops below run over the degree (a handful of steps), never over the parameters:
every array operation works on all parameters at once.
"""
from __future__ import annotations

import numpy as np

from .types import Array, ArrayLike, Indices, Parameters


def domain(knots: ArrayLike, degree: int) -> tuple[float, float]:
    """The valid parameter interval [knots[p], knots[n]] of a spline with n control points."""
    knots = np.asarray(knots, dtype=float)
    n = len(knots) - degree - 1
    return float(knots[degree]), float(knots[n])


def find_spans(knots: ArrayLike, degree: int, t: ArrayLike) -> Indices:
    """Index i of the non-empty knot span [knots[i], knots[i+1]) holding each t (NURBS Book A2.1).

    Parameters at or beyond the domain ends are clamped into the first / last non-empty span,
    so the right end of the domain evaluates from the left.
    """
    knots = np.asarray(knots, dtype=float)
    t = np.asarray(t, dtype=float)
    n = len(knots) - degree - 1
    nonempty = np.flatnonzero(knots[degree:n] < knots[degree + 1:n + 1]) + degree
    if len(nonempty) == 0:
        raise ValueError("knot vector has an empty domain")
    spans = np.searchsorted(knots, t, side="right") - 1
    return np.clip(spans, nonempty[0], nonempty[-1])


def basis_functions(knots: ArrayLike, degree: int, t: ArrayLike, nderiv: int = 0,
                    spans: Indices | None = None) -> tuple[Array, Indices]:
    """Non-zero basis functions and their derivatives at every t (NURBS Book A2.2 and A2.3).

    Returns (ders, spans): ders has shape (nderiv + 1, len(t), degree + 1), ders[k, j, r] being
    the k-th derivative of N_{spans[j] - degree + r, degree} at t[j].
    """
    knots = np.asarray(knots, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    p = degree
    if spans is None:
        spans = find_spans(knots, p, t)
    m = len(t)
    # ndu[a, b] is the book's ndu[a][b] (basis values above the diagonal, knot differences
    # below), each entry an array over all parameters: contiguous rows keep this fast
    ndu = np.empty((p + 1, p + 1, m))
    ndu[0, 0] = 1.0
    left = np.empty((p + 1, m))
    right = np.empty((p + 1, m))
    for j in range(1, p + 1):
        left[j] = t - knots[spans + 1 - j]
        right[j] = knots[spans + j] - t
        saved = 0.0
        for r in range(j):
            ndu[j, r] = right[r + 1] + left[j - r]
            temp = ndu[r, j - 1] / ndu[j, r]  # > 0 on a non-empty span
            ndu[r, j] = saved + right[r + 1] * temp
            saved = left[j - r] * temp
        ndu[j, j] = saved
    ders = np.zeros((nderiv + 1, p + 1, m))  # derivatives above the degree stay 0
    ders[0] = ndu[:, p]
    a = np.zeros((2, p + 1, m))  # A2.3's two alternating coefficient rows, reused for every r
    for r in range(p + 1):
        _derivative_row(ndu, p, r, min(nderiv, p), ders, a)
    factor = float(p)
    for k in range(1, min(nderiv, p) + 1):
        ders[k] *= factor
        factor *= p - k
    return ders.transpose(0, 2, 1), spans


def _derivative_row(ndu, p, r, nd, ders, a):
    """Derivatives of basis function r (NURBS Book A2.3, second part), written into ders[:, r]."""
    s1, s2 = 0, 1
    a[0, 0] = 1.0
    for k in range(1, nd + 1):
        d = 0.0
        rk, pk = r - k, p - k
        if r >= k:
            a[s2, 0] = _safe_divide(a[s1, 0], ndu[pk + 1, rk])
            d = a[s2, 0] * ndu[rk, pk]
        j1 = 1 if rk >= -1 else -rk
        j2 = k - 1 if r - 1 <= pk else p - r
        for j in range(j1, j2 + 1):
            a[s2, j] = _safe_divide(a[s1, j] - a[s1, j - 1], ndu[pk + 1, rk + j])
            d = d + a[s2, j] * ndu[rk + j, pk]
        if r <= pk:
            a[s2, k] = _safe_divide(-a[s1, k - 1], ndu[pk + 1, r])
            d = d + a[s2, k] * ndu[r, pk]
        ders[k, r] = d
        s1, s2 = s2, s1


def basis_matrix(knots: ArrayLike, degree: int, t: ArrayLike, nderiv: int = 0) -> Array:
    """Dense basis matrices: shape (nderiv + 1, len(t), n), entry [k, j, i] = N_i^(k)(t[j])."""
    knots = np.asarray(knots, dtype=float)
    n = len(knots) - degree - 1
    ders, spans = basis_functions(knots, degree, t, nderiv)
    m = ders.shape[1]
    out = np.zeros((nderiv + 1, m, n))
    cols = spans[:, None] - degree + np.arange(degree + 1)[None, :]
    rows = np.broadcast_to(np.arange(m)[:, None], cols.shape)
    out[:, rows, cols] = ders
    return out


def greville(knots: ArrayLike, degree: int) -> Parameters:
    """Greville abscissae (node parameters): averages of degree consecutive inner knots."""
    knots = np.asarray(knots, dtype=float)
    n = len(knots) - degree - 1
    if degree == 0:
        return 0.5 * (knots[:n] + knots[1:n + 1])
    windows = np.lib.stride_tricks.sliding_window_view(knots[1:n + degree], degree)
    return windows.mean(axis=1)


def _safe_divide(a, b):
    """a / b with 0 where b == 0 (the 0/0 := 0 convention of Cox-de Boor)."""
    zero = b == 0
    if not zero.any():
        return a / b
    return np.where(zero, 0.0, a / np.where(zero, 1.0, b))
