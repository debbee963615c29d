"""Exact algebra of polynomials in Bernstein form over the unit triangle: products (cached
plans), division by the barycentric w = 1 - s - t, quadratic forms x^T M x of polynomial
vectors, evaluation, and the fixed lattices on which trims are tested.
Paper: Bastl et al., Sec. 2-4 (the exact Bernstein algebra every step uses).
Notes: docs/methods/bastl.md.
"""
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from ...splines.triangular import (TrimPolynomial, _bernstein_rows, bernstein_values,
                                   canonical_indices, canonical_positions, lattice_points,
                                   multinomials)
from ...splines.types import Array, ArrayLike, Matrix

IDENTITY_TRIANGLE = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
_PRODUCT_CACHE = {}


def _product_plan(m, n):
    """Positions and factors of B^m_I B^n_J = C(m,I) C(n,J) / C(m+n, I+J) B^(m+n)_(I+J),
    the pairs (I, J) grouped by I + J (stable: within a group in the order of I, then J) with
    the first pair of each group (np.add.reduceat sums each group in that order)."""
    if (m, n) not in _PRODUCT_CACHE:
        im, jn = canonical_indices(m), canonical_indices(n)
        a, b = np.meshgrid(np.arange(len(im)), np.arange(len(jn)), indexing="ij")
        a, b = a.ravel(), b.ravel()
        pos = canonical_positions(im[a] + jn[b], m + n)
        factor = (multinomials(m)[a] * multinomials(n)[b] / multinomials(m + n)[pos])
        order = np.argsort(pos, kind="stable")
        starts = np.searchsorted(pos[order], np.arange(len(canonical_indices(m + n))))
        _PRODUCT_CACHE[(m, n)] = (a[order], b[order], factor[order], starts)
    return _PRODUCT_CACHE[(m, n)]


def bernstein_multiply(p: ArrayLike, m: int, q: ArrayLike, n: int) -> Array:
    """Bernstein coefficients (degree m + n) of the product of two bivariate Bernstein
    polynomials of degrees m and n; trailing dimensions broadcast (scalar x vector)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    a, b, factor, starts = _product_plan(m, n)
    pa, qb = p[a], q[b]
    if pa.ndim < qb.ndim:
        pa = pa.reshape(pa.shape + (1,) * (qb.ndim - pa.ndim))
    elif qb.ndim < pa.ndim:
        qb = qb.reshape(qb.shape + (1,) * (pa.ndim - qb.ndim))
    terms = pa * qb * factor.reshape((-1,) + (1,) * (pa.ndim - 1))
    return np.add.reduceat(terms, starts, axis=0)


def divide_by_w(p: Array, degree: int) -> tuple[Array, float]:
    """p / (1 - s - t) for a polynomial p vanishing on s + t = 1: since
    w B^(n-1)_ijk = (k + 1)/n B^n_(i,j,k+1), q_ijk = n/(k + 1) p_(i,j,k+1). Returns q and the
    relative size of the dropped coefficients p_ij0 (0 when the division is exact)."""
    idx = canonical_indices(degree - 1)
    shifted = idx + np.array([0, 0, 1])
    q = p[canonical_positions(shifted, degree)] * (degree / (idx[:, 2] + 1.0)).reshape(
        (-1,) + (1,) * (p.ndim - 1))
    edge = canonical_indices(degree)[:, 2] == 0
    residue = float(np.max(np.abs(p[edge]))) / max(float(np.max(np.abs(p))), 1e-300)
    return q, residue


def quadratic_form(x: Array, degree: int, matrix: Matrix) -> Array:
    """x^T M x for a vector polynomial x (Bernstein, (K, ..., 3)): degree 2 * degree,
    (K', ...)."""
    sym = 0.5 * (matrix + matrix.T)
    out = np.zeros((len(canonical_indices(2 * degree)),) + x.shape[1:-1])
    for i in range(3):
        for j in range(i, 3):
            weight = sym[i, j] * (1.0 if i == j else 2.0)
            if weight != 0.0:
                out = out + weight * bernstein_multiply(x[..., i], degree, x[..., j], degree)
    return out


def st_swapped(coeffs: Array, degree: int) -> Array:
    """The Bernstein coefficients (K, ...) of the polynomial with s and t exchanged:
    coefficient (i, j, k) <- (j, i, k)."""
    return coeffs[canonical_positions(canonical_indices(degree)[:, [1, 0, 2]], degree)]


def evaluate_bernstein(coeffs: Array, degree: int, s: ArrayLike, t: ArrayLike) -> Array:
    """The Bernstein polynomial of the given degree with coefficients (K, ...) at the points
    (s, t): shape s.shape + the coefficients' trailing shape."""
    s = np.asarray(s, dtype=float)
    return (bernstein_values(degree, s.ravel(), np.asarray(t, float).ravel()) @ coeffs).reshape(
        s.shape + np.shape(coeffs)[1:])


def trim_values(trims: Sequence[TrimPolynomial], s: ArrayLike, t: ArrayLike) -> list[Array]:
    """Each trim polynomial's values at the points (s, t) (TrimPolynomial.values), the
    Bernstein matrix there computed once per degree."""
    rows = {}
    out = []
    for g in trims:
        if g.degree not in rows:
            rows[g.degree] = bernstein_values(g.degree, s, t)
        out.append(rows[g.degree] @ g.coeffs)
    return out


def _fixed_points(kind, steps):
    """The fixed sample sets of the checks: 'lattice' (lattice_points), 'centroids'
    (_lattice), 'both' (the two, _has_area), 'edge' (s + t = 1 at steps + 1 points)."""
    if kind == "lattice":
        return lattice_points(steps)
    if kind == "centroids":
        return _lattice(steps)
    if kind == "both":
        (s, t), (cs, ct) = lattice_points(steps), _lattice(steps)
        return np.concatenate([s, cs]), np.concatenate([t, ct])
    p = np.linspace(0.0, 1.0, steps + 1)
    return p, 1 - p


@lru_cache(maxsize=None)
def _fixed_rows(degree, kind, steps):
    """_bernstein_rows(degree) on _fixed_points(kind, steps), computed once (read-only)."""
    rows = _bernstein_rows(degree, *_fixed_points(kind, steps))
    rows.flags.writeable = False
    return rows


def _fixed_values(coeffs, degree, kind, steps):
    """evaluate_bernstein on _fixed_points(kind, steps), with the cached Bernstein values."""
    return _fixed_rows(degree, kind, steps).T @ coeffs


def _trims_hold(trims, kind, steps):
    """Where every trim polynomial is >= 0 on _fixed_points(kind, steps)."""
    inside = np.ones(len(_fixed_points(kind, steps)[0]), bool)
    for g in trims:
        inside &= _fixed_values(g.coeffs, g.degree, kind, steps) >= 0
    return inside


@lru_cache(maxsize=None)
def _lattice(resolution):
    """Centroids of the resolution^2 sub-triangles of the unit triangle (equal areas); once
    per resolution (read-only arrays)."""
    i, j = np.indices((resolution, resolution))
    up = i + j < resolution
    s_up, t_up = (i[up] + 1 / 3) / resolution, (j[up] + 1 / 3) / resolution
    down = i + j < resolution - 1
    s_dn, t_dn = (i[down] + 2 / 3) / resolution, (j[down] + 2 / 3) / resolution
    s, t = np.concatenate([s_up, s_dn]), np.concatenate([t_up, t_dn])
    s.flags.writeable = t.flags.writeable = False
    return s, t
