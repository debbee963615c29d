"""The normal cones of a sub-patch's edges and the trims g_i(s, t) = f_i(b(s, t)) >= 0 they
give on a cover; beyond the paper, the exact base-point trims where a cone fails, their
slack, and the check that the cone trims are sound.
Paper: Bastl et al., Eqs. 38-39 (Sec. 4). Notes: docs/methods/bastl.md.
"""
from collections.abc import Sequence

import numpy as np

from ...splines.triangular import TriangularBezier, TrimPolynomial, lattice_points
from ...splines.types import Array, ArrayLike
from .bernstein import (IDENTITY_TRIANGLE, _fixed_values, _trims_hold, bernstein_multiply,
                        divide_by_w, evaluate_bernstein, quadratic_form, trim_values)
from .power_form import PowerForm, power_coefficients
from .normals import EDGES, _normal_polynomial, _unit
from .cover import Cover, _boundary_normals, _turn, cover_coordinates, sphere_numerators
from .convolution import BaseMap

BASE_TRIM_SLACK = 1e-10     # base-point trims' reach beyond their triangle (trim_slack)

Cone = tuple[str, Array]    # ('quadric', x^2 ... yz coefficients (6,)) or ('plane', l (3,)) (38)


def normal_cones(a: PowerForm) -> list[Cone | None]:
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


def cone_trim(cone: Cone, bn: Array, angle: bool = False) -> TrimPolynomial:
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


def base_trims(a: PowerForm, cover: Cover, base: BaseMap, trims: Sequence[TrimPolynomial],
               steps: int = 64, extended: ArrayLike | None = None, every: bool = False,
               slack: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> list[TrimPolynomial]:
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
    nu, nv, q, k = base.u, base.v, base.w, base.degree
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


def trim_slack(sub: TriangularBezier, extended: ArrayLike | None = None,
               reach: float = BASE_TRIM_SLACK) -> tuple[float, float, float]:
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
    twice = abs(float(_turn(tri[[2, 0, 1]])))  # (tri0 - tri2) x (tri1 - tri2)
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
    normal = _normal_polynomial(power_coefficients(sub))
    # and on the edges themselves (without the pull), where a cone fitted to a strip's edge
    # normals sat 3e-9 below 0 (Blender's torus at 16 x 20, triangle 931: 40 of 1891 offset
    # points along its edge u + v = 1 uncovered); the lattice's and the edges' normals mapped
    # into the cover and the trims evaluated there together
    edge_normals, _ = _boundary_normals(normal)
    with np.errstate(all="ignore"):
        cs, ct = cover_coordinates(cover, np.concatenate([_unit(normal(s, t)), edge_normals]))
    lattice = np.arange(len(cs)) < len(s)
    finite = np.isfinite(cs) & np.isfinite(ct)
    keep = finite & lattice
    near = finite & ~lattice & (cs >= -1e-9) & (ct >= -1e-9) & (cs + ct <= 1 + 1e-9)
    values = trim_values(trims, cs[keep | near], ct[keep | near])
    on_lattice = lattice[keep | near]
    inside = [g[on_lattice] for g in values]
    on_edges = [g[~on_lattice] for g in values]
    return [g for g, a, b in zip(trims, inside, on_edges)
            if np.all(a >= -1e-9) and np.all(b >= -1e-10)]
