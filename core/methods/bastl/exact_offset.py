"""Exact rational offsets of quadratic triangular Bezier patches (Bastl, Juettler, Kosinka,
Lavicka: "Computing exact rational offsets of quadratic triangular Bezier surface patches",
Sections 2-4), and of any surface through its C1 quadratic spline (Section 5, the
`quadratic_spline` module).

The offset of a non-developable quadratic patch a(u, v) is the convolution (37)
    c(s, t) = a(u_b(s, t), v_b(s, t)) + d b(s, t)
with a rational quadratic patch b on the unit sphere covering the Gauss image and the rational
reparameterisation (36) u_b = b^T D^u b / b^T D b, v_b = b^T D^v b / b^T D b (Eqs. 20-23), all
computed exactly as polynomials in Bernstein form over the (s, t) triangle: a rational
triangular Bezier patch of degree 10 (8 when the covering patch has its edge s + t = 1 at a
parabolic normal, after the common factor (s + t - 1)^2 is divided out). The exact domain is
trimmed by the normal cones (38): g_i(s, t) = f_i(b(s, t)) >= 0 (39).

Steps (one function each): power form (Eq. 4) -> parabolic polynomial (numerator of (8)) and
its lines -> Algorithm 1 (subdivide along the lines crossing the domain) -> Algorithm 2 (cover
the Gauss image: a small triangle around its stereographic image (33)-(35), or an angle with
the pole at the parabolic normal) -> Algorithm 3 (convolution and trim) -> pieces with positive
weights (the patch class needs them; the (s, t) triangle is subdivided where the denominator's
Bernstein coefficients are not all positive).

Enclosing triangle (the paper leaves it open): among the supporting lines of the sampled
projected Gauss image at 72 normal directions, the triple that bounds the smallest triangle,
refined by a local search on the three directions (minimal-area circumscribed triangle up to
the direction search), then widened to contain 2048 samples per edge with a margin of 1e-6
of the image's size.
Enclosing angle: rays just outside the range of asymptotic directions of the image (the images
under dN of the directions transverse to the parabolic line), the vertex from the samples'
oblique coordinates; among 25 margin pairs and the paper's shared-vertex angle, one on which
b^T D b keeps its sign, then the smallest spherical area. A sub-triangle that touches a
parabolic line only at a corner gets an angle cover too (its image has a cusp at the pole).
Every cover is checked on samples of its sub-patch; failing covers, or weights that cannot be
made positive near the trim, make the sub-patch offset as part of a larger patch with an edge
on a nearby parabolic line (Case 2 then applies), then split in four.

Beyond the paper: where its cone trims (39) fail (a cone nearly a plane pair), the exact
base-point trims (base_trims: the point (36) inside the triangle, its normal +b); parabolic
cylinders (Remark 7 leaves them out) and the wedges at a collapsed pole of a spline (patches
whose normal depends on one affine parameter) through the rational unit normal of their
profile parabola, and the triangles with a singular corner at a pole (exact_poles).

Numerics beyond the paper (Blender's torus at its tolerance's grid, 16 x 20): sub-patches carry
their power form composed from the patch's (compose_power_form; Eq. 4 on a small
sub-triangle's rounded control points loses digits); the stereographic image (34) without
the cancellation of 1 - x.z near the pole; angle vertices with a margin for that rounding over
the opening's sine; far angle vertices with balanced rays first, kept where the convolution
(37) holds at samples (_convolution_holds); base-point trims with a slack of 1e-10 of the
patch (trim_slack), and instead of the cones (38) on thin or tiny sub-triangles.
"""
import math
import time
from functools import lru_cache

import numpy as np

from .. import fitting
from ...splines.differential import cross
from ...errors import InputError
from ...splines.triangular import (TriangularBezier, TrimPolynomial, _bernstein_rows,
                                   bernstein_values, canonical_indices, canonical_positions,
                                   derivative_values, lattice_points, multinomials, QUARTERS,
                                   quarter_matrices, restrict_coefficients)

LINE_TOLERANCE = 1e-7       # |line(u, v)| below this (unit normal form) counts as on the line
PLANAR_TOLERANCE = 1e-12    # relative deviation from a plane for a planar patch
DEVELOPABLE_TOLERANCE = 1e-10  # relative size of the parabolic polynomial of a developable patch
BOUNDARY_SAMPLES = 96       # samples per patch edge for the Gauss image's outline
DENSE_SAMPLES = 2048        # samples per edge that the cover must contain (with a margin)
COVER_MARGIN = 1e-6         # margin around the samples, relative to the image's size
DIRECTIONS = 72             # support directions for the minimal enclosing triangle
MAX_SPLITS = 4              # patch subdivisions when the Gauss image is too large
MAX_PIECE_DEPTH = 3         # (s, t) subdivisions for positive weights (then the patch is split)
SINGULAR_LATTICE = 40      # lattice of the search for a singular point (_singular_point)
AREA_RESOLUTION = 80        # lattice steps for spherical areas
TRIM_RESOLUTION = 200       # lattice steps for the triangle around D_c (_trimmed_pieces)
TRIM_MARGIN = 3             # its margin, in lattice steps
AREA_STEPS = 64             # lattice of the test that a piece's trim has area (_has_area)
CYLINDER_DEGREE = 6         # a one-parameter normal's offset (exact_poles.one_parameter_offset)
POLE_EDGE_RATIO = 1e-6      # smallest |Q| on an angle cover's pole edge, relative to its max
THIN_ASPECT = 1e-2          # a sub-triangle thinner than this: base-point trims, no cones
NEEDLE_ASPECT = 1e-4        # a sub-triangle thinner than this (_aspect) is not split
SLIVER_AREA = 1e-12         # sub-triangles of Algorithm 1 below this share of the area: left out
BALANCE_FROM = 4.0          # angle vertices this far: balanced rays first (_rescaled)
BASE_TRIM_SLACK = 1e-10     # base-point trims' reach beyond their triangle (trim_slack)
EXTENSION_AREA = 4.0        # largest area ratio of a triangle extended to a parabolic line
EXTENSION_STRETCH = (8.0, 3.0)  # heights of a triangle stretched from its parabolic edge
IDENTITY_TRIANGLE = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])


# ================================================================ Bernstein algebra (exact)

_PRODUCT_CACHE = {}


def _product_plan(m, n):
    """Positions and factors of B^m_I B^n_J = C(m,I) C(n,J) / C(m+n, I+J) B^(m+n)_(I+J)."""
    if (m, n) not in _PRODUCT_CACHE:
        im, jn = canonical_indices(m), canonical_indices(n)
        a, b = np.meshgrid(np.arange(len(im)), np.arange(len(jn)), indexing="ij")
        a, b = a.ravel(), b.ravel()
        total = im[a] + jn[b]
        factor = (multinomials(m)[a] * multinomials(n)[b]
                  / multinomials(m + n)[canonical_positions(total, m + n)])
        _PRODUCT_CACHE[(m, n)] = (a, b, canonical_positions(total, m + n), factor)
    return _PRODUCT_CACHE[(m, n)]


