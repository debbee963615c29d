"""Exact offsets of the quadratic triangles Algorithms 1-3 leave out: patches whose normal
depends on one affine parameter (parabolic cylinders and the wedge at a collapsed pole, degree
6 by Euler's substitution) and the triangles with a singular corner at a pole (the corner cut
off and covered with its arc of limit normals).
Paper: Bastl et al., Remark 7 and Eqs. 24, 36 (beyond the paper). Notes: docs/methods/bastl.md.
"""
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

import numpy as np

from ...errors import InputError
from ...splines.triangular import (TriangularBezier, TrimPolynomial, bernstein_values,
                                   canonical_indices, canonical_positions)
from ...splines.types import Array, ArrayLike, Matrix, Points, Values
from .bernstein import IDENTITY_TRIANGLE, _lattice
from .power_form import (Line, PowerForm, d_matrices, normal_power_form, parabolic_lines,
                         parabolic_polynomial, power_coefficients)
from .subdivision import (LINE_TOLERANCE, SLIVER_AREA, _line_values, _split_polygon,
                          lines_in_triangle, subdivide_along_parabolic_lines)
from .normals import EDGES, _normal_polynomial, _unit
from .cover import (COVER_MARGIN, DENSE_SAMPLES, _angle_cover, _area, _triangle_cover, _turn,
                    _widen_triangle, minimal_enclosing_triangle)
from .cones import base_trims
from .convolution import BaseMap, _positive_pieces, _trimmed_pieces, convolution
from .pieces import (Construction, PieceSource, _make_pieces, _orientation, _signed_homogeneous,
                     _swap_st, domain_triangle)
from .subpatches import (_balanced_angle, _contact, _cover_checks, _pole_edge_regular,
                         _singular_point, _subpatch_pieces)

CYLINDER_DEGREE = 6         # a one-parameter normal's offset (exact_poles.one_parameter_offset)
FACTOR_TOLERANCE = 1e-10    # relative residue of m = l m' and of the rank-1 linear part of m'
CORNER_TOLERANCE = 1e-12    # |m| at a corner below this share of max |m|: a singular corner
CORNER_SHARE = 0.5          # the corner triangle reaches this share of the nearest line's way
CORNER_MAX = 0.25           # and at most this share of the edges
ARC_SAMPLES = 257           # limit normals along the corner's arc
ONE_PARAMETER_DEGREE = CYLINDER_DEGREE
CORNERS = IDENTITY_TRIANGLE
# l candidates (l_u, l_v, l_0): 1, then the barycentric coordinates s, t, w of the patch
# (alpha, beta, m0, m1, l) of a normal m = l (m0 + (alpha u + beta v) m1) (one_parameter_normal)
OneParameterForm = tuple[float, float, Points, Points, Array | None]
FACTORS = (np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]),
           np.array([-1.0, -1.0, 1.0]))


# ================================================================ one-parameter normal

