"""The convolution c = a(u_b, v_b) + d b of the patch with its cover, exact in Bernstein form
(degree 10, or 8 with an angle cover), then the (s, t) pieces on which the weights are
positive within the trimmed domain.
Paper: Bastl et al., Algorithm 3, Eq. 37. Notes: docs/methods/bastl.md.
"""
from dataclasses import dataclass

import numpy as np

from ...splines.triangular import TrimPolynomial, QUARTERS, quarter_matrices, restrict_coefficients
from ...splines.types import Array, ArrayLike, Points, Values
from .bernstein import (IDENTITY_TRIANGLE, _lattice, _trims_hold, bernstein_multiply, divide_by_w,
                        evaluate_bernstein, quadratic_form, st_swapped)
from .power_form import PowerForm, d_matrices
from .subdivision import LINE_TOLERANCE, _line_values, _split_polygon
from .cover import (Cover, _area, _turn, _widen_triangle, minimal_enclosing_triangle,
                    sphere_numerators)

MAX_PIECE_DEPTH = 3         # (s, t) subdivisions for positive weights (then the patch is split)
TRIM_RESOLUTION = 200       # lattice steps for the triangle around D_c (_trimmed_pieces)
TRIM_MARGIN = 3             # its margin, in lattice steps


@dataclass(frozen=True, eq=False)
class BaseMap:
    """The reparameterisation (36) in Bernstein form over a cover's (s, t):
    (u_b, v_b) = (N_u, N_v) / Q, numerators and denominator of one degree. In a piece's meta
    in the input patch's (u, v) as base_map.in_patch(triangle).to_meta() (JSON: lists)."""
    u: Array            # N_u's coefficients
    v: Array            # N_v's coefficients
    w: Array            # Q's coefficients
    degree: int         # k

    def parameters(self, s: ArrayLike, t: ArrayLike) -> tuple[Values, Values]:
        """(u_b, v_b) at (s, t)."""
        q = evaluate_bernstein(self.w, self.degree, s, t)
        return (evaluate_bernstein(self.u, self.degree, s, t) / q,
                evaluate_bernstein(self.v, self.degree, s, t) / q)

    def in_patch(self, triangle: ArrayLike) -> "BaseMap":
        """The map into the input patch's (u, v) of a sub-patch over `triangle` (rows T0, T1,
        T2): u = T0u u' + T1u v' + T2u w' (w' = Q - N_u - N_v), and v alike."""
        tri = np.asarray(triangle, float)
        wq = self.w - self.u - self.v
        return BaseMap(tri[0, 0] * self.u + tri[1, 0] * self.v + tri[2, 0] * wq,
                       tri[0, 1] * self.u + tri[1, 1] * self.v + tri[2, 1] * wq,
                       self.w, self.degree)

    def restricted(self, triangle: ArrayLike) -> "BaseMap":
        """The map over a sub-triangle of (s, t) (rows in (s, t)), in its own (s', t')."""
        return self._each(lambda x: restrict_coefficients(x, self.degree, triangle))

    def quarter(self, number: int) -> "BaseMap":
        """The map over the quarter QUARTERS[number] of (s, t) (its cached blossom matrix)."""
        return self._each(lambda x: quarter_matrices(self.degree)[number] @ x)

    def swapped(self) -> "BaseMap":
        """The map with s and t exchanged (st_swapped)."""
        return self._each(lambda x: st_swapped(x, self.degree))

    def _each(self, change):
        return BaseMap(change(self.u), change(self.v), change(self.w), self.degree)

    def to_meta(self) -> dict:
        """{'degree', 'u', 'v', 'w'} as lists."""
        return {"degree": self.degree, "u": self.u.tolist(), "v": self.v.tolist(),
                "w": self.w.tolist()}

    @classmethod
    def from_meta(cls, meta: dict) -> "BaseMap":
        """The map of a piece's meta['base_map'] (to_meta's dict)."""
        return cls(np.array(meta["u"]), np.array(meta["v"]), np.array(meta["w"]),
                   meta["degree"])


@dataclass(frozen=True, eq=False)
class PositivePiece:
    """A sub-triangle of a cover's (s, t) triangle on which the offset's denominator is
    positive (_positive_pieces): the offset (37) and its trims (39) and base map (36) there,
    in the sub-triangle's own (s', t')."""
    triangle: Points                # (3, 2) in the cover's (s, t)
    homogeneous: Array              # (X, W) / max |W|: (K, 4)
    trims: list[TrimPolynomial]
    base: BaseMap


def convolution(a: PowerForm, cover: Cover, distance: float) -> tuple[Array, Array, int, BaseMap]:
    """c = a(u_b, v_b) + d b (Eqs. 36-37) exactly in Bernstein form: numerators X (3 columns)
    and denominator W; with an angle cover the factor (s + t - 1) is divided out of the
    reparameterisation (so (s + t - 1)^2 out of c). Returns X, W, degree, and the base map
    (N_u, N_v, Q of degree k: u_b = N_u / Q, v_b = N_v / Q)."""
    bn, wb = sphere_numerators(cover)
    d, du, dv = d_matrices(a)
    q, nu, nv = (quadratic_form(bn, 2, m) for m in (d, du, dv))
    k = 4
    if cover.kind == "angle":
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
    return numerator, denominator, 2 * k + 2, BaseMap(nu, nv, q, k)


def _positive_pieces(homogeneous, degree, trims, base, depth=0, triangle=IDENTITY_TRIANGLE):
    """Sub-triangles of the (s, t) triangle (PositivePiece) on which the denominator's
    Bernstein coefficients are all positive, dropping those that lie outside a trim (all
    coefficients of some g_i negative). Second result: sub-triangles given up at the depth
    limit (they may hold part of the offset: flagged)."""
    for g in trims:
        if np.all(g.coeffs < 0):
            return [], []
    w = homogeneous[:, -1]
    if np.all(w > 1e-13 * np.max(np.abs(w))):
        return [PositivePiece(triangle, homogeneous, trims, base)], []
    if depth >= MAX_PIECE_DEPTH:
        return [], [triangle]
    kept, lost = [], []
    for number, sub in enumerate(QUARTERS):
        bary = np.column_stack([sub, 1 - sub.sum(axis=1)])
        outer = bary @ triangle
        # the restrictions to the quarter as products with its cached blossom matrix
        part = _positive_pieces(
            quarter_matrices(degree)[number] @ homogeneous, degree,
            [TrimPolynomial.canonical(g.degree, quarter_matrices(g.degree)[number] @ g.coeffs)
             for g in trims],
            base.quarter(number), depth + 1, outer)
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
    kept2, lost2 = [], []
    for n in range(1, len(polygon) - 1):
        triangle = np.array([polygon[0], polygon[n], polygon[n + 1]])
        if _area(triangle) < 1e-14:
            continue
        part = _positive_pieces(
            restrict_coefficients(homogeneous, degree, triangle), degree,
            [g.restrict(triangle) for g in trims],
            base.restricted(triangle), 0, triangle)
        kept2 += part[0]
        lost2 += part[1]
    if sum(_area(x) for x in lost2) < sum(_area(x) for x in lost):
        return kept2, lost2
    return kept, lost