def bernstein_multiply(p, m, q, n):
    """Bernstein coefficients (degree m + n) of the product of two bivariate Bernstein
    polynomials of degrees m and n; trailing dimensions broadcast (scalar x vector)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    a, b, pos, factor = _product_plan(m, n)
    pa, qb = p[a], q[b]
    while pa.ndim < qb.ndim:
        pa = pa[..., None]
    while qb.ndim < pa.ndim:
        qb = qb[..., None]
    terms = pa * qb * factor.reshape((-1,) + (1,) * (max(pa.ndim, qb.ndim) - 1))
    out = np.zeros((len(canonical_indices(m + n)),) + terms.shape[1:])
    np.add.at(out, pos, terms)
    return out


def divide_by_w(p, degree):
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


def quadratic_form(x, degree, matrix):
    """x^T M x for a vector polynomial x (Bernstein, (K, 3)): degree 2 * degree."""
    sym = 0.5 * (matrix + matrix.T)
    out = 0.0
    for i in range(3):
        for j in range(i, 3):
            weight = sym[i, j] * (1.0 if i == j else 2.0)
            if weight != 0.0:
                out = out + weight * bernstein_multiply(x[:, i], degree, x[:, j], degree)
    if np.isscalar(out):
        out = np.zeros(len(canonical_indices(2 * degree)))
    return out


def evaluate_bernstein(coeffs, degree, s, t):
    s = np.asarray(s, dtype=float)
    return (bernstein_values(degree, s.ravel(), np.asarray(t, float).ravel()) @ coeffs).reshape(
        s.shape + np.shape(coeffs)[1:])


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


# ================================================================ power form, D matrices

def power_coefficients(patch):
    """a20, a11, a02, a10, a01, a00 of a(u, v) (Bastl Eq. 3) from the control points (Eq. 4);
    for a sub-patch made by _restricted, the parent's composed with the affine map (stored
    with the control points it belongs to)."""
    stored = patch.meta.get("_power_form")
    if stored is not None and np.array_equal(stored[0], patch.points):
        return dict(stored[1])
    p = {tuple(i): patch.points[n] for n, i in enumerate(patch.indices)}
    return {"20": p[2, 0, 0] - 2 * p[1, 0, 1] + p[0, 0, 2],
            "11": 2 * p[0, 0, 2] + 2 * p[1, 1, 0] - 2 * p[1, 0, 1] - 2 * p[0, 1, 1],
            "02": p[0, 0, 2] - 2 * p[0, 1, 1] + p[0, 2, 0],
            "10": 2 * p[1, 0, 1] - 2 * p[0, 0, 2],
            "01": 2 * p[0, 1, 1] - 2 * p[0, 0, 2],
            "00": p[0, 0, 2]}


def compose_power_form(a, triangle):
    """Power form (Eq. 3) of b(s, t) = a(s T0 + t T1 + (1 - s - t) T2) from a's: the chain
    rule on the coefficients, no differences of control points. A sub-patch's own control
    points are its values rounded at the size of the patch's coordinates, and Eq. 4's second
    differences of a sub-triangle of width h lose about -2 log10(h) digits of a20, a11, a02
    (Blender's torus at 16 x 20, triangle 158: a corner sub-triangle of width 0.0014 next to a
    parabolic line, its base map (36) shifted by 6e-10 of the parameters, its corner
    uncovered); composed, every coefficient keeps its relative precision."""
    tri = np.asarray(triangle, float)
    c, e = tri[2]
    p, r = tri[0] - tri[2]
    q, w = tri[1] - tri[2]
    a20, a11, a02, a10, a01, a00 = (np.asarray(a[k], float)
                                    for k in ("20", "11", "02", "10", "01", "00"))
    au = 2 * a20 * c + a11 * e + a10       # a_u, a_v at T2
    av = a11 * c + 2 * a02 * e + a01
    return {"20": a20 * p * p + a11 * p * r + a02 * r * r,
            "11": 2 * a20 * p * q + a11 * (p * w + q * r) + 2 * a02 * r * w,
            "02": a20 * q * q + a11 * q * w + a02 * w * w,
            "10": au * p + av * r,
            "01": au * q + av * w,
            "00": a20 * c * c + a11 * c * e + a02 * e * e + a10 * c + a01 * e + a00}


def _restricted(patch, triangle, name=None):
    """patch.restrict(triangle) carrying its power form composed from the patch's
    (compose_power_form), which power_coefficients then reads."""
    sub = patch.restrict(triangle, name=name)
    sub.meta["_power_form"] = (sub.points.copy(),
                               compose_power_form(power_coefficients(patch), triangle))
    return sub


def d_matrices(a):
    """D, D^u, D^v (Bastl Eqs. 20-21): d_ij = |2a20_i a11_i; a11_j 2a02_j|,
    d^u_ij = |a11_i a10_i; 2a02_j a01_j|, d^v_ij = |a10_i 2a20_i; a01_j a11_j|."""
    a20, a11, a02, a10, a01 = (a[k] for k in ("20", "11", "02", "10", "01"))
    d = np.outer(2 * a20, 2 * a02) - np.outer(a11, a11)
    du = np.outer(a11, a01) - np.outer(a10, 2 * a02)
    dv = np.outer(a10, a11) - np.outer(2 * a20, a01)
    return d, du, dv


def reparameterisation(a, normal):
    """(u, v) of the point with normal `normal` (Bastl Eq. 23); rows of `normal` (N, 3)."""
    d, du, dv = d_matrices(a)
    n = np.atleast_2d(normal)
    den = np.einsum("ni,ij,nj->n", n, d, n)
    return (np.einsum("ni,ij,nj->n", n, du, n) / den, np.einsum("ni,ij,nj->n", n, dv, n) / den)


def _pmul(p, q):
    """Product of two power-form polynomials p[a, b] u^a v^b (any trailing shape)."""
    size = p.shape[0] + q.shape[0] - 1
    out = np.zeros((size, size) + np.broadcast_shapes(p.shape[2:], q.shape[2:]))
    for i, j in zip(*np.nonzero(np.any(p.reshape(p.shape[:2] + (-1,)) != 0, axis=-1))):
        out[i:i + q.shape[0], j:j + q.shape[1]] += p[i, j] * q
    return out


def normal_power_form(a):
    """m = a_u x a_v (Eq. 5) in power form: n[i, j] the coefficient of u^i v^j (3, 3, 3)."""
    au, av = np.zeros((2, 2, 3)), np.zeros((2, 2, 3))
    au[1, 0], au[0, 1], au[0, 0] = 2 * a["20"], a["11"], a["10"]
    av[1, 0], av[0, 1], av[0, 0] = a["11"], 2 * a["02"], a["01"]
    n = np.zeros((3, 3, 3))
    for i, j in ((0, 0), (1, 0), (0, 1)):
        for k, ell in ((0, 0), (1, 0), (0, 1)):
            n[i + k, j + ell] += cross(au[i, j], av[k, ell])
    return n


def parabolic_polynomial(a):
    """Numerator of (8), (n . a_uu)(n . a_vv) - (n . a_uv)^2 with n = a_u x a_v (Eqs. 5, 27),
    in power form P[i, j] u^i v^j: degree <= 3 (the quartic terms cancel). Normalised to
    max |coefficient| = 1 (zero if the patch is developable)."""
    n = normal_power_form(a)
    alpha, beta, gamma = n @ (2 * a["20"]), n @ a["11"], n @ (2 * a["02"])
    poly = _pmul(alpha, gamma) - _pmul(beta, beta)
    scale = (np.linalg.norm(n.reshape(-1, 3), axis=1).max() ** 2
             * max(np.linalg.norm(2 * a["20"]), np.linalg.norm(a["11"]),
                   np.linalg.norm(2 * a["02"])) ** 2)
    big = np.max(np.abs(poly))
    if scale == 0 or big <= DEVELOPABLE_TOLERANCE * scale:
        return np.zeros((4, 4))
    poly = poly / big
    i, j = np.indices(poly.shape)
    poly[i + j > 3] = 0.0  # the quartic part cancels (Section 2.2); drop its rounding
    return poly[:4, :4]


def _compose_linear(poly, map_u, map_v):
    """poly(u, v) with u = map_u . (x, y, 1), v = map_v . (x, y, 1), in power form in (x, y)."""
    def linear(c):
        out = np.zeros((2, 2))
        out[1, 0], out[0, 1], out[0, 0] = c
        return out
    lu, lv = linear(map_u), linear(map_v)
    size = poly.shape[0]
    pu, pv = [np.ones((1, 1))], [np.ones((1, 1))]
    for _ in range(size):  # the powers of the two linear forms (size <= 4)
        pu.append(_pmul(pu[-1], lu))
        pv.append(_pmul(pv[-1], lv))
    out = np.zeros((size, size))
    for i, j in zip(*np.nonzero(poly)):
        if i + j < size:
            term = poly[i, j] * _pmul(pu[i], pv[j])[:size, :size]
            out[:term.shape[0], :term.shape[1]] += term
    return out


def parabolic_lines(poly):
    """The real lines (alpha, beta, gamma), alpha u + beta v + gamma = 0 with unit (alpha, beta),
    into which the parabolic polynomial factors (Section 2.2: at most three, over C).

    In a rotated frame (x, y) where the top-degree form F has F(1, 0) != 0, F = F(1, 0)
    prod (x - rho_i y); for each real direction rho of multiplicity m, substituting
    x = r + rho y makes the coefficient of y^(k - m) a degree-m polynomial in r whose real roots
    are the lines x - rho y = r of that direction."""
    i, j = np.indices(poly.shape)
    degrees = [dd for dd in range(4) if np.any(np.abs(poly[i + j == dd]) > 1e-9)]
    if not degrees or max(degrees) == 0:
        return []
    k = max(degrees)
    angles = np.linspace(0, np.pi, 64, endpoint=False)
    powers = np.arange(k + 1)
    top = (np.cos(angles)[:, None] ** powers * np.sin(angles)[:, None] ** (k - powers)) \
        @ poly[powers, k - powers]
    phi = angles[np.argmax(np.abs(top))]
    d, e = np.array([np.cos(phi), np.sin(phi)]), np.array([-np.sin(phi), np.cos(phi)])
    rotated = _compose_linear(poly, (d[0], e[0], 0.0), (d[1], e[1], 0.0))
    form = np.array([rotated[a, k - a] for a in range(k + 1)])
    roots = np.roots(form[::-1])
    lines = []
    used = np.zeros(len(roots), bool)
    for n, rho in enumerate(roots):
        if used[n] or abs(rho.imag) > 1e-6 * (1 + abs(rho)):
            continue
        group = (~used) & (np.abs(roots - rho.real) < 1e-4 * (1 + abs(rho)))
        used |= group
        m, rho = int(group.sum()), float(np.mean(roots[group].real))
        shifted = _compose_linear(rotated, (1.0, rho, 0.0), (0.0, 1.0, 0.0))
        coefficient = np.array([shifted[a, k - m] if a + k - m < 4 else 0.0
                                for a in range(m + 1)])
        for r0 in np.roots(coefficient[::-1]) if np.any(coefficient[1:]) else []:
            if abs(r0.imag) > 1e-6 * (1 + abs(r0)):
                continue
            normal = d - rho * e  # x - rho y = (d - rho e) . (u, v)
            length = np.linalg.norm(normal)
            line = np.array([normal[0], normal[1], -r0.real]) / length
            if not any(np.allclose(line, old, atol=1e-6) for old in lines):
                lines.append(line)
    return lines


# ================================================================ Algorithm 1: subdivision

def _line_values(line, points):
    return np.asarray(points) @ line[:2] + line[2]


def _split_polygon(polygon, line):
    """Split a convex polygon (CCW vertex list) by a line into the parts on each side."""
    values = _line_values(line, polygon)
    sign = np.where(np.abs(values) < LINE_TOLERANCE, 0, np.sign(values))
    if not (np.any(sign > 0) and np.any(sign < 0)):
        return [polygon]
    parts = {1: [], -1: []}
    count = len(polygon)
    for n in range(count):
        p, q, sp, sq = polygon[n], polygon[(n + 1) % count], sign[n], sign[(n + 1) % count]
        for side in (1, -1):
            if sp == side or sp == 0:
                parts[side].append(p)
        if sp * sq < 0:
            cut = p + (q - p) * values[n] / (values[n] - values[(n + 1) % count])
            parts[1].append(cut)
            parts[-1].append(cut)
    return [np.array(parts[1]), np.array(parts[-1])]


def lines_in_triangle(lines, triangle):
    """The parabolic lines of a patch in the coordinates (s, t) of its sub-patch over
    `triangle` (rows T0, T1, T2 in the patch's (u, v)): a line's value is affine, so
    L(s, t) = s L(T0) + t L(T1) + (1 - s - t) L(T2), normalised to a unit (alpha, beta).

    Algorithm 1 cuts the domain along the lines; its sub-triangles have their edges ON the
    lines by construction. Carrying the lines into each sub-patch keeps that knowledge exact,
    where recomputing them from the sub-patch's own parabolic polynomial (8) would not: near a
    developable patch the polynomial is tiny and its recomputed root lines move by more than
    LINE_TOLERANCE, so a sub-triangle with an edge on a parabolic line (a biangular Gauss image,
    Section 4.2 Case 2) was taken for one without (Case 1), and no triangle cover fitted it."""
    out = []
    for line in lines:
        values = _line_values(line, np.asarray(triangle, float))
        new = np.array([values[0] - values[2], values[1] - values[2], values[2]])
        length = np.linalg.norm(new[:2])
        if length > 0:
            out.append(new / length)
    return out


def _touched(point, lines):
    return {n for n, line in enumerate(lines) if abs(_line_values(line, point)) < LINE_TOLERANCE}


def _triangulate(polygon, lines):
    """Triangles (CCW) of a convex polygon such that none touches two parabolic lines: a fan
    from the first apex that allows it, else a fan from the centroid with edge midpoints
    inserted between vertices on different lines."""
    count = len(polygon)
    touches = [_touched(p, lines) for p in polygon]
    for apex in range(count):
        order = [(apex + n) % count for n in range(count)]
        fan = [(order[0], order[n], order[n + 1]) for n in range(1, count - 1)]
        if all(len(touches[a] | touches[b] | touches[c]) <= 1 for a, b, c in fan):
            return [np.array([polygon[a], polygon[b], polygon[c]]) for a, b, c in fan]
    centre = polygon.mean(axis=0)
    triangles = []
    for n in range(count):
        p, q = polygon[n], polygon[(n + 1) % count]
        if touches[n] and touches[(n + 1) % count] and touches[n] != touches[(n + 1) % count]:
            mid = 0.5 * (p + q)
            triangles += [np.array([centre, p, mid]), np.array([centre, mid, q])]
        else:
            triangles.append(np.array([centre, p, q]))
    return triangles


def subdivide_along_parabolic_lines(lines):
    """Algorithm 1: the domain triangle cut along the lines crossing its interior, as CCW
    sub-triangles ((u, v) vertices) none of which holds parabolic points inside or touches
    two parabolic lines. One triangle (the domain) when no line crosses it."""
    polygons = [IDENTITY_TRIANGLE.copy()]
    crossing = [line for line in lines
                if _line_values(line, IDENTITY_TRIANGLE).max() > LINE_TOLERANCE
                and _line_values(line, IDENTITY_TRIANGLE).min() < -LINE_TOLERANCE]
    if not crossing:
        return [IDENTITY_TRIANGLE.copy()]
    for line in crossing:
        polygons = [part for poly in polygons for part in _split_polygon(poly, line)]
    return [tri for poly in polygons for tri in _triangulate(poly, lines)]


# ================================================================ normals and cones (38)

def _normal_polynomial(a):
    """n = a_u x a_v (Eq. 5) as a function (u, v) -> (N, 3)."""
    def normal(u, v):
        u, v = np.asarray(u, float)[..., None], np.asarray(v, float)[..., None]
        au = 2 * a["20"] * u + a["11"] * v + a["10"]
        av = a["11"] * u + 2 * a["02"] * v + a["01"]
        return cross(au, av)
    return normal


def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


EDGES = (lambda p: (0 * p, p), lambda p: (p, 0 * p), lambda p: (p, 1 - p))  # Eq. (38) order


def normal_cones(a):
    """Implicit equations of the cones C_1, C_2, C_3 (38) spanned by the normals along u = 0,
    v = 0, u + v = 1: for each, ('quadric', coefficients of x^2, y^2, z^2, xy, xz, yz), or
    ('plane', l) when the normals lie in a plane (the cone is a plane pair), or None when the
    normal is constant along the edge (a parabolic edge). Signs make f(n(1/3, 1/3)) > 0."""
    normal = _normal_polynomial(a)
    centre = normal(1 / 3, 1 / 3)
    cones = []
    for edge in EDGES:
        p = np.linspace(0.0, 1.0, 9)
        values = normal(*edge(p))
        # power coefficients of the quadratic n(edge(p)) from p = 0, 1/2, 1
        n0, nh, n1 = values[0], values[4], values[8]
        coef = np.array([n0, 4 * nh - 3 * n0 - n1, 2 * n1 + 2 * n0 - 4 * nh])
        sv = np.linalg.svd(coef, compute_uv=False)
        if sv[1] <= 1e-9 * sv[0]:
            cones.append(None)
            continue
        if sv[2] <= 1e-9 * sv[0]:
            plane = np.linalg.svd(coef)[2][2]
            cones.append(("plane", plane * np.sign(plane @ centre)))
            continue
        rows = _monomials(_unit(values))
        quad = np.linalg.svd(rows)[2][-1]
        quad = quad * np.sign(_monomials(centre[None])[0] @ quad)
        cones.append(("quadric", quad))
    return cones


def _monomials(x):
    x, y, z = x[:, 0], x[:, 1], x[:, 2]
    return np.column_stack([x * x, y * y, z * z, x * y, x * z, y * z])


def _quadric_matrix(q):
    return np.array([[q[0], q[3] / 2, q[4] / 2], [q[3] / 2, q[1], q[5] / 2],
                     [q[4] / 2, q[5] / 2, q[2]]])


def cone_trim(cone, bn, angle=False):
    """g(s, t) = f(b_n(s, t)) (39): degree 4 for a quadric cone, 2 for a plane. With an angle
    cover, a cone through the pole gives g = (1 - s - t) h, and h is kept instead: on the edge
    s + t = 1 (all at the pole) g vanishes identically while h still tells the parabolic
    line's points inside the domain from those beyond it."""
    kind, coeffs = cone
    if kind == "plane":
        g, degree = bn @ coeffs, 2
    else:
        g, degree = quadratic_form(bn, 2, _quadric_matrix(coeffs)), 4
    if angle:
        h, residue = divide_by_w(g, degree)
        if residue < 1e-11:
            g, degree = h, degree - 1
    return TrimPolynomial.canonical(degree, g / np.max(np.abs(g)))


def base_trims(a, cover, base, trims, steps=64, extended=None, every=False,
               slack=(0.0, 0.0, 0.0)):
    """Trims that keep the base point of (36) inside the sub-patch's triangle and on the side
    of the normal asked for, added where the cone trims (39) let samples through without them.

    For a normal b of the cover, (u_b, v_b) = (N_u, N_v) / Q (36) is the one point of the
    plane whose tangent plane is orthogonal to b (the 2 x 2 system (24)); the point of the
    patch a over its triangle with unit normal +b is there iff u_b, v_b, 1 - u_b - v_b >= 0
    and (a_u x a_v)(u_b, v_b) . b > 0 (Lemma 1: one such point at most). As polynomials:
    sign(Q) (N_u, N_v, Q - N_u - N_v) >= 0 (degree k) and Q^2 n(u_b, v_b) . b_n >= 0 with
    Q a_u = 2 a20 N_u + a11 N_v + a10 Q, Q a_v = a11 N_u + 2 a02 N_v + a01 Q (Eq. 27; degree
    2k + 2). The paper's cones (38) bound the Gauss image by the normals along the edges, but
    a quadric cone is symmetric in b -> -b and, when the edge's normals lie nearly in one
    plane, its zero set is nearly a plane pair and f_i >= 0 holds on both sides of the edge's
    arc close to it: on Blender's sphere (radius 2, a 3 x 4 spline) triangle 28's one piece
    reached base points with u + v = 1.026, beyond the triangle. These trims are exact for
    any cover; they are added only when a sample of the cover (steps lattice) inside the cone
    trims breaks them, so the paper's examples keep their trims (39); every: all of them are
    (a cone trim was dropped as unsound, _sound_cone_trims). extended: the patch is the
    original sub-patch extended over the triangle T' (rows T'0, T'1, T'2 in the original's
    (u, v)); the original's (u, v) = u' T'0 + v' T'1 + (1 - u' - v') T'2 of the base point
    (u', v') must lie in its triangle, and these three trims are always kept. slack: the
    three barycentric coordinates (u', v', 1 - u' - v') may reach -slack (trim_slack)."""
    nu, nv, q, k = base
    bn, _ = sphere_numerators(cover)
    au = (np.outer(nu, 2 * a["20"]) + np.outer(nv, a["11"]) + np.outer(q, a["10"]))
    av = (np.outer(nu, a["11"]) + np.outer(nv, 2 * a["02"]) + np.outer(q, a["01"]))
    cross = np.column_stack([bernstein_multiply(au[:, (i + 1) % 3], k, av[:, (i + 2) % 3], k)
                             - bernstein_multiply(au[:, (i + 2) % 3], k, av[:, (i + 1) % 3], k)
                             for i in range(3)])
    side = sum(bernstein_multiply(cross[:, i], 2 * k, bn[:, i], 2) for i in range(3))
    if extended is None:
        mu, mv = nu, nv
    else:
        tri = np.asarray(extended, float)
        mu = nu * (tri[0, 0] - tri[2, 0]) + nv * (tri[1, 0] - tri[2, 0]) + q * tri[2, 0]
        mv = nu * (tri[0, 1] - tri[2, 1]) + nv * (tri[1, 1] - tri[2, 1]) + q * tri[2, 1]
    # Q keeps one sign on D_c (it vanishes only at parabolic normals, Remark 9, and D_c is
    # connected): u_b >= 0 there iff sign(Q) N_u >= 0, of degree k (N_u Q, of degree 2k, is
    # tiny where Q is, near a parabolic edge's pole, and its sign drowned in rounding)
    sign = np.sign(evaluate_bernstein(q, k, *cover_coordinates(
        cover, _unit(_normal_polynomial(a)(1 / 3, 1 / 3))[None]))[0])
    e0, e1, e2 = slack    # u' >= -e0 iff sign(Q) (N_u + e0 Q) >= 0 (and so on)
    candidates = [(sign * (mu + e0 * q), k), (sign * (mv + e1 * q), k),
                  (sign * (q - mu - mv + e2 * q), k), (side, 2 * k + 2)]
    added = []
    if every:
        return [TrimPolynomial.canonical(degree, coeffs / np.max(np.abs(coeffs)))
                for coeffs, degree in candidates if np.any(coeffs < 0)]
    if extended is not None:
        for coeffs, degree in candidates[:3]:
            added.append(TrimPolynomial.canonical(degree, coeffs / np.max(np.abs(coeffs))))
        candidates = candidates[3:]
    inside = _trims_hold(trims, "lattice", steps)
    for coeffs, degree in candidates:
        scale = np.max(np.abs(coeffs))
        if scale == 0 or np.all(coeffs >= 0):
            continue
        values = _fixed_values(coeffs, degree, "lattice", steps)[inside] / scale
        if np.any(values < -1e-12):
            added.append(TrimPolynomial.canonical(degree, coeffs / scale))
    return added


def trim_slack(sub, extended=None, reach=BASE_TRIM_SLACK):
    """Barycentric slack of the base-point trims (base_trims) of `sub` (of the original
    sub-patch when `sub` extends it over `extended`): each edge of its triangle moved out by
    `reach` in the input patch's (u, v), reach / (the opposite vertex's height). On a needle
    along a parabolic line (36) inverts a nearly singular Gauss map and its base points come
    back up to 2e-11 of the patch outside their own triangle (Blender's torus at 16 x 20,
    triangle 611): its corner then lay outside every piece's trim; the slack lets the
    neighbouring pieces overlap by that much instead."""
    tri = np.asarray(sub.meta.get("domain_triangle", IDENTITY_TRIANGLE), float)
    if extended is not None:   # the original's vertices: the affine map taking extended -> tri
        ext = np.column_stack([np.asarray(extended, float), np.ones(3)])
        tri = np.column_stack([IDENTITY_TRIANGLE, np.ones(3)]) @ np.linalg.solve(ext, tri)
    twice = abs(float(np.cross(tri[0] - tri[2], tri[1] - tri[2])))
    if twice == 0.0:
        return 0.0, 0.0, 0.0
    return tuple(reach * float(np.linalg.norm(tri[(i + 1) % 3] - tri[(i + 2) % 3])) / twice
                 for i in range(3))


def _sound_cone_trims(sub, cover, trims, steps=48):
    """The cone trims (39) that are >= 0 at the sub-patch's own normals (a lattice of its
    closed triangle, pulled 1e-7 towards the centre, mapped into the cover): a cone whose
    edge normals lie nearly in a plane is nearly a plane pair, and f_i < 0 can hold on both
    sides of its arc, cutting off part of the Gauss image (Blender's sphere, triangle 28: 99
    of 1326 normals near its edge u + v = 1). Those are dropped; base_trims then adds the
    exact base-point trims in their place (its sample finds the points they let through)."""
    if not trims:
        return trims
    s, t = lattice_points(steps)
    s, t = s + 1e-7 * (1 / 3 - s), t + 1e-7 * (1 / 3 - t)
    normals = _unit(_normal_polynomial(power_coefficients(sub))(s, t))
    with np.errstate(all="ignore"):
        cs, ct = cover_coordinates(cover, normals)
    keep = np.isfinite(cs) & np.isfinite(ct)
    # and on the edges themselves (without the pull), where a cone fitted to a strip's edge
    # normals sat 3e-9 below 0 (Blender's torus at 16 x 20, triangle 931: 40 of 1891 offset
    # points along its edge u + v = 1 uncovered)
    edge_normals, _ = _boundary_normals(_normal_polynomial(power_coefficients(sub)))
    with np.errstate(all="ignore"):
        es, et = cover_coordinates(cover, edge_normals)
    near = np.isfinite(es) & np.isfinite(et) & (es >= -1e-9) & (et >= -1e-9) & (es + et <= 1 + 1e-9)
    return [g for g in trims if np.all(g.values(cs[keep], ct[keep]) >= -1e-9)
            and np.all(g.values(es[near], et[near]) >= -1e-10)]


# ================================================================ Algorithm 2: covering patch

def _frame(pole):
    """Orthonormal e1, e2 of the plane z . x = 0 (33) with e1 x e2 = -z."""
    helper = np.eye(3)[np.argmin(np.abs(pole))]
    e1 = _unit(cross(pole, helper))
    return e1, cross(-pole, e1)


def stereographic(pole, frame, x):
    """sigma_z(x) (Eq. 34) in the plane's frame coordinates: (N, 2)."""
    x = np.atleast_2d(x)
    xi = pole + (x - pole) / (1 - x @ pole)[:, None]
    plane = np.column_stack([xi @ frame[0], xi @ frame[1]])
    # near the pole 1 - x . z cancels (|xi| = 2840 on Blender's torus at 16 x 20, triangle
    # 931: xi off by 1e-6, a corner's normal outside its angle); there the same point as
    # (x . e) (|x| + x . z) / |x - (x . z) z|^2, with the tangential part from the frame
    a, b = x @ frame[0], x @ frame[1]
    along = x @ pole
    near = along > 0
    if np.any(near):
        tangential = a[near] ** 2 + b[near] ** 2
        with np.errstate(all="ignore"):
            factor = (np.linalg.norm(x[near], axis=1) + along[near]) / tangential
        plane[near] = np.column_stack([a[near] * factor, b[near] * factor])
    return plane


def sphere_numerators(cover):
    """b = b_n / w_b (Eq. 35 in homogeneous form) of a cover whose stereographic image is the
    rational linear triangle xi = xi_h / omega: b_n = 2 xi_h omega + z (|xi_h|^2 - omega^2),
    w_b = omega^2 + |xi_h|^2 (degree 2)."""
    z = np.asarray(cover["pole"])
    e1, e2 = np.asarray(cover["frame"])
    vertices = np.asarray(cover["vertices"], float)       # (3, 2): s, t, w corners of xi_h
    omega = np.asarray(cover["omega"], float)             # (3,)
    xi_h = vertices[:, :1] * e1 + vertices[:, 1:] * e2
    xi2 = quadratic_form(xi_h, 1, np.eye(3))
    om2 = bernstein_multiply(omega, 1, omega, 1)
    bn = 2 * bernstein_multiply(xi_h, 1, omega, 1) + np.outer(xi2 - om2, z)
    return bn, xi2 + om2


def cover_coordinates(cover, normals):
    """(s, t) in the cover's triangle of the unit normals (inverse of the cover)."""
    xi = stereographic(np.asarray(cover["pole"]), np.asarray(cover["frame"]), normals)
    v = np.asarray(cover["vertices"], float)
    if cover["kind"] == "triangle":
        st = np.linalg.solve(np.column_stack([v[0] - v[2], v[1] - v[2]]), (xi - v[2]).T).T
        return st[:, 0], st[:, 1]
    ab = np.linalg.solve(np.column_stack([v[0], v[1]]), (xi - v[2]).T).T
    total = 1 + ab[:, 0] + ab[:, 1]
    return ab[:, 0] / total, ab[:, 1] / total


def _boundary_normals(patch_normal, cluster_at=None, count=BOUNDARY_SAMPLES):
    """Unit normals along the three edges; with cluster_at (a (u, v) point on a parabolic
    line), samples crowd towards it geometrically and the point itself is left out."""
    p = np.linspace(0.0, 1.0, count)
    points = []
    for edge in EDGES:
        u, v = edge(p)
        points.append(np.column_stack([u, v]))
    uv = np.concatenate(points)
    if cluster_at is not None:
        extra = []
        geometric = np.geomspace(1e-7, 1.0, BOUNDARY_SAMPLES)
        for corner in IDENTITY_TRIANGLE:
            for other in IDENTITY_TRIANGLE:
                if not np.array_equal(corner, other):
                    extra.append(corner + geometric[:, None] * (other - corner))
        uv = np.concatenate([uv] + extra)
        keep = np.ones(len(uv), bool)
        for point in np.atleast_2d(cluster_at):
            keep &= np.linalg.norm(uv - point, axis=1) > 5e-8
        uv = uv[keep]
    return _unit(patch_normal(uv[:, 0], uv[:, 1])), uv


def _support_triangle(points, normals_angles):
    """Vertices of the triangle bounded by the supporting lines with the given outward normal
    angles (or None if they do not bound a triangle), and its area."""
    (x, y), area = _support_triangles(points, np.asarray(normals_angles, float)[None])
    return (None, np.inf) if not np.isfinite(area[0]) else (np.column_stack([x[0], y[0]]),
                                                             area[0])


_PAIRS = (np.array([1, 2, 0]), np.array([2, 0, 1]))  # the lines meeting at vertex 0, 1, 2


def _support_triangles(points, normals_angles):
    """_support_triangle for B angle triples at once ((B, 3) -> vertices (B, 3, 2), areas (B,),
    inf where the lines do not bound a triangle). The supporting line with outward normal
    n = (cos a, sin a) is n . x = h, h = max_p n . p; the vertex where lines a and b meet is
    v_ab = (h_a n_b,y - h_b n_a,y, n_a,x h_b - n_b,x h_a) / D_ab, D_ab = det(n_a, n_b). The
    lines bound a triangle iff their normals positively span the plane (every angular gap
    < pi): D_12, D_20, D_01 all of one sign, none below 1e-12 (parallel lines)."""
    c, s = np.cos(normals_angles), np.sin(normals_angles)
    h = _support_values(points, c, s)
    a, b = _PAIRS
    ca, sa, cb, sb, ha, hb = c[:, a], s[:, a], c[:, b], s[:, b], h[:, a], h[:, b]
    det = ca * sb - sa * cb
    bad = ~((det.min(axis=1) >= 1e-12) | (det.max(axis=1) <= -1e-12))
    if np.any(bad):
        det[bad] = 1.0                      # (their area is inf anyway)
    x, y = (ha * sb - hb * sa) / det, (ca * hb - cb * ha) / det
    area = 0.5 * np.abs((x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0])
                        - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0]))
    area[bad] = np.inf
    return (x, y), area