@dataclass(frozen=True, eq=False)
class OneParameterCover:
    """What stands for a cover in a one-parameter normal's offset pieces: their triangle of
    the (lam, tau) plane (Euler's substitution, docs/methods/bastl.md, exact_poles.py:
    one-parameter normal) and the normal m = l (m0 + sigma m1), sigma = alpha u + beta v
    (one_parameter_normal's form). In a piece's meta as to_meta() (JSON: lists)."""
    triangle: Points            # (3, 2) in (lam, tau)
    profile: tuple[float, float]  # (alpha, beta)
    m0: Points                  # (3,)
    m1: Points                  # (3,)
    factor: Points              # l's (l_u, l_v, l_0)
    kind: ClassVar[str] = "one-parameter normal"
    TRIANGLE_NAME: ClassVar[str] = "(lam, tau) triangle"   # in flags

    def __post_init__(self) -> None:
        for field in ("triangle", "m0", "m1", "factor"):
            object.__setattr__(self, field, np.asarray(getattr(self, field), float))

    @classmethod
    def of_form(cls, form: OneParameterForm, triangle: Points) -> "OneParameterCover":
        """The cover of a (lam, tau) triangle of the normal of that form."""
        alpha, beta, m0, m1, factor = form
        return cls(triangle, (alpha, beta), m0, m1, factor)

    @property
    def form(self) -> OneParameterForm:
        """(alpha, beta, m0, m1, l) as one_parameter_normal gives it."""
        return self.profile[0], self.profile[1], self.m0, self.m1, self.factor

    def to_meta(self) -> dict:
        """{'kind', 'triangle', 'profile', 'm0', 'm1', 'factor'} as lists."""
        return {"kind": self.kind, "triangle": self.triangle.tolist(),
                "profile": list(self.profile), "m0": self.m0.tolist(), "m1": self.m1.tolist(),
                "factor": self.factor.tolist()}

    @classmethod
    def from_meta(cls, meta: dict) -> "OneParameterCover":
        """The cover of a piece's meta['cover'] (to_meta's dict)."""
        return cls(meta["triangle"], tuple(meta["profile"]), meta["m0"], meta["m1"],
                   meta["factor"])

    def rotated(self, rotation: Matrix) -> "OneParameterCover":
        """The normal turned by a rotation R: R m0, R m1 (the rest is in parameters)."""
        return OneParameterCover(self.triangle, self.profile, rotation @ self.m0,
                                 rotation @ self.m1, self.factor)

@lru_cache(maxsize=None)
def _factor_systems():
    """For each of FACTORS l, the matrix of m' -> l m' with m' = g0 + g1 u + g2 v on the
    monomials 1, u, v, u^2, uv, v^2 (3 rows each): computed once (read-only)."""
    eye, zero = np.eye(3), np.zeros((3, 3))
    systems = []
    for lu, lv, l0 in FACTORS:
        system = np.block([[l0 * eye, zero, zero], [lu * eye, l0 * eye, zero],
                           [lv * eye, zero, l0 * eye], [zero, lu * eye, zero],
                           [zero, lv * eye, lu * eye], [zero, zero, lv * eye]])
        system.flags.writeable = False
        systems.append(system)
    return tuple(systems)


@lru_cache(maxsize=None)
def _factor_inverses() -> tuple[Array, Array]:
    """_factor_systems stacked (FACTORS, 18, 9) and their pseudo-inverses (FACTORS, 9, 18),
    read-only."""
    systems = np.array(_factor_systems())
    inverses = np.linalg.pinv(systems)
    for x in (systems, inverses):
        x.flags.writeable = False
    return systems, inverses


def one_parameter_normal(a: PowerForm) -> OneParameterForm | None:
    """(alpha, beta, m0, m1, l) when m = a_u x a_v = l (m0 + sigma m1) with sigma = alpha u +
    beta v, (alpha, beta) a unit vector, l one of FACTORS (affine, >= 0 on the triangle) and
    A C > B^2 (m0 + sigma m1 never 0); None otherwise. The division by l is exact (least
    squares on the six power coefficients, residue below FACTOR_TOLERANCE), the linear part
    (g_u, g_v) of m' = g0 + g_u u + g_v v of rank one: g_u = alpha m1, g_v = beta m1."""
    n = normal_power_form(a)
    scale = np.abs(n).max()
    if scale == 0:
        return None
    target = np.concatenate([n[0, 0], n[1, 0], n[0, 1], n[2, 0], n[1, 1], n[0, 2]])
    # the least-squares quotients m' of all FACTORS at once (their systems' pseudo-inverses,
    # computed once: each system has full column rank) and their residues
    systems, inverses = _factor_inverses()
    quotients = inverses @ target                                     # (FACTORS, 9)
    residues = np.abs(np.einsum("fij,fj->fi", systems, quotients) - target).max(axis=1)
    for (lu, lv, l0), g, residue in zip(FACTORS, quotients, residues):
        if residue > FACTOR_TOLERANCE * scale:
            continue
        g0, g1, g2 = g[:3], g[3:6], g[6:]
        u_, sv, vt = np.linalg.svd(np.array([g1, g2]))
        if sv[0] <= FACTOR_TOLERANCE * np.abs(g).max() or sv[1] > FACTOR_TOLERANCE * sv[0]:
            continue
        alpha, beta = u_[:, 0]
        m1 = sv[0] * vt[0]
        big_a, big_b, big_c = m1 @ m1, g0 @ m1, g0 @ g0
        if big_a * big_c - big_b ** 2 <= 1e-12 * big_a * big_c:
            continue
        return float(alpha), float(beta), g0, m1, np.array([lu, lv, l0])
    return None


