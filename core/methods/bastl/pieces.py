"""The rational offset pieces that one construction (Algorithms 2-3) gives: their orientation
and weights' sign, the patches with their meta (the base map, the cover, the cones, the cover
ratio) and the parameters read back from a piece.
Paper: Bastl et al., Algorithms 2-3 (Eq. 36). Notes: docs/methods/bastl.md.
"""
import numpy as np

from ...splines.differential import cross
from ...splines.triangular import (TriangularBezier, TrimPolynomial, canonical_indices,
                                   canonical_positions, derivative_values)
from ...splines.types import ArrayLike, Points, Values
from .bernstein import IDENTITY_TRIANGLE, _trims_hold, evaluate_bernstein
from .power_form import power_coefficients
from .normals import _normal_polynomial, _unit
from .cover import AREA_RESOLUTION, _area_elements, cover_coordinates, sphere_numerators
from .cones import cone_trim

AREA_STEPS = 64             # lattice of the test that a piece's trim has area (_has_area)


def _base_map_in_patch(base, sub_triangle):
    """u_b, v_b numerators in the input patch's (u, v): u = T0u u' + T1u v' + T2u w'."""
    nu, nv, q, k = base
    tri = np.asarray(sub_triangle, float)
    wq = q - nu - nv
    return {"degree": k, "u": (tri[0, 0] * nu + tri[1, 0] * nv + tri[2, 0] * wq).tolist(),
            "v": (tri[0, 1] * nu + tri[1, 1] * nv + tri[2, 1] * wq).tolist(), "w": q.tolist()}


def base_parameters(piece: TriangularBezier, s: ArrayLike, t: ArrayLike) -> tuple[Values, Values]:
    """(u, v) in the base patch of the offset piece's points at (s, t) (the construction's
    reparameterisation (36)); the piece's point is a(u, v) + d N(u, v)."""
    base = piece.meta["base_map"]
    k = base["degree"]
    q = evaluate_bernstein(np.array(base["w"]), k, s, t)
    return (evaluate_bernstein(np.array(base["u"]), k, s, t) / q,
            evaluate_bernstein(np.array(base["v"]), k, s, t) / q)


def cover_parameters(piece: TriangularBezier, normals: Points) -> tuple[Values, Values]:
    """(s, t) of the piece whose covering-sphere point is each unit normal (N, 3), in the
    piece's own parameters (its cover triangle may be a part of the covering patch's)."""
    s, t = cover_coordinates(piece.meta["cover"], normals)
    tri = np.asarray(piece.meta["cover_triangle"], float)
    local = np.linalg.solve(np.column_stack([tri[0] - tri[2], tri[1] - tri[2]]),
                            np.column_stack([s, t]).T - tri[2][:, None])
    return local[0], local[1]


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