def _area(v):
    return 0.5 * abs((v[1, 0] - v[0, 0]) * (v[2, 1] - v[0, 1])
                     - (v[2, 0] - v[0, 0]) * (v[1, 1] - v[0, 1]))


def _support_values(points, c, s):
    """h = max over the points of (c, s) . p for each direction (c, s) (any equal shapes)."""
    return (points @ np.array([c.ravel(), s.ravel()])).max(axis=0).reshape(c.shape)


_TRIPLES = []


def _triples():
    """The i < j < k of range(DIRECTIONS) whose normal angles positively span the plane (every
    angular gap < pi), with the determinants D_ij, D_jk, D_ki of their normals and
    2 |D_ij D_jk D_ki|: computed once."""
    if not _TRIPLES:
        i, j, k = np.meshgrid(*(np.arange(DIRECTIONS),) * 3, indexing="ij")
        keep = (i < j) & (j < k)
        i, j, k = i[keep], j[keep], k[keep]
        angles = _grid_angles()
        gaps = np.column_stack([angles[j] - angles[i], angles[k] - angles[j],
                                2 * np.pi - angles[k] + angles[i]])
        ok = np.all(gaps < np.pi - 1e-9, axis=1)
        i, j, k = i[ok], j[ok], k[ok]
        n = np.column_stack([np.cos(angles), np.sin(angles)])

        def det(a, b):
            return n[a, 0] * n[b, 1] - n[a, 1] * n[b, 0]
        d12, d23, d31 = det(i, j), det(j, k), det(k, i)
        _TRIPLES.extend([i, j, k, d12, d23, d31, 2 * np.abs(d12 * d23 * d31)])
    return _TRIPLES