def one_parameter_functions(a: PowerForm, form: OneParameterForm, distance: float
                            ) -> Callable[[Values, Values], tuple[Points, Values, tuple]]:
    """The offset's numerator X, denominator S_d^2 Y_n and base map (U, V, S_d) as functions
    of (lam, tau) (docs/methods/bastl.md, exact_poles.py: one-parameter normal):
    sigma S_d = S_n = C - lam^2, S_d = 2 (sqrt(A) lam - B),
    |m'| S_d = Y_n = sqrt(A) lam^2 - 2 B lam + sqrt(A) C;
    (u, v) = (alpha sigma - beta tau, beta sigma + alpha tau), so U = u S_d, V = v S_d are
    quadratic and S_d^2 a(u, v) = a20 U^2 + a11 U V + a02 V^2 + (a10 U + a01 V) S_d +
    a00 S_d^2 quartic; the unit normal is (S_d m0 + S_n m1) / Y_n:
    X = Y_n S_d^2 a + d S_d^2 (S_d m0 + S_n m1) (degree 6)."""
    alpha, beta, m0, m1, _ = form
    big_a, big_b, big_c = m1 @ m1, m0 @ m1, m0 @ m0
    root = np.sqrt(big_a)

    def functions(lam, tau):
        sd = 2 * (root * lam - big_b)
        sn = big_c - lam ** 2
        yn = root * lam ** 2 - 2 * big_b * lam + root * big_c
        uu, vv = alpha * sn - beta * tau * sd, beta * sn + alpha * tau * sd
        def col(x):
            return x[:, None]
        point = (col(uu * uu) * a["20"] + col(uu * vv) * a["11"] + col(vv * vv) * a["02"]
                 + col(uu * sd) * a["10"] + col(vv * sd) * a["01"] + col(sd * sd) * a["00"])
        x = col(yn) * point + distance * col(sd ** 2) * (col(sd) * m0 + col(sn) * m1)
        return x, sd ** 2 * yn, (uu, vv, sd)

    return functions


def lam_tau(form: OneParameterForm, u: ArrayLike, v: ArrayLike) -> tuple[Values, Values]:
    """(lam, tau) of the base parameters (u, v): sigma, tau by the rotation, lam = |m'| -
    sqrt(A) sigma (strictly decreasing in sigma: d lam / d sigma = (A sigma + B) / |m'| -
    sqrt(A) < 0 when A C > B^2)."""
    alpha, beta, m0, m1, _ = form
    sigma, tau = alpha * u + beta * v, -beta * u + alpha * v
    lam = np.linalg.norm(m0 + np.asarray(sigma)[:, None] * m1, axis=1) - np.sqrt(m1 @ m1) * sigma
    return lam, tau