def _grid_angles():
    return np.arange(DIRECTIONS) * 2 * np.pi / DIRECTIONS


def minimal_enclosing_triangle(points):
    """A small triangle around a planar point set (the projected Gauss image): the triple of
    supporting lines at DIRECTIONS outward normal angles bounding the least area (the normals
    must positively span the plane: every angular gap < pi), then a local search on the three
    angles with halving steps. Returns the vertices (3, 2) counter-clockwise."""
    angles = _grid_angles()
    n = np.column_stack([np.cos(angles), np.sin(angles)])
    h = (points @ n.T).max(axis=0)
    # area of the triangle of lines n_a . x = h_a: with D_ab = det(n_a, n_b),
    # area = (h1 D23 + h2 D31 + h3 D12)^2 / (2 |D12 D23 D31|)
    i, j, k, d12, d23, d31, denominator = _triples()
    area = (h[i] * d23 + h[j] * d31 + h[k] * d12) ** 2 / denominator
    best = np.argmin(area)
    current = np.array([angles[i[best]], angles[j[best]], angles[k[best]]])
    _, best_area = _support_triangle(points, current)
    current, _ = _angle_search(points, current, best_area, np.pi / DIRECTIONS)
    vertices, _ = _support_triangle(points, current)
    return vertices, current


_MOVES = [(axis, sign) for axis in range(3) for sign in (1, -1)]
_MOVE_AXES = np.array([axis for axis, _ in _MOVES])
_MOVE_SIGNS = np.array([float(sign) for _, sign in _MOVES])
_MOVE_POSITIONS = np.arange(len(_MOVES))
SEARCH_BATCH = 24           # trial triples of _angle_search evaluated together


def _angle_search(points, current, best_area, step, smallest=1e-6):
    """The local search of minimal_enclosing_triangle: rounds over the moves 'angle `axis`
    by `sign` step' taken in turn, each taken when it lessens the area (later moves of the
    round start from it); a round with none halves the step, down to `smallest`. The moves
    are those of that sequential search exactly; they are evaluated SEARCH_BATCH at a time
    (_support_triangles): the batch follows the sequence as if no move succeeded (the rest
    of the round, then whole rounds at halving steps), and goes on from its first success."""
    position, improved = 0, False          # the next move of the round at `step`
    while step > smallest:
        # the rest of this round at `step`, again at `step` if it had a success, then rounds at
        # halving steps (exact: halving a double is exact), as long as the step > smallest
        rounds = [step] + ([step] if improved else [])
        while rounds[-1] / 2 > smallest and 6 * len(rounds) - position < SEARCH_BATCH:
            rounds.append(rounds[-1] / 2)
        pos = np.concatenate([_MOVE_POSITIONS[position:]] + [_MOVE_POSITIONS] * (len(rounds) - 1))
        at = np.repeat(rounds, 6)[position:]
        trials = np.repeat(current[None], len(pos), axis=0)
        trials[np.arange(len(pos)), _MOVE_AXES[pos]] += _MOVE_SIGNS[pos] * at
        _, areas = _support_triangles(points, trials)
        hits = np.flatnonzero(areas < best_area)
        if not len(hits):
            step, position, improved = rounds[-1] / 2, 0, False
            continue
        first = hits[0]
        step, current, best_area, improved = float(at[first]), trials[first], areas[first], True
        position = int(pos[first]) + 1
        if position == len(_MOVES):
            position, improved = 0, False   # a round with a success: again at this step
    return current, best_area


def _turn(vertices):
    """(v1 - v0) x (v2 - v0) of a 2-D triangle: > 0 counter-clockwise (np.cross of 2-D vectors
    is deprecated since numpy 2)."""
    a, b = vertices[1] - vertices[0], vertices[2] - vertices[0]
    return a[0] * b[1] - a[1] * b[0]


def _widen_triangle(vertices, angles, points, margin):
    """Push each side of the triangle out to contain `points` with `margin` to spare."""
    n = np.column_stack([np.cos(angles), np.sin(angles)])
    h = (points @ n.T).max(axis=0) + margin
    out = []
    for a, b in ((1, 2), (2, 0), (0, 1)):
        out.append(np.linalg.solve(np.array([n[a], n[b]]), [h[a], h[b]]))
    return np.array(out)


def _cap_centre(normals, start):
    """A direction c with a large min(normals . c): the best of the start, the mean and a
    Badoiu-Clarkson iteration towards the farthest normal (smallest enclosing cap)."""
    options = [start, _unit(normals.mean(axis=0))]
    rows = normals.tolist()
    cx, cy, cz = options[-1].tolist()
    # c <- unit(c + (far - c) / (step + 1)) in plain floats (the same operations as on arrays)
    for step in range(1, 200):
        fx, fy, fz = rows[int(np.argmin(normals @ np.array([cx, cy, cz])))]
        cx, cy, cz = cx + (fx - cx) / (step + 1), cy + (fy - cy) / (step + 1), \
            cz + (fz - cz) / (step + 1)
        length = math.sqrt(cx * cx + cy * cy + cz * cz)
        cx, cy, cz = cx / length, cy / length, cz / length
    options.append(np.array([cx, cy, cz]))
    return max(options, key=lambda x: np.min(normals @ x))


def _triangle_cover(sub_normal, centre_normal, boundary=None):
    """Case 1 of Algorithm 2: the pole z opposite the Gauss image (-N(1/3, 1/3), or the
    centre of a smaller cap around the boundary normals), circumscribed triangle of Omega.
    None when the Gauss image is not well inside one hemisphere (the patch must be split).
    boundary: count -> unit normals of the image's outline (default: the three edges')."""
    normals = _boundary_normals(sub_normal)[0] if boundary is None else boundary(
        BOUNDARY_SAMPLES)
    centre = _cap_centre(normals, centre_normal)
    if np.min(normals @ centre) <= 0.05:
        return None
    pole = -centre
    frame = _frame(pole)
    xi = stereographic(pole, frame, normals)
    vertices, angles = minimal_enclosing_triangle(xi)
    dense = _boundary_normals_dense(sub_normal)[0] if boundary is None else boundary(
        DENSE_SAMPLES)
    size = np.ptp(xi, axis=0).max()
    vertices = _widen_triangle(vertices, angles, np.concatenate([xi, stereographic(
        pole, frame, dense)]), COVER_MARGIN * size + 1e-12)
    # B must not reach the antipodes -Gamma: they lie beyond radius 1 / max|xi|
    if np.max(np.linalg.norm(vertices, axis=1)) * np.max(np.linalg.norm(xi, axis=1)) >= 0.98:
        return None
    if _turn(vertices) < 0:
        vertices = vertices[[1, 0, 2]]
    return {"kind": "triangle", "pole": pole.tolist(), "frame": np.array(frame).tolist(),
            "vertices": vertices.tolist(), "omega": [1.0, 1.0, 1.0]}


def _boundary_normals_dense(sub_normal):
    p = np.linspace(0.0, 1.0, DENSE_SAMPLES)
    uv = np.concatenate([np.column_stack(edge(p)) for edge in EDGES])
    return _unit(sub_normal(uv[:, 0], uv[:, 1])), uv


def _asymptotic_directions(a, contact_points, inward):
    """Directions (in the plane of the pole) in which the stereographic image runs to
    infinity near the parabolic contact: dN along `inward` at each contact point."""
    u, v = contact_points[:, 0], contact_points[:, 1]
    au = 2 * a["20"] * u[:, None] + a["11"] * v[:, None] + a["10"]
    av = a["11"] * u[:, None] + 2 * a["02"] * v[:, None] + a["01"]
    dau = 2 * a["20"] * inward[0] + a["11"] * inward[1]   # derivative of a_u along inward
    dav = a["11"] * inward[0] + 2 * a["02"] * inward[1]
    n = cross(au, av)
    dn = cross(dau, av) + cross(au, dav)
    unit = _unit(n)
    return dn - np.sum(dn * unit, axis=1)[:, None] * unit  # d(n/|n|) up to a positive factor


def _angle_cover(sub_normal, a, contact, d_matrix, singular=None, extra=None):
    """Case 2 of Algorithm 2: the pole at the parabolic normal z (the singular vertex of the
    Gauss image), Omega covered by an angle. Candidates: the paper's angle (vertex shared with
    Omega, rays at Omega's extreme directions seen from it) and the asymptotic directions
    widened by 25 pairs of margins with the vertex that just contains the samples. Admissible:
    opening < pi, both rays on the side of the parabolic conic's tangent where Omega runs off
    (so b^T D b / (1 - s - t) has no zero on s + t = 1), no antipode of the image inside.
    Chosen: one on which b^T D b keeps its sign (positive weights), then the least spherical
    area. None when no angle is admissible (the patch must be split).
    singular: a corner ((u, v)) where a_u x a_v = 0, its samples left out and the paper's
    angle (its vertex that corner's image) not tried; extra: unit normals added to the
    outline's samples (that corner's arc of limit normals, exact_poles.corner_arc)."""
    points = contact["points"]
    pole = _unit(sub_normal(points[:1, 0], points[:1, 1]))[0]
    frame = _frame(pole)
    left_out = points if singular is None else np.vstack([points, np.atleast_2d(singular)])
    normals, _ = _boundary_normals(sub_normal, cluster_at=left_out, count=DENSE_SAMPLES)
    if extra is not None:
        normals = np.concatenate([normals, extra])
    xi = stereographic(pole, frame, normals[normals @ pole < 1 - 1e-15])
    inward = np.array([1 / 3, 1 / 3]) - points.mean(axis=0)
    w = _asymptotic_directions(a, points, inward)
    w2 = np.column_stack([w @ frame[0], w @ frame[1]])
    ref = _unit(w2.mean(axis=0))
    rel = np.arctan2(ref[0] * w2[:, 1] - ref[1] * w2[:, 0], w2 @ ref)
    base = np.arctan2(ref[1], ref[0])
    grad = np.array([frame[0] @ (d_matrix + d_matrix.T) @ pole,
                     frame[1] @ (d_matrix + d_matrix.T) @ pole])
    sign = np.sign(grad @ ref)
    margins = np.radians([0.5, 4, 12, 25, 45])
    candidates = [(base + rel.min() - lo, base + rel.max() + hi, None)
                  for lo in margins for hi in margins]
    if contact["edge"] and singular is None:
        # the paper's angle: the vertex shared with Omega (the image of the non-parabolic
        # vertex), rays at the extreme directions of Omega seen from it
        corner = [c for c in IDENTITY_TRIANGLE
                  if np.min(np.linalg.norm(points - c, axis=1)) > 1e-9][0]
        apex = stereographic(pole, frame, _unit(sub_normal(corner[:1], corner[1:])))[0]
        seen = xi - apex
        seen = seen[np.linalg.norm(seen, axis=1) > 1e-9 * (1 + np.linalg.norm(apex))]
        rel_seen = np.arctan2(ref[0] * seen[:, 1] - ref[1] * seen[:, 0], seen @ ref)
        lo = min(rel_seen.min(), rel.min()) - 1e-6
        hi = max(rel_seen.max(), rel.max()) + 1e-6
        candidates.insert(0, (base + lo, base + hi, apex))
    best, admissible = None, []
    finite = np.linalg.norm(xi, axis=1) < 1e3
    size = max(np.ptp(xi[finite], axis=0).max(), 1e-9) if np.any(finite) else 1.0
    # the antipodes -Gamma (at -xi / |xi|^2) must stay outside; their oblique coordinates are
    # solved together with the image's (one solve per candidate)
    anti = -xi / np.sum(xi * xi, axis=1)[:, None]
    for lo, hi, apex in candidates:
        if hi - lo >= np.pi - 1e-3:
            continue
        e1, e2 = np.array([np.cos(lo), np.sin(lo)]), np.array([np.cos(hi), np.sin(hi)])
        # the edge s + t = 1 must stay off the parabolic conic: z^T D (s e1 + t e2) one sign
        if sign == 0 or np.sign(grad @ e1) != sign or np.sign(grad @ e2) != sign:
            continue
        basis = np.column_stack([e1, e2])
        # oblique coordinates x = (a, b) of points x = a e1 + b e2: the inverse of the basis
        det = e1[0] * e2[1] - e1[1] * e2[0]
        inverse = np.array([[e2[1], -e2[0]], [-e1[1], e1[0]]]) / det
        if apex is None:
            oblique = xi @ inverse.T
            corner = oblique.min(axis=0)
        else:
            corner = inverse @ apex
        # the margin also covers the rounding of xi near the vertex: d xi / d N ~ |xi|^2 / 2,
        # a normal rounded at 5e-16 moves xi by 5e-16 |xi|^2, an oblique coordinate by that
        # over the sine of the opening (Blender's torus at 16 x 20, triangle 1056: |xi| 5090,
        # an opening of 3e-4, its corner's normal 1.7e-9 outside in t)
        margin = COVER_MARGIN * size + 1e-15 * (1 + float(np.sum((basis @ corner) ** 2))) \
            / np.sin(hi - lo)
        vertex = basis @ (corner - margin)
        # the image inside the angle (its coordinates from the vertex >= 0), the antipodes not
        inside = (xi - vertex) @ inverse.T
        if np.any(inside < -1e-9 * size):
            continue
        # samples within that tolerance outside: the vertex moved back past them (Blender's
        # torus at 16 x 20, triangles 931, 1056: a corner's normal 1e-10 outside its angle)
        low = np.minimum(inside.min(axis=0), 0.0)
        vertex = vertex + basis @ (2 * low)
        if np.any(np.all((anti - vertex) @ inverse.T > 0, axis=1)):
            continue
        cover = {"kind": "angle", "pole": pole.tolist(), "frame": np.array(frame).tolist(),
                 "vertices": [e1.tolist(), e2.tolist(), vertex.tolist()],
                 "omega": [0.0, 0.0, 1.0]}
        # prefer covers on which b^T D b keeps one sign (positive weights, one piece)
        bn, wb = sphere_numerators(cover)
        q, _ = divide_by_w(quadratic_form(bn, 2, d_matrix), 4)
        admissible.append((bool(np.all(q > 0) or np.all(q < 0)), cover, (bn, wb)))
    # the spherical area decides among the definite ones (among all when none is): only
    # theirs is measured, in candidate order (the first of equal areas kept)
    if not admissible:
        return None
    group = [c for c in admissible if c[0]] or admissible
    for definite, cover, numerators in group:
        area = float(np.sum(_area_elements(cover, 30, numerators)) * 0.5 / 30 ** 2)  # sphere_area
        if best is None or area < best[0]:
            best = (area, cover)
    return best[1]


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


def _sphere_jacobian(bn, wb, s, t, rows=None):
    """|b_s x b_t| of b = b_n / w_b at (s, t) (rows: cached Bernstein values there)."""
    dn = derivative_values(bn, 2, s, t, 1, rows)
    dw = derivative_values(wb[:, None], 2, s, t, 1, rows)
    w = dw[0, 0]
    bs = (dn[1, 0] * w - dn[0, 0] * dw[1, 0]) / w ** 2
    bt = (dn[0, 1] * w - dn[0, 0] * dw[0, 1]) / w ** 2
    return np.linalg.norm(cross(bs, bt), axis=1)


def sphere_area(cover, inside=None, resolution=AREA_RESOLUTION):
    """Spherical area of the covering patch b (midpoint rule on a lattice of equal
    sub-triangles), or of its part where inside(s, t) holds."""
    s, t = _lattice(resolution)
    jac = _area_elements(cover, resolution)
    if inside is not None:
        jac = jac * inside(s, t)
    return float(np.sum(jac) * 0.5 / resolution ** 2)


def _area_elements(cover, resolution, numerators=None):
    """|b_s x b_t| of the covering patch at the centroids _lattice(resolution) (numerators:
    its sphere_numerators when known)."""
    bn, wb = sphere_numerators(cover) if numerators is None else numerators
    s, t = _lattice(resolution)
    return _sphere_jacobian(bn, wb, s, t,
                            lambda d: _fixed_rows(d, "centroids", resolution))


# ================================================================ Algorithm 3: convolution

def convolution(a, cover, distance):
    """c = a(u_b, v_b) + d b (Eqs. 36-37) exactly in Bernstein form: numerators X (3 columns)
    and denominator W; with an angle cover the factor (s + t - 1) is divided out of the
    reparameterisation (so (s + t - 1)^2 out of c). Returns X, W, degree, and the base map
    (N_u, N_v, Q, k) with u_b = N_u / Q, v_b = N_v / Q of degree k."""
    bn, wb = sphere_numerators(cover)
    d, du, dv = d_matrices(a)
    q, nu, nv = (quadratic_form(bn, 2, m) for m in (d, du, dv))
    k = 4
    if cover["kind"] == "angle":
        (q, r1), (nu, r2), (nv, r3) = (divide_by_w(x, 4) for x in (q, nu, nv))
        k = 3
    terms = {"20": (nu, nu), "11": (nu, nv), "02": (nv, nv), "10": (nu, q), "01": (nv, q),
             "00": (q, q)}
    big_a = sum(np.outer(bernstein_multiply(x, k, y, k), a[key])
                for key, (x, y) in terms.items())
    q2 = bernstein_multiply(q, k, q, k)
    numerator = bernstein_multiply(big_a, 2 * k, wb, 2) + distance * bernstein_multiply(
        q2, 2 * k, bn, 2)
    denominator = bernstein_multiply(q2, 2 * k, wb, 2)
    return numerator, denominator, 2 * k + 2, (nu, nv, q, k)


def _positive_pieces(homogeneous, degree, trims, base, depth=0, triangle=IDENTITY_TRIANGLE):
    """Sub-triangles of the (s, t) triangle (as (triangle, homogeneous, trims, base)) on which
    the denominator's Bernstein coefficients are all positive, dropping those that lie
    outside a trim (all coefficients of some g_i negative). Second result: sub-triangles given
    up at the depth limit (they may hold part of the offset: flagged)."""
    for g in trims:
        if np.all(g.coeffs < 0):
            return [], []
    w = homogeneous[:, -1]
    if np.all(w > 1e-13 * np.max(np.abs(w))):
        return [(triangle, homogeneous, trims, base)], []
    if depth >= MAX_PIECE_DEPTH:
        return [], [triangle]
    kept, lost = [], []
    nu, nv, q, k = base
    for number, sub in enumerate(QUARTERS):
        bary = np.column_stack([sub, 1 - sub.sum(axis=1)])
        outer = bary @ triangle
        # the restrictions to the quarter as products with its cached blossom matrix
        part = _positive_pieces(
            quarter_matrices(degree)[number] @ homogeneous, degree,
            [TrimPolynomial.canonical(g.degree, quarter_matrices(g.degree)[number] @ g.coeffs)
             for g in trims],
            tuple(quarter_matrices(k)[number] @ x for x in (nu, nv, q)) + (k,),
            depth + 1, outer)
        kept += part[0]
        lost += part[1]
    return kept, lost


def _row_ends(points):
    """The points of a set on rows of equal t that are first or last in their row (by s):
    every supporting line's maximum over the set is at one of them (along a row n . p is
    monotone in s, also when rounded), so they bound the same triangles as the whole set."""
    order = np.lexsort((points[:, 0], points[:, 1]))
    rows = points[order, 1]
    first = np.concatenate([[True], rows[1:] != rows[:-1]])
    last = np.concatenate([rows[1:] != rows[:-1], [True]])
    return points[order[first | last]]


def _clip_to_unit_triangle(polygon):
    """The part of a convex polygon (CCW) inside the (s, t) triangle s, t >= 0, s + t <= 1."""
    for line in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]),
                 np.array([-1.0, -1.0, 1.0]) / np.sqrt(2)):
        parts = _split_polygon(polygon, line)
        polygon = max(parts, key=lambda part: _line_values(line, part).sum())
        if _line_values(line, polygon).max() <= LINE_TOLERANCE:
            return None
    return polygon


def _trimmed_pieces(homogeneous, degree, trims, base, outline=None):
    """_positive_pieces on the whole covering triangle; where that leaves parts near the trim
    (the parabolic conic b^T D b = 0 of Remark 9, where the denominator of (37) vanishes, runs
    close by D_c (39) but outside it: D_c itself holds no parabolic normal, Lemma 1), the
    covering triangle is first cut down to a triangle around D_c: the smallest enclosing
    triangle (minimal_enclosing_triangle) of D_c's points on a TRIM_RESOLUTION lattice,
    widened by TRIM_MARGIN lattice steps and clipped to the covering triangle, fanned into
    triangles, each then made positive. The result with less area given up is kept.
    outline: (s, t) of the sub-patch's boundary normals, enclosed too: a spike of D_c
    narrower than the lattice (Blender's torus at 16 x 20, triangle 674: the image's corner
    in the covering triangle's corner) was cut off with its corner's offset."""
    kept, lost = _positive_pieces(homogeneous, degree, trims, base)
    if not lost:
        return kept, lost
    s, t = _lattice(TRIM_RESOLUTION)
    inside = _trims_hold(trims, "centroids", TRIM_RESOLUTION)
    if inside.sum() < 3:
        return kept, lost
    points = _row_ends(np.column_stack([s[inside], t[inside]]))
    if outline is not None:
        extra = outline() if callable(outline) else outline
        held = np.ones(len(extra), bool)
        for g in trims:                      # the outline's points in D_c only
            held &= g.values(extra[:, 0], extra[:, 1]) >= -1e-9
        points = np.concatenate([points, extra[held]])
    vertices, angles = minimal_enclosing_triangle(points)
    vertices = _widen_triangle(vertices, angles, points, TRIM_MARGIN / TRIM_RESOLUTION)
    if _turn(vertices) < 0:
        vertices = vertices[[1, 0, 2]]
    polygon = _clip_to_unit_triangle(vertices)
    if polygon is None:
        return kept, lost
    nu, nv, q, k = base
    kept2, lost2 = [], []
    for n in range(1, len(polygon) - 1):
        triangle = np.array([polygon[0], polygon[n], polygon[n + 1]])
        if _area(triangle) < 1e-14:
            continue
        part = _positive_pieces(
            restrict_coefficients(homogeneous, degree, triangle), degree,
            [g.restrict(triangle) for g in trims],
            tuple(restrict_coefficients(x, k, triangle) for x in (nu, nv, q)) + (k,),
            0, triangle)
        kept2 += part[0]
        lost2 += part[1]
    if sum(_area(x) for x in lost2) < sum(_area(x) for x in lost):
        return kept2, lost2
    return kept, lost


# ================================================================ the offset of one patch

def _check_patch(patch):
    if not isinstance(patch, TriangularBezier):
        raise InputError(f"{getattr(patch, 'name', patch)!r}: the exact method offsets "
                         f"quadratic triangular Bezier patches (or B-spline surfaces)")
    if patch.degree != 2 or patch.rational or patch.dim != 3:
        raise InputError(f"{patch.name}: the exact method needs a polynomial quadratic "
                         f"triangular patch in 3D (got degree {patch.degree}, "
                         f"{'rational' if patch.rational else 'polynomial'}, {patch.dim}D)")


def _planar_normal(patch):
    centred = patch.points - patch.points.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred)
    if sv[2] > PLANAR_TOLERANCE * max(sv[0], 1e-300):
        return None
    normal = vt[2]
    n, _ = patch.normals(np.array([1 / 3]), np.array([1 / 3]))
    return normal * np.sign(normal @ n[0])


def _singular_point(a):
    """A point of the closed domain where a_u x a_v = 0 (Gauss-Newton on n(u, v) = 0 from the
    lattice points of smallest |n|, all at once), or None."""
    normal = _normal_polynomial(a)
    s, t = _lattice(SINGULAR_LATTICE)
    s, t = np.concatenate([s, [0, 1, 0]]), np.concatenate([t, [0, 0, 1]])
    values = np.linalg.norm(normal(s, t), axis=1)
    scale = values.max()
    # no zero anywhere when |n| stays above 1e-9 scale between the lattice points: every point
    # of the triangle is within 0.75 / SINGULAR_LATTICE of a centroid (sqrt(5)/3 of a cell's
    # leg), and |n(p) - n(q)| <= max ||J||_F |p - q|, the Jacobian J = (n_u, n_v) being affine
    # in (u, v) (its Frobenius norm convex: largest at a corner)
    corners = IDENTITY_TRIANGLE
    lipschitz = np.sqrt(np.max(np.sum(_normal_derivatives(a, corners[:, 0], corners[:, 1]) ** 2,
                                      axis=(0, 2))))
    if values.min() - lipschitz * 0.75 / SINGULAR_LATTICE > 1e-9 * scale:
        return None
    start = np.argsort(values)[:4]
    u, v = s[start], t[start]
    for _ in range(30):
        au = 2 * a["20"] * u[:, None] + a["11"] * v[:, None] + a["10"]
        av = a["11"] * u[:, None] + 2 * a["02"] * v[:, None] + a["01"]
        n = cross(au, av)
        nu, nv = _normal_derivatives(a, u, v)
        jtj = np.array([[np.sum(nu * nu, 1), np.sum(nu * nv, 1)],
                        [np.sum(nu * nv, 1), np.sum(nv * nv, 1)]]).transpose(2, 0, 1)
        jtr = -np.column_stack([np.sum(nu * n, 1), np.sum(nv * n, 1)])
        step = (np.linalg.pinv(jtj) @ jtr[..., None])[..., 0]  # singular J^T J: least norm
        u = np.clip(u + step[:, 0], 0, 1)
        v = np.clip(v + step[:, 1], 0, 1 - u)
    left = np.linalg.norm(normal(u, v), axis=1)
    best = np.argmin(left)
    return np.array([u[best], v[best]]) if left[best] < 1e-9 * scale else None