def one_parameter_offset(a: PowerForm, form: OneParameterForm,
                         source: PieceSource) -> list[TriangularBezier]:
    """The exact offset of a patch with a one-parameter normal (docs/methods/bastl.md,
    exact_poles.py: one-parameter normal): rational triangular pieces of degree 6 over a
    triangle of the (lam, tau) plane enclosing the image of the domain
    (minimal_enclosing_triangle of the edges' images, widened by COVER_MARGIN), cut where S_d
    would reach 0, trimmed by U, V, S_d - U - V >= 0 (the base point in the triangle), made
    positive (_positive_pieces). Each piece's meta base_map is (U, V, S_d),
    so base_parameters answers it. a: the power form of source.patch."""
    p = np.linspace(0.0, 1.0, DENSE_SAMPLES)
    uv = np.concatenate([np.column_stack(edge(p)) for edge in EDGES])
    lam, tau = lam_tau(form, uv[:, 0], uv[:, 1])
    points = np.column_stack([lam, tau])
    size = np.ptp(points, axis=0).max()
    vertices, angles = minimal_enclosing_triangle(points)
    vertices = _widen_triangle(vertices, angles, points, COVER_MARGIN * size)
    if _turn(vertices) < 0:
        vertices = vertices[[1, 0, 2]]
    _, _, m0, m1, _ = form
    root, big_b = np.sqrt(m1 @ m1), m0 @ m1
    # S_d > 0 (lam > B / sqrt(A)) on the whole triangle: else cut it there, into a fan
    low = 0.5 * (lam.min() + big_b / root)
    polygon = vertices
    if np.min(vertices[:, 0]) <= low:
        line = np.array([1.0, 0.0, -low])
        polygon = max(_split_polygon(vertices, line),
                      key=lambda part: _line_values(line, part).sum())
    functions = one_parameter_functions(a, form, source.distance)
    out = []
    for n in range(1, len(polygon) - 1):
        out += _one_parameter_pieces(np.array([polygon[0], polygon[n], polygon[n + 1]]),
                                     functions, form, source)
    name = source.name
    for number, piece in enumerate(out):
        piece.name = name if len(out) == 1 else f"{name}.{number}"
    return out


def _interpolated(triangle, degree, values_of):
    """Bernstein coefficients over a triangle of the (lam, tau) plane of a polynomial of the
    given degree known by its values (interpolation at the degree's domain points: exact up
    to rounding)."""
    idx = canonical_indices(degree) / degree
    st = idx[:, :2]
    where = st @ triangle[:2] + (1 - st.sum(axis=1))[:, None] * triangle[2]
    return np.linalg.solve(bernstein_values(degree, st[:, 0], st[:, 1]),
                           values_of(where[:, 0], where[:, 1]))


def _one_parameter_pieces(vertices, functions, form, source):
    """The pieces over one triangle of the (lam, tau) plane, oriented like the base (the
    triangle's vertices swapped if not), made positive (_positive_pieces)."""
    _, _, m0, m1, _ = form
    root, big_b, big_c = np.sqrt(m1 @ m1), m0 @ m1, m0 @ m0
    degree = ONE_PARAMETER_DEGREE
    for flip in (False, True):
        triangle = vertices[[1, 0, 2]] if flip else vertices
        x = _interpolated(triangle, degree, lambda lam, t: functions(lam, t)[0])
        w = _interpolated(triangle, degree, lambda lam, t: functions(lam, t)[1])
        nu, nv, q = (_interpolated(triangle, 2, lambda lam, t, n=n: functions(lam, t)[2][n])
                     for n in range(3))
        trims = [TrimPolynomial.canonical(2, c / np.max(np.abs(c))) for c in (nu, nv, q - nu - nv)]
        homogeneous = np.column_stack([x, w]) / np.max(np.abs(w))
        centre = TriangularBezier.canonical(degree, x / w[:, None], w)
        own, _ = centre.normals(np.array([1 / 3]), np.array([1 / 3]))
        l0 = triangle.mean(axis=0)[0]
        s0 = (big_c - l0 ** 2) / (2 * (root * l0 - big_b))
        if own[0] @ (m0 + s0 * m1) > 0:
            break
    kept, lost = _positive_pieces(homogeneous, degree, trims, BaseMap(nu, nv, q, 2))
    return _make_pieces(Construction(OneParameterCover.of_form(form, triangle), "arc", degree,
                                     kept, lost, None, IDENTITY_TRIANGLE.tolist()), source)