def _normal_derivatives(a, u, v):
    """d n / du, d n / dv of n = a_u x a_v (Eq. 5) at the points (u, v): shape (2, N, 3)."""
    u, v = np.asarray(u, float)[:, None], np.asarray(v, float)[:, None]
    au = 2 * a["20"] * u + a["11"] * v + a["10"]
    av = a["11"] * u + 2 * a["02"] * v + a["01"]
    return np.array([cross(2 * a["20"], av) + cross(au, a["11"]),
                     cross(a["11"], av) + cross(au, 2 * a["02"])])


def _contact(a, lines):
    """Where the closed domain meets parabolic lines: None, or {'points': (n, 2), 'edge': bool}
    (a whole edge on a line: the Gauss image is a biangle; a vertex only: a cusp). More than
    one line touching -> 'split'."""
    touched = [n for n, line in enumerate(lines)
               if np.min(np.abs(_line_values(line, IDENTITY_TRIANGLE))) < LINE_TOLERANCE * 10]
    if not touched:
        return None
    if len(touched) > 1:
        return "split"
    line = lines[touched[0]]
    on = np.abs(_line_values(line, IDENTITY_TRIANGLE)) < LINE_TOLERANCE * 10
    corners = IDENTITY_TRIANGLE[on]
    if len(corners) >= 2:
        p = np.linspace(0, 1, 17)[:, None]
        return {"points": corners[0] + p * (corners[1] - corners[0]), "edge": True}
    return {"points": corners, "edge": False}


def _split4(patch):
    return [(_restricted(patch, tri), tri) for tri in QUARTERS]


def _offset_subpatch(sub, distance, depth=0, lines=None, cone_trims=True):
    """Algorithms 2 and 3 for one sub-patch without interior parabolic points: list of
    (cover, gauss_image, degree, kept pieces, lost parts, cones, sub-patch). The cover is the
    angle at a touching parabolic line's normal (an edge on it: biangle; a corner: cusp) or the
    circumscribed triangle; each candidate is checked on samples of the sub-patch (its normals
    must land inside the cover and the trim, and map back to their own (u, v)). When none
    gives pieces with positive weights all over the trim, a parabolic line close by (or at a
    corner) is used: the sub-patch is offset as part of the larger patch over a triangle with
    an edge on that line (_extended_triangle; Case 2 of Algorithm 2 applies to it, and the
    factor (1 - s - t) of (36) divides out, Example 2), trimmed to the sub-patch by the
    base-point trims (base_trims). Then an angle cover whose Q is regular on the pole edge
    only relative to that edge (_pole_edge_regular), then the sub-patch is split in four (up
    to MAX_SPLITS times). `lines`: the parabolic lines in the sub-patch's coordinates, carried
    from the patch Algorithm 1 cut (lines_in_triangle); recomputed from the sub-patch when not
    given.
    cone_trims: as _covers."""
    a = power_coefficients(sub)
    if lines is None:
        lines = parabolic_lines(parabolic_polynomial(a))
    deferred = []
    valid = _covers(sub, lines, distance, deferred=deferred, cone_trims=cone_trims)
    if valid and not valid[-1][4]:
        return valid[-1:]
    for extended in (_extended_triangles(lines) if depth <= 1 else []):
        big = _restricted(sub, extended, name=f"{sub.name}/extended")
        more = _covers(big, lines_in_triangle(lines, extended), distance, extended,
                      cone_trims=cone_trims)
        if more and not more[-1][4]:
            return more[-1:]
        valid += more
    # an angle cover regular on its pole edge relative to the edge (a thin sub-triangle along
    # a parabolic line, _pole_edge_regular) before splitting or leaving parts out
    for deferred_entry in deferred:
        entry = deferred_entry()
        if not entry[4]:
            return [entry]
    if valid and depth >= MAX_SPLITS:
        return [min(valid, key=lambda v: sum(_area(x) for x in v[4]))]
    if depth >= MAX_SPLITS:  # nearly developable next to a parabolic line: left out, flagged
        return [("left out", sub)]
    if not valid and _aspect(sub.meta.get("domain_triangle", IDENTITY_TRIANGLE)) < NEEDLE_ASPECT:
        # no cover passes its checks on a needle: its quarters are needles of its shape, whose
        # reparameterisation (36) is as ill-conditioned (Blender's torus, triangle 21: a
        # needle of width 5e-6 along a parabolic line, whose 256 quarters at depth 4 all
        # failed in 7 s): left out at once, flagged
        return [("left out", sub, "needle")]
    return [piece for part, triangle in _split4(sub) for piece in
            _offset_subpatch(part, distance, depth + 1, lines_in_triangle(lines, triangle),
                             cone_trims)]


def _aspect(triangle):
    """2 area / (longest edge)^2 of a triangle ((3, 2) vertices): its width over its length,
    sqrt(3) / 2 for an equilateral one, 0 for a degenerate one."""
    triangle = np.asarray(triangle, float)
    longest = max(np.sum((triangle[a] - triangle[b]) ** 2) for a, b in ((0, 1), (1, 2), (2, 0)))
    return 2 * _area(triangle) / longest if longest > 0 else 0.0


def _pole_edge_regular(cover, base, samples=33, relative_to="cover"):
    """For an angle cover: Q = b^T D b / (1 - s - t) (36, the factor divided out) keeps away
    from 0 on the edge s + t = 1 (the pole, the parabolic line's normal): there the base map
    runs along the parabolic line, and where Q vanishes too (the parabolic conic singular at
    the pole, Remark 9) the piece's denominator Q^2 w_b vanishes on the edge and its base
    points run off. Relative to Q's size on the cover; always True for a triangle cover.

    relative_to="edge": one sign on the edge and |Q| above POLE_EDGE_RATIO of its largest
    value on the edge itself. The homogeneous Q grows like |xi_h|^4 towards the angle's
    vertex, far out in the plane (33) when the Gauss image is small and close to the pole, so
    on a thin sub-triangle along a parabolic line Q on the edge can be 4e-8 of Q at the vertex
    without vanishing anywhere (Blender's torus, triangles 11, 21, 27, 37, 59: Algorithm 1's
    strips between a parabolic line and the edge u + v = 1): such covers are regular, and
    _offset_subpatch takes them before splitting the sub-patch (where the criterion relative
    to the cover made it split MAX_SPLITS times and leave parts out)."""
    if cover["kind"] != "angle":
        return True
    nu, nv, q, k = base
    edge = _fixed_values(q, k, "edge", samples - 1)
    if relative_to == "edge":
        return bool((np.all(edge > 0) or np.all(edge < 0))
                    and np.abs(edge).min() > POLE_EDGE_RATIO * np.abs(edge).max())
    return bool(np.abs(edge).min()
                > POLE_EDGE_RATIO * np.abs(_fixed_values(q, k, "lattice", 12)).max())


def _extended_triangles(lines):
    """Triangles T' containing the domain triangle, with one edge on a parabolic line that
    does not cross the domain and no line crossing T' (in the sub-patch's (u, v), CCW like
    the domain), to offset the sub-patch as a part of the patch over T' (Case 2 of
    Algorithm 2). A line close by or through a corner: the two edges from the vertex
    farthest from the line prolonged to it (the smallest such T' of at most EXTENSION_AREA
    times the domain's area). An edge on a line: the opposite vertex moved away from the line
    along the median, the triangle EXTENSION_STRETCH times higher (a tiny triangle cut off at
    a corner by Algorithm 1 has a tiny Gauss image next to the parabolic normal, where
    b^T D b is too small to certify positive weights; a larger one's is well apart)."""
    out = []
    for line in lines:
        values = _line_values(line, IDENTITY_TRIANGLE)
        if values.max() > LINE_TOLERANCE and values.min() < -LINE_TOLERANCE:
            continue
        values = values * np.sign(values[np.argmax(np.abs(values))])
        on = values < LINE_TOLERANCE * 10
        if on.sum() != 2:
            continue
        apex = int(np.argmax(values))
        middle = IDENTITY_TRIANGLE[on].mean(axis=0)
        for stretch in EXTENSION_STRETCH:
            triangle = IDENTITY_TRIANGLE.copy()
            triangle[apex] = middle + stretch * (IDENTITY_TRIANGLE[apex] - middle)
            if not any(_line_values(other, triangle).max() > LINE_TOLERANCE
                       and _line_values(other, triangle).min() < -LINE_TOLERANCE
                       for other in lines):
                out.append(triangle)
    best = _prolonged_triangle(lines)
    return ([best] if best is not None else []) + out


def _prolonged_triangle(lines):
    best = None
    for line in lines:
        values = _line_values(line, IDENTITY_TRIANGLE)
        if values.max() > LINE_TOLERANCE and values.min() < -LINE_TOLERANCE:
            continue
        values = values * np.sign(values[np.argmax(np.abs(values))])
        apex = int(np.argmax(values))
        if np.sum(values < LINE_TOLERANCE * 10) >= 2:
            continue                                   # an edge on it already
        corners = [IDENTITY_TRIANGLE[apex]]
        area = 1.0
        others = ((apex + 1) % 3, (apex + 2) % 3)
        if min(values[apex] - values[j] for j in others) <= LINE_TOLERANCE:
            continue                                   # an edge parallel to the line
        for j in others:
            scale = values[apex] / (values[apex] - values[j])
            corners.append(IDENTITY_TRIANGLE[apex] + scale * (IDENTITY_TRIANGLE[j]
                                                              - IDENTITY_TRIANGLE[apex]))
            area *= scale
        triangle = np.array(corners)
        if area > EXTENSION_AREA:
            continue
        crossing = any(_line_values(other, triangle).max() > LINE_TOLERANCE
                       and _line_values(other, triangle).min() < -LINE_TOLERANCE
                       for other in lines)
        if not crossing and (best is None or area < best[0]):
            best = (area, triangle)
    return None if best is None else best[1]


def _covers(sub, lines, distance, extended=None, deferred=None, cone_trims=True):
    """The covers of Algorithm 2 tried on `sub` (the angle at a touching parabolic line, the
    circumscribed triangle), each with its convolution and trims (Algorithm 3) and its pieces
    made positive; the list ends early at the first that loses no part. extended: the
    triangle (in the original sub-patch's (u, v)) that `sub` extends the original over; the
    trims then keep the base points inside the original (base_trims). deferred: a list that
    receives, for each angle cover whose Q is regular on the pole edge only relative to the
    edge (_pole_edge_regular), a function giving its entry. cone_trims=False: all four exact
    base-point trims (base_trims) and no cone trims (39), whose plane or quadric is fitted to
    the edge's normals (exact_poles: edges through a singular corner, where |a_u x a_v| is
    small, leave the fit 1e-12 off it)."""
    a = power_coefficients(sub)
    contact = _contact(a, lines)
    normal = _normal_polynomial(a)
    attempts = []
    if isinstance(contact, dict):
        # the angle with its rays scaled to its vertex's distance (_balanced_angle): Blender's
        # torus at 16 x 20, triangles 3, 29, 541 ...: 6-17 positive-weight pieces, a piece
        # without area or 26 of 861 offset points left uncovered with unit rays; 3 pieces,
        # exact and covering, balanced
        angle = _angle_cover(normal, a, contact, d_matrices(a)[0])
        if angle is not None and _rescaled(angle):
            attempts.append(lambda: _balanced_angle(angle))
        attempts.append(lambda: angle)
    if contact is None or (isinstance(contact, dict) and not contact["edge"]):
        attempts.append(lambda: _triangle_cover(normal, _unit(normal(1 / 3, 1 / 3))))
    if contact == "split":
        return []
    cones = normal_cones(a)
    gauss = "biangle" if isinstance(contact, dict) and contact["edge"] else "triangle"
    slack = trim_slack(sub, extended)
    # a thin sub-triangle's cones (38) are fitted to nearly collinear edge normals and dip
    # 2e-9 below 0 on their own edge between samples (Blender's torus at 16 x 20, triangle
    # 348: a strip of width 5e-5 along a parabolic line): the exact base-point trims instead
    # the same for a tiny one (its edge normals nearly one: Blender's torus at 16 x 20,
    # triangle 738: a corner cut off at 1e-4 by a parabolic line, |xi| = 5e4)
    own = np.asarray(sub.meta.get("domain_triangle", IDENTITY_TRIANGLE), float)
    if _aspect(own) < THIN_ASPECT or np.ptp(own, axis=0).max() < THIN_ASPECT:
        cone_trims = False

    def entry(cover, trims, x, w, degree, base):
        sound = _sound_cone_trims(sub, cover, trims)
        trims = sound + base_trims(a, cover, base, sound, extended=extended,
                                   every=len(sound) < len(trims) or not cone_trims
                                   or _rescaled(cover),
                                   slack=slack)
        homogeneous = _signed_homogeneous(sub, cover, x, w, degree)
        if _orientation(sub, cover, homogeneous, degree) < 0:
            cover, homogeneous, trims, base = _swap_st(cover, homogeneous, degree, trims, base)
        kept, lost = _trimmed_pieces(homogeneous, degree, trims, base,
                                     lambda: _outline(normal, cover))
        return cover, gauss, degree, kept, lost, cones, sub

    def construction(cover):
        """Trims (39) and convolution (37) of a cover, or None if it fails the checks."""
        bn, _ = sphere_numerators(cover)
        trims = [cone_trim(cone, bn, cover["kind"] == "angle") for cone in cones
                 if cone is not None and cone_trims]
        x, w, degree, base = convolution(a, cover, distance)
        if _rescaled(cover) and not _convolution_holds(a, cover, x, w, degree, base,
                                                       distance):
            return None
        return (cover, trims, x, w, degree, base) if _cover_checks(sub, cover, trims,
                                                                   base) else None

    def edge_regular_entry(made):
        """The entry of an angle cover regular on its pole edge only relative to the edge:
        made with the angle's rays scaled to the vertex's distance first (_balanced_angle),
        the same region of the sphere with its homogeneous coordinates of one size."""
        balanced = construction(_balanced_angle(made[0]))
        if balanced is not None and _pole_edge_regular(balanced[0], balanced[5]):
            result = entry(*balanced)
            if not result[4]:
                return result
        return entry(*made)

    valid = []
    for attempt in attempts:
        cover = attempt()
        if cover is None:
            continue
        made = construction(cover)
        if made is None:
            continue
        if not _pole_edge_regular(cover, made[5]):
            if deferred is not None and _pole_edge_regular(cover, made[5], relative_to="edge"):
                deferred.append(lambda made=made: edge_regular_entry(made))
            continue
        valid.append(entry(*made))
        if not valid[-1][4]:
            break
    return valid


def _rescaled(cover):
    """An angle cover whose rays _balanced_angle scales (its vertex beyond BALANCE_FROM):
    base_trims' lattice of samples lands elsewhere on it, and on Blender's sphere's pole triangle
    (SPHERE_3) missed where the cone trims let base points at u = -0.63 through; such covers
    keep all base-point trims."""
    return (cover["kind"] == "angle"
            and float(np.linalg.norm(cover["vertices"][2])) > BALANCE_FROM)


def _convolution_holds(a, cover, x, w, degree, base, distance, steps=6):
    """Whether the convolution's numerators X / W (37) are a(u_b, v_b) + d b at interior
    lattice points of the cover, 1e-9 of the patch's size: with balanced rays (_balanced_angle)
    they were 4e-6 off on Blender's torus (4 x 4, triangle 10, vertex at 27: coefficients of
    size |v|^8 cancelling), and such a cover is not taken (its unit-ray one is tried next)."""
    i, j = np.indices((steps + 1, steps + 1))
    keep = (i > 0) & (j > 0) & (i + j < steps)
    s, t = i[keep] / steps, j[keep] / steps
    nu, nv, q, k = base
    bn, wb = sphere_numerators(cover)
    with np.errstate(all="ignore"):
        den = evaluate_bernstein(q, k, s, t)
        u, v = evaluate_bernstein(nu, k, s, t) / den, evaluate_bernstein(nv, k, s, t) / den
        b = evaluate_bernstein(bn, 2, s, t) / evaluate_bernstein(wb, 2, s, t)[:, None]
        point = (np.outer(u * u, a["20"]) + np.outer(u * v, a["11"]) + np.outer(v * v, a["02"])
                 + np.outer(u, a["10"]) + np.outer(v, a["01"]) + a["00"] + distance * b)
        made = evaluate_bernstein(x, degree, s, t) / evaluate_bernstein(w, degree, s, t)[:, None]
    size = sum(float(np.linalg.norm(a[key])) for key in a) + abs(distance)
    error = np.linalg.norm(made - point, axis=1)
    return bool(np.all(np.isfinite(error)) and np.all(error < 1e-9 * size))


def _outline(normal, cover):
    """(s, t) in the cover of the sub-patch's boundary normals (BOUNDARY_SAMPLES per edge),
    those finite and inside the (s, t) triangle (an angle's pole edge is left out)."""
    with np.errstate(all="ignore"):
        s, t = cover_coordinates(cover, _boundary_normals(normal)[0])
    keep = (np.isfinite(s) & np.isfinite(t) & (s >= 0) & (t >= 0) & (s + t <= 1))
    return np.column_stack([s[keep], t[keep]])


def _balanced_angle(cover):
    """The angle cover with its rays e1, e2 scaled to the length |v| of its vertex v:
    xi = v + (s |v| e1 + t |v| e2) / w covers the same angle (a projective reparameterisation
    of the (s, t) triangle), but its homogeneous xi_h = s |v| e1 + t |v| e2 + w v and weight
    omega^2 + |xi_h|^2 (35) keep one order of size from the pole edge (w = 0) to the vertex
    (w = 1), where with unit rays they grow like |v|^2 (|v| is large when the Gauss image is
    small and near the pole): b^T D b and the offset's denominator (37) then span some 20
    orders of magnitude and their signs are no longer certified by their coefficients."""
    if cover is None:
        return None
    e1, e2, vertex = (np.asarray(v, float) for v in cover["vertices"])
    e1, e2 = e1 / np.linalg.norm(e1), e2 / np.linalg.norm(e2)     # idempotent
    scale = max(float(np.linalg.norm(vertex)), 1.0)
    return dict(cover, vertices=[(scale * e1).tolist(), (scale * e2).tolist(),
                                 vertex.tolist()])


def _cover_checks(sub, cover, trims, base, steps=12):
    """The sub-patch's normals at interior lattice points lie in the cover's triangle and
    inside the trim, and the reparameterisation (36) takes them back to their (u, v)."""
    i, j = np.indices((steps + 1, steps + 1))
    keep = (i > 0) & (j > 0) & (i + j < steps)
    u, v = i[keep] / steps, j[keep] / steps
    normals = _unit(_normal_polynomial(power_coefficients(sub))(u, v))
    with np.errstate(all="ignore"):
        s, t = cover_coordinates(cover, normals)
        if not np.all(np.isfinite(s) & np.isfinite(t)):
            return False
        if np.any((s < 0) | (t < 0) | (s + t > 1)):
            return False
        if any(np.any(g.values(s, t) < 0) for g in trims):
            return False
        nu, nv, q, k = base
        den = evaluate_bernstein(q, k, s, t)
        ub, vb = evaluate_bernstein(nu, k, s, t) / den, evaluate_bernstein(nv, k, s, t) / den
    # the round trip within 1e-6 of the input patch's (u, v) and 1e-3 of the sub-patch's own:
    # near a parabolic line (36) inverts a Gauss map whose derivative is nearly singular
    # across the line, and on a strip 1e-4 wide along it (Blender's torus at 16 x 20,
    # triangle 611) its rounding reaches 2e-6 of the strip's own width (2e-10 of the patch),
    # which an absolute 1e-6 there rejected, splitting the strip into 30 flagged pieces
    tri = np.asarray(sub.meta.get("domain_triangle", IDENTITY_TRIANGLE), float)
    jac = np.column_stack([tri[0] - tri[2], tri[1] - tri[2]])
    local = np.vstack([ub - u, vb - v])
    return bool(np.all(np.abs(local) < 1e-3) and np.all(np.abs(jac @ local) < 1e-6))


def _base_map_in_patch(base, sub_triangle):
    """u_b, v_b numerators in the input patch's (u, v): u = T0u u' + T1u v' + T2u w'."""
    nu, nv, q, k = base
    tri = np.asarray(sub_triangle, float)
    wq = q - nu - nv
    return {"degree": k, "u": (tri[0, 0] * nu + tri[1, 0] * nv + tri[2, 0] * wq).tolist(),
            "v": (tri[0, 1] * nu + tri[1, 1] * nv + tri[2, 1] * wq).tolist(), "w": q.tolist()}


def base_parameters(piece, s, t):
    """(u, v) in the base patch of the offset piece's points at (s, t) (the construction's
    reparameterisation (36)); the piece's point is a(u, v) + d N(u, v)."""
    base = piece.meta["base_map"]
    k = base["degree"]
    q = evaluate_bernstein(np.array(base["w"]), k, s, t)
    return (evaluate_bernstein(np.array(base["u"]), k, s, t) / q,
            evaluate_bernstein(np.array(base["v"]), k, s, t) / q)


def cover_parameters(piece, normals):
    """(s, t) of the piece whose covering-sphere point is each unit normal (N, 3), in the
    piece's own parameters (its cover triangle may be a part of the covering patch's)."""
    s, t = cover_coordinates(piece.meta["cover"], normals)
    tri = np.asarray(piece.meta["cover_triangle"], float)
    local = np.linalg.solve(np.column_stack([tri[0] - tri[2], tri[1] - tri[2]]),
                            np.column_stack([s, t]).T - tri[2][:, None])
    return local[0], local[1]


def _planar_offset(patch, normal, distance, source_patch, name):
    meta = {"role": "offset", "method": "exact", "source_patch": source_patch,
            "gauss_image": "point", "degree": 2, "distance": distance, "planar": True,
            "source": [patch.name]}
    return [TriangularBezier.canonical(2, patch.points + distance * normal, name=name,
                                       meta=meta)]


def offset_patch(patch, distance, source_patch=0, name=None):
    """The exact one-sided offset a + d N of a non-developable quadratic polynomial patch, as
    rational triangular Bezier pieces with trims (Bastl Algorithms 1-3); a planar patch's offset
    is the translated patch; one whose normal depends on one affine parameter (a parabolic
    cylinder, a collapsed spline's pole wedge) through its profile parabola's rational unit
    normal (exact_poles.one_parameter_offset, degree 6); one with a singular corner (at a
    collapsed pole) by Algorithms 1-3 around a corner triangle whose cover holds the corner's
    arc of limit normals (exact_poles.corner_offset); another developable one (a cone) or
    another singular point is refused (InputError)."""
    _check_patch(patch)
    name = name or f"{patch.name}.offset"
    started = time.perf_counter()
    normal = _planar_normal(patch)
    if normal is not None:
        return _planar_offset(patch, normal, float(distance), source_patch, name)
    base = TriangularBezier.canonical(2, patch.points, name=patch.name)
    a = power_coefficients(base)
    from . import exact_poles  # one-parameter normals (cylinders, pole wedges), pole corners
    form = exact_poles.one_parameter_normal(a)
    if form is not None:
        pieces = exact_poles.one_parameter_offset(patch, a, form, float(distance),
                                                  source_patch, name)
        return _finish_pieces(patch, pieces, [], [], [], [], started, name)
    corner = exact_poles.singular_corner(a)
    if corner is not None:
        pieces, left_out, needles = exact_poles.corner_offset(patch, base, a, corner,
                                                              float(distance), source_patch,
                                                              name)
        return _finish_pieces(patch, pieces, left_out, needles, [], [], started, name)
    poly = parabolic_polynomial(a)
    if not np.any(poly):
        raise InputError(f"{patch.name}: the patch is developable (Gaussian curvature 0) "
                         f"and not a parabolic cylinder; the exact method needs a "
                         f"non-developable quadratic patch or a parabolic cylinder")
    singular = _singular_point(a)
    if singular is not None:
        raise InputError(f"{patch.name}: singular point (a_u x a_v = 0) at (u, v) = "
                         f"({singular[0]:.6g}, {singular[1]:.6g}) in the domain")
    lines = parabolic_lines(poly)
    triangles = subdivide_along_parabolic_lines(lines)                 # Algorithm 1
    tiny = [tri for tri in triangles if _area(tri) < SLIVER_AREA * 0.5]
    triangles = [tri for tri in triangles if _area(tri) >= SLIVER_AREA * 0.5]
    pieces, left_out, needles = _subpatch_pieces(patch, base, triangles, lines, float(distance),
                                                 source_patch, name)
    return _finish_pieces(patch, pieces, left_out, needles, tiny, lines, started, name)


def _subpatch_pieces(patch, base, triangles, lines, distance, source_patch, name, first=0,
                     cone_trims=True):
    """Algorithms 2-3 (_offset_subpatch) for the sub-patches of `base` over `triangles`
    (Algorithm 1's, in its (u, v)), numbered from `first`: the pieces, the parts left out and
    the needles left out (NEEDLE_ASPECT). cone_trims: as _covers."""
    subs = [base] if len(triangles) == 1 and np.array_equal(
        triangles[0], IDENTITY_TRIANGLE) else [_restricted(base, tri) for tri in triangles]
    pieces, left_out, needles = [], [], []
    for sub_number, (sub, triangle) in enumerate(zip(subs, triangles), start=first):
        for result in _offset_subpatch(sub, distance, lines=lines_in_triangle(lines, triangle),
                                       cone_trims=cone_trims):
            if result[0] == "left out":
                (needles if result[2:] == ("needle",) else left_out).append(result[1])
                continue
            cover, gauss, degree, kept, lost, cones, part = result
            pieces += _make_pieces(patch, cover, gauss, degree, kept, lost, cones, part,
                                   distance, source_patch, name, sub_number)
    return pieces, left_out, needles