def one_parameter_parameters(piece: TriangularBezier, u: ArrayLike,
                             v: ArrayLike) -> tuple[Values, Values]:
    """(s, t) of a one-parameter-normal offset piece at the base parameters (u, v): the
    inverse of its maps ((lam, tau) of (u, v), lam_tau, then the piece's triangle)."""
    cover = OneParameterCover.from_meta(piece.meta["cover"])
    lam, tau = lam_tau(cover.form, np.asarray(u, float), np.asarray(v, float))
    outer = cover.triangle
    st = np.linalg.solve(np.column_stack([outer[0] - outer[2], outer[1] - outer[2]]),
                         (np.column_stack([lam, tau]) - outer[2]).T)
    tri = np.asarray(piece.meta["cover_triangle"], float)
    local = np.linalg.solve(np.column_stack([tri[0] - tri[2], tri[1] - tri[2]]),
                            st - tri[2][:, None])
    return local[0], local[1]


# ================================================================ singular corner

def corner_arc(a: PowerForm, corner: int, count: int) -> Points | None:
    """The unit limit normals J d / |J d| at a corner where m = a_u x a_v vanishes, for
    directions d from the corner into the triangle (count of them, from the edge to the next
    corner to the edge to the previous one): m(T + h d) = h J d + h^2 m2(d), and
    J d = (m(T + d) - m(T - d)) / 2 exactly (m is quadratic). None when some J d is 0 (the
    zero is not of first order)."""
    normal = _normal_polynomial(a)
    c = CORNERS[corner]
    x = np.linspace(0.0, 1.0, count)[:, None]
    d = (1 - x) * (CORNERS[(corner + 1) % 3] - c) + x * (CORNERS[(corner + 2) % 3] - c)
    jd = 0.5 * (normal(*(c + d).T) - normal(*(c - d).T))
    size = np.linalg.norm(jd, axis=1)
    s, t = _lattice(12)
    if size.min() <= 1e-9 * np.linalg.norm(normal(s, t), axis=1).max():
        return None
    return jd / size[:, None]


def singular_corner(a: PowerForm) -> int | None:
    """The corner (row of the identity triangle) where a_u x a_v = 0 (below CORNER_TOLERANCE
    of its largest value), as at the corner of a collapsed spline's triangle that touches the
    pole, if it is the only corner and a zero of first order (corner_arc); else None."""
    normal = _normal_polynomial(a)
    values = np.linalg.norm(normal(CORNERS[:, 0], CORNERS[:, 1]), axis=1)
    s, t = _lattice(12)
    scale = max(np.linalg.norm(normal(s, t), axis=1).max(), values.max())
    zero = np.flatnonzero(values <= CORNER_TOLERANCE * scale)
    if scale == 0 or len(zero) != 1 or corner_arc(a, zero[0], 3) is None:
        return None
    return int(zero[0])


def separating_line(lines: Sequence[Line], corner: int) -> Line | None:
    """The parabolic line that parts the corner from the other two (it crosses both edges at
    the corner), the nearest one to the corner if several, when no other of `lines` crosses
    the corner triangle it cuts off; else None. Its far edge then lies on the line and gets an
    angle cover (Case 2 of Algorithm 2) with nothing left between them (_corner_pieces)."""
    best = None
    for line in lines:
        values = _line_values(line, CORNERS)
        values = values * np.sign(values[corner])
        others = values[[(corner + 1) % 3, (corner + 2) % 3]]
        if values[corner] <= 10 * LINE_TOLERANCE or others.max() >= -10 * LINE_TOLERANCE:
            continue
        shares = values[corner] / (values[corner] - others)
        if best is None or shares.max() < best[0]:
            best = (shares.max(), line)
    if best is None:
        return None
    small, _ = corner_triangles(lines, corner, on=best[1])
    for other in lines:
        values = _line_values(other, small)
        if (other is not best[1] and values.max() > LINE_TOLERANCE
                and values.min() < -LINE_TOLERANCE):
            return None
    return best[1]


def corner_triangles(lines: Sequence[Line], corner: int,
                     on: Line | None = None) -> tuple[Points, list[Points]]:
    """The corner triangle C (its corner at `corner`, its other vertices on the two edges at
    the share f of their length: CORNER_SHARE of the way to the nearest of `lines`, at most
    CORNER_MAX; with `on`, a separating_line, where that line crosses them) and the two
    triangles of the rest (a quadrilateral), all counter-clockwise in the patch's (u, v)."""
    c = CORNERS[corner]
    nxt, prv = (corner + 1) % 3, (corner + 2) % 3
    if on is not None:
        values = _line_values(on, CORNERS)
        shares = [values[corner] / (values[corner] - values[n]) for n in (nxt, prv)]
    else:
        share = CORNER_MAX
        for line in lines:
            values = _line_values(line, CORNERS)
            reach = abs(values[corner]) / max(abs(values[corner] - values[nxt]),
                                              abs(values[corner] - values[prv]), 1e-300)
            share = min(share, CORNER_SHARE * reach)
        shares = [share, share]
    x1, x2 = c + shares[0] * (CORNERS[nxt] - c), c + shares[1] * (CORNERS[prv] - c)
    small = CORNERS.copy()
    small[nxt], small[prv] = x1, x2
    return small, [np.array([x1, CORNERS[nxt], CORNERS[prv]]),
                   np.array([x1, CORNERS[prv], x2])]


def corner_offset(base: TriangularBezier, a: PowerForm, corner: int, source: PieceSource
                  ) -> tuple[list[TriangularBezier], list[TriangularBezier],
                             list[TriangularBezier]]:
    """The exact offset of a quadratic patch with a singular corner (docs/methods/bastl.md,
    exact_poles.py: singular corner): the parabolic lines (8) through the corner dropped
    (they meet the triangle only there), the corner triangle C cut off (corner_triangles): up
    to a separating_line when there is one, covered by an angle (_corner_pieces; the
    construction below if that angle fails), else a smaller one that no line meets, covered
    by a triangle; the rest cut along the other lines (Algorithm 1) and offset by Algorithms
    2-3 (subpatches._subpatch_pieces). Returns the pieces, the parts and the needles left
    out. base: source.patch as a polynomial patch, a its power form."""
    c = CORNERS[corner]
    lines = [line for line in parabolic_lines(parabolic_polynomial(a))
             if abs(_line_values(line, c[None])[0]) > 10 * LINE_TOLERANCE]
    # the construction on the patch moved by -P (P: the corner's control point, the pole):
    # the power coefficients (3) of a small sub-patch far from the origin are differences of
    # nearly equal control points (Blender's sphere at 10 x 24: a20 to 2.5e-10, its base map
    # (36) to 1e-8), near P they keep their digits; the pieces move back by +P (a rational
    # patch moves with its control points). D, D^u, D^v (20-21) and the normals do not change.
    shift = base.points[canonical_positions(tuple(2 * np.eye(3, dtype=int)[corner]), 2)]
    base = TriangularBezier.canonical(2, base.points - shift, name=base.name)
    line = separating_line(lines, corner)
    corner_pieces = None
    if line is not None:
        small, rest = corner_triangles(lines, corner, on=line)
        corner_pieces = _corner_pieces(base, small, corner, source, line=line)
    if corner_pieces is None:
        small, rest = corner_triangles(lines, corner)
        corner_pieces = _corner_pieces(base, small, corner, source)
    triangles = []
    for outer in rest:
        if _singular_point(power_coefficients(base.restrict(outer))) is not None:
            raise InputError(f"{source.patch.name}: a second singular point (a_u x a_v = 0) "
                             f"besides the corner ({c[0]:g}, {c[1]:g})")
        for inner in subdivide_along_parabolic_lines(lines_in_triangle(lines, outer)):
            if _area(inner) >= SLIVER_AREA * 0.5:
                bary = np.column_stack([inner, 1 - inner.sum(axis=1)])
                triangles.append(bary @ outer)
    # the exact base-point trims: the cones (39) of the edges through the corner are fitted to
    # normals of small |a_u x a_v| (Blender's sphere at 10 x 24: 1e-12 off the edge's own)
    pieces, left_out, needles = _subpatch_pieces(base, triangles, lines, source.numbered(1),
                                                 cone_trims=False)
    for piece in corner_pieces + pieces:
        piece.points = piece.points + shift
    return corner_pieces + pieces, left_out, needles