def _finish_pieces(patch, pieces, left_out, needles, tiny, lines, started, name):
    """The pieces' flags (parts left out, slivers), time per piece and names."""
    if not pieces:
        raise InputError(f"{patch.name}: no covering patch of the Gauss image found after "
                         f"{MAX_SPLITS} subdivisions (nearly developable patch?)")
    seconds = time.perf_counter() - started
    def share(parts):
        return sum(_area(np.asarray(part.meta.get("domain_triangle", IDENTITY_TRIANGLE),
                                    float)) * 2 for part in parts)
    lost_area = share(left_out)
    for piece in pieces:
        if left_out:
            piece.meta.setdefault("flags", []).append(
                f"{len(left_out)} part(s) next to a parabolic line (area {lost_area:.1e} of "
                f"the triangle) left out: no cover with positive weights after {MAX_SPLITS} "
                f"subdivisions")
        if needles:
            piece.meta.setdefault("flags", []).append(
                f"{len(needles)} needle(s) next to a parabolic line (width below "
                f"{NEEDLE_ASPECT:.0e} of their length, area {share(needles):.1e} of the "
                f"triangle) left out: no cover passes its checks")
        piece.meta["seconds"] = seconds / len(pieces)
        if tiny:
            piece.meta.setdefault("flags", []).append(
                f"{len(tiny)} sliver(s) cut off by a parabolic line passing "
                f"{min(np.abs(_line_values(line, IDENTITY_TRIANGLE)).min() for line in lines):.1e}"
                f" from a corner (area {sum(_area(t) for t in tiny) * 2:.1e} of the triangle) "
                f"left out")
    for number, piece in enumerate(pieces):
        piece.name = name if len(pieces) == 1 else f"{name}.{number}"
    return pieces


# ================================================================ parabolic cylinders

def cylinder_parameters(piece, patch, u, v):
    """(s, t) of a parabolic cylinder's offset piece at the base parameters (u, v)
    (exact_poles.one_parameter_parameters: the cylinder is a patch with a one-parameter
    normal)."""
    from .exact_poles import one_parameter_parameters
    return one_parameter_parameters(piece, np.asarray(u, float), np.asarray(v, float))


def _orientation(part, cover, homogeneous, degree):
    """Sign of (c_s x c_t) . N at the covering parameters of the sub-patch's centre normal N:
    positive when the offset patch's own normal points the base's way."""
    centre_normal = np.atleast_2d(_unit(_normal_polynomial(power_coefficients(part))(1 / 3,
                                                                                      1 / 3)))
    s0, t0 = cover_coordinates(cover, centre_normal)
    ders = derivative_values(homogeneous, degree, s0, t0, 1)
    w = ders[..., -1:]
    cs = (ders[1, 0, :, :-1] * w[0, 0] - ders[0, 0, :, :-1] * w[1, 0]) / w[0, 0] ** 2
    ct = (ders[0, 1, :, :-1] * w[0, 0] - ders[0, 0, :, :-1] * w[0, 1]) / w[0, 0] ** 2
    return float(cross(cs, ct)[0] @ centre_normal[0])


def _swap_st(cover, homogeneous, degree, trims, base):
    """The same construction with s and t exchanged (coefficient (i, j, k) <- (j, i, k), the
    cover's s and t vertices swapped): reverses the offset patch's orientation."""
    def swap(coeffs, n):
        idx = canonical_indices(n)
        return coeffs[canonical_positions(idx[:, [1, 0, 2]], n)]
    cover = dict(cover)
    vertices = list(cover["vertices"])
    vertices[0], vertices[1] = vertices[1], vertices[0]
    cover["vertices"] = vertices
    omega = list(cover["omega"])
    omega[0], omega[1] = omega[1], omega[0]
    cover["omega"] = omega
    nu, nv, q, k = base
    return (cover, swap(homogeneous, degree),
            [TrimPolynomial.canonical(g.degree, swap(g.coeffs, g.degree)) for g in trims],
            (swap(nu, k), swap(nv, k), swap(q, k), k))


def _signed_homogeneous(part, cover, x, w, degree):
    """(X, W) with W > 0 at the covering parameters of the sub-patch's centre normal, scaled
    to max |W| = 1."""
    centre_normal = _unit(_normal_polynomial(power_coefficients(part))(1 / 3, 1 / 3))
    s0, t0 = cover_coordinates(cover, centre_normal)
    sign = np.sign(evaluate_bernstein(w, degree, s0, t0)[0])
    homogeneous = np.column_stack([x, w]) * sign
    return homogeneous / np.max(np.abs(homogeneous[:, -1]))


def _make_pieces(patch, cover, gauss, degree, kept, lost, cones, part, distance,
                 source_patch, name, sub_number):
    ratio = _cover_ratio(cover, _full_trims(cover, cones))
    flags = []
    if lost:
        flags.append(f"denominator not positive on {len(lost)} small parts of the covering "
                     f"triangle near its trim: those parts are left out")
    sub_triangle = part.meta.get("domain_triangle", IDENTITY_TRIANGLE.tolist())
    out = []
    for triangle, hom, piece_trims, piece_base in kept:
        if not _has_area(piece_trims):
            continue
        meta = {"role": "offset", "method": "exact", "source_patch": source_patch,
                "gauss_image": gauss, "degree": degree, "distance": distance,
                "source": [patch.name], "subpatch": sub_number,
                "subpatch_triangle": np.asarray(sub_triangle).tolist(),
                "cover": cover, "cover_triangle": np.asarray(triangle).tolist(),
                "cover_ratio": ratio,
                "cones": [None if c is None else [c[0], np.asarray(c[1]).tolist()]
                          for c in cones],
                "base_map": _base_map_in_patch(piece_base, sub_triangle)}
        if flags:
            meta["flags"] = list(flags)
        out.append(TriangularBezier.canonical(degree, hom[:, :-1] / hom[:, -1:], hom[:, -1],
                                              trim=piece_trims, name=name, meta=meta))
    return out


def _has_area(trims, steps=AREA_STEPS):
    """Whether a piece's trimmed domain has points inside: some point of a barycentric lattice
    (steps per edge, and the centroids of its cells) where every trim is >= 0. A piece whose
    trim holds none of them is not made (its area is below about 1 / steps^2 of the cover
    triangle's; typically an edge or a corner of D_c (39) that the positive-weight
    subdivision cut a triangle through)."""
    return bool(np.any(_trims_hold(trims, "both", steps)))


def _full_trims(cover, cones):
    bn, _ = sphere_numerators(cover)
    return [cone_trim(cone, bn, cover["kind"] == "angle") for cone in cones if cone is not None]


def _cover_ratio(cover, trims):
    """Share of the covering patch's spherical area that the Gauss image fills (sphere_area
    of the trimmed part over the whole: one evaluation of the area elements for both)."""
    jac = _area_elements(cover, AREA_RESOLUTION)
    scale = 0.5 / AREA_RESOLUTION ** 2
    total = float(np.sum(jac) * scale)
    inside = _trims_hold(trims, "centroids", AREA_RESOLUTION)
    return float(np.sum(jac * inside) * scale) / total if total > 0 else 0.0


# ================================================================ the method's entry point

def offset_entities(entities, distance, tolerance=None, grid=None, progress=None, **options):
    """The `exact` method: quadratic TriangularBezier inputs are offset exactly; a
    BSplineSurface is first approximated by the C1 quadratic spline (Section 5,
    quadratic_spline.approximate) whose triangles are listed first, then their offsets, each
    offset's meta['source_patch'] being the index of its triangle in the output.

    Error figures of each offset piece (the one meaning of DESIGN.md: the distance from the
    exact offset O = S + d N of the entity given, both ways; fitting.OffsetDistance.meta):
    - of a quadratic patch given: max_error, max_error_to_offset, max_error_from_offset all 0
      and error_measure "exact" (the pieces ARE its exact offset, Algorithms 1-3);
    - of a B-spline surface's spline: measured against the offset of the ORIGINAL surface
      (measure_pieces: the pieces sampled inside their trims to their nearest points on O, and
      O on a dense grid to the nearest piece; error_measure "sampled"): not the spline's own
      distance from the surface, since offsets of nearby surfaces differ also by d times the
      difference of their normals. That distance is kept as spline_distance (the triangle's
      distance from the surface, quadratic_spline.patch_distance_errors). A piece farther
      than the tolerance from O is flagged; with no tolerance given, the default one (1e-3 of
      the surface's bounding-box diagonal, meta tolerance_default) is measured and flagged.

    The grid of the spline: `grid` when given; else, with a tolerance, the one the tolerance
    asks for (quadratic_spline.adaptive_grid: the spline's exact offset within the tolerance
    of O, sampled by nearest points both ways); else quadratic_spline.default_grid."""
    from ...splines.bspline import BSplineSurface, default_tolerance
    if options:
        raise InputError(f"offset method 'exact' does not take the option(s) "
                         f"{', '.join(sorted(options))} (it takes grid)")
    results = []
    total = len(entities)
    for number, entity in enumerate(entities):
        if isinstance(entity, BSplineSurface):
            try:
                from . import quadratic_spline
            except ImportError:
                raise InputError(f"{entity.name}: the exact method's quadratic spline "
                                 f"approximation of B-spline surfaces is not available "
                                 f"yet") from None
            own_tolerance = default_tolerance(entity) if tolerance is None else tolerance
            # A tolerance given chooses the grid (quadratic_spline.adaptive_grid); the default
            # one is only measured and flagged (grids that meet it take minutes today).
            triangles = quadratic_spline.approximate(entity, grid=grid, tolerance=tolerance,
                                                     distance=distance)
            first = len(results)
            results += triangles
            pieces = []
            for index, triangle in enumerate(triangles):
                pieces += _offset_with_meta(triangle, distance, own_tolerance, first + index,
                                            [entity.name])
                if progress is not None:
                    progress((number + (index + 0.9) / len(triangles)) / total,
                             f"{entity.name}: triangle {index + 1}/{len(triangles)}")
            measure_pieces(entity, distance, pieces, triangles,
                           [p.meta["source_patch"] - first for p in pieces], own_tolerance)
            if tolerance is None:
                for piece in pieces:
                    piece.meta["tolerance_default"] = "1e-3 of the bounding-box diagonal"
            results += pieces
            if progress is not None:
                progress((number + 1) / total, f"{entity.name}: distance from its exact offset")
        elif isinstance(entity, TriangularBezier):
            results += _offset_with_meta(entity, distance, tolerance, number, [entity.name])
            if progress is not None:
                progress((number + 1) / total, f"{entity.name}: offset")
        else:
            raise InputError(f"{getattr(entity, 'name', entity)}: the exact method offsets "
                             f"quadratic triangular patches and B-spline surfaces, not "
                             f"{type(entity).__name__}")
    return results


def _offset_with_meta(patch, distance, tolerance, source_patch, source):
    """Offset pieces are exact for their quadratic patch (max_error 0, error_measure "exact").
    The offset of a patch approximating a B-spline surface (Section 5) is exact for the
    approximation, not for the surface: its error figures are measured against the surface's
    own offset afterwards (measure_pieces); until then it has none."""
    pieces = offset_patch(patch, distance, source_patch=source_patch)
    spline = patch.meta.get("role") == "approximation"
    for piece in pieces:
        piece.meta.update({"method": "exact", "distance": distance, "tolerance": tolerance,
                           "source": source, "exact_for": patch.name})
        if spline:
            piece.meta["spline_distance"] = float(patch.meta["spline_distance"])
        else:
            piece.meta.update({"max_error": 0.0, "max_error_to_offset": 0.0,
                               "max_error_from_offset": 0.0, "error_measure": "exact"})
    return pieces


def surface_parameters(piece, triangle, s, t):
    """(u, v) of the original surface that an offset piece's points at (s, t) stand for: the
    piece's base parameters in its quadratic triangle (the reparameterisation (36),
    base_parameters; a planar triangle's offset is the triangle moved: its own (s, t)), mapped
    by the triangle's domain_triangle, (u, v) = s T0 + t T1 + (1 - s - t) T2 (quadratic_spline
    triangle order), clipped to the surface's domain."""
    s, t = np.asarray(s, float), np.asarray(t, float)
    a, b = base_parameters(piece, s, t) if "base_map" in piece.meta else (s, t)
    corners = np.asarray(triangle.meta["domain_triangle"], dtype=float)
    uv = a[:, None] * corners[0] + b[:, None] * corners[1] + (1.0 - a - b)[:, None] * corners[2]
    return uv[:, 0], uv[:, 1]


def measure_pieces(surface, distance, pieces, triangles, of_piece, tolerance=None):
    """Each piece's error figures against the exact offset O = S + d N of the original surface
    (fitting.piece_distances, both ways: the pieces' points to O, and O to the union of the
    pieces, i.e. the exact offset of the spline (quadratic_spline.SplineSurface), the points of
    O nearest to a triangle's offset counting for each of its pieces), in its meta with
    error_measure "sampled"; flagged where a tolerance is given and missed. triangles: the
    whole spline's (quadratic_spline module order), of_piece[k] the index of the triangle
    piece k is an exact offset of."""
    (u0, u1), (v0, v1) = surface.domain

    def seeds(k, s, t):
        u, v = surface_parameters(pieces[k], triangles[of_piece[k]], s, t)
        return np.clip(u, u0, u1), np.clip(v, v0, v1)
    from .quadratic_spline import SplineSurface  # its exact offset: the union of the pieces
    measured = fitting.piece_distances(surface, distance, pieces, seeds,
                                       SplineSurface(triangles, surface.domain), of_piece,
                                       tolerance=tolerance)
    for k, piece in enumerate(pieces):
        figures = measured.part(k).meta()
        piece.meta.update(figures)
        if tolerance is not None and figures["max_error"] > tolerance:
            piece.meta.setdefault("flags", []).append(
                f"tolerance not reached: max_error {figures['max_error']:.3g} > "
                f"{tolerance:.3g} from the exact offset of {surface.name} (sampled both ways; "
                f"use a finer grid)")
    return measured