def _corner_pieces(base, small, corner, source, line=None):
    """Algorithms 2-3 for the corner triangle C (subpatch 0 of source): a triangle cover
    (Case 1) of its Gauss image, sampled on its edges (the corner left out) and on the arc of
    limit normals at the corner (corner_arc); with `line` (C's far edge on that parabolic
    line, all of it of one normal z) an angle with its pole at z (Case 2), the arc among its
    samples. Then the convolution (37) and the exact base-point trims (base_trims, all four:
    the cone trims (38) need the edges' normals, undefined at the corner), pieces with
    positive weights (_trimmed_pieces). With `line`, None when the angle fails (its checks, a
    pole edge where Q vanishes, or parts of positive weight left out)."""
    patch, distance = source.patch, source.distance
    sub = base.restrict(small, name=f"{patch.name}/corner")
    a = power_coefficients(sub)
    normal = _normal_polynomial(a)
    c = CORNERS[corner]

    def boundary(count):
        p = np.linspace(0.0, 1.0, count)
        uv = np.concatenate([np.column_stack(edge(p)) for edge in EDGES])
        uv = uv[np.linalg.norm(uv - c, axis=1) > 1e-12]
        return np.concatenate([_unit(normal(uv[:, 0], uv[:, 1])), corner_arc(a, corner,
                                                                                count)])
    if line is None:
        covers = [_triangle_cover(normal, _unit(normal(1 / 3, 1 / 3)), boundary=boundary)]
        gauss = "triangle"
    else:
        # Case 2: the far edge on the parabolic line (_contact: an edge), the corner's arc
        # in the outline instead of its undefined normal; the angle with its rays scaled to
        # the vertex's distance first (_balanced_angle: the image is small and near the pole)
        contact = _contact(a, lines_in_triangle([line], small))
        cover = None
        if isinstance(contact, dict) and contact["edge"]:
            cover = _angle_cover(normal, a, contact, d_matrices(a)[0], singular=c,
                                    extra=corner_arc(a, corner, DENSE_SAMPLES))
        covers = [] if cover is None else [_balanced_angle(cover), cover]
        gauss = "biangle"
    for cover in covers:
        if cover is None:
            break
        x, w, degree, base_map = convolution(a, cover, distance)
        trims = base_trims(a, cover, base_map, [], every=True)
        if not (_cover_checks(sub, cover, trims, base_map)
                and (_pole_edge_regular(cover, base_map)
                     or _pole_edge_regular(cover, base_map, relative_to="edge"))):
            continue
        homogeneous = _signed_homogeneous(sub, cover, x, w, degree)
        if _orientation(sub, cover, homogeneous, degree) < 0:
            cover, homogeneous, trims, base_map = _swap_st(cover, homogeneous, degree,
                                                              trims, base_map)
        kept, lost = _trimmed_pieces(homogeneous, degree, trims, base_map)
        if line is not None and lost:
            continue
        return _make_pieces(Construction(cover, gauss, degree, kept, lost, [],
                                         domain_triangle(sub)), source)
    if line is not None:
        return None
    raise InputError(f"{patch.name}: no triangle cover of the Gauss image at the singular "
                     f"corner ({c[0]:g}, {c[1]:g}) that passes its checks")
