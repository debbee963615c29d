"""The rational offset pieces that one construction (Algorithms 2-3) gives: their orientation
and weights' sign, the patches with their meta (the base map, the cover, the cones, the cover
ratio) and the parameters read back from a piece.
Paper: Bastl et al., Algorithms 2-3 (Eq. 36). Notes: docs/methods/bastl.md.
"""
from dataclasses import dataclass, replace

import numpy as np

from ...splines.differential import cross
from ...splines.triangular import TriangularBezier, TrimPolynomial, derivative_values
from ...splines.types import Array, ArrayLike, Points, Values
from .bernstein import IDENTITY_TRIANGLE, _trims_hold, evaluate_bernstein, st_swapped
from .power_form import power_coefficients
from .normals import _normal_polynomial, _unit
from .cover import AREA_RESOLUTION, Cover, _area_elements, cover_coordinates, sphere_numerators
from .cones import Cone, cone_trim
from .convolution import BaseMap, PositivePiece

AREA_STEPS = 64             # lattice of the test that a piece's trim has area (_has_area)


@dataclass(frozen=True, eq=False)
class PieceSource:
    """What a construction's pieces are the offset of, and their place in the output: the
    input patch (meta['source']), the distance, the patch's index among the method's results
    (meta['source_patch']), the pieces' name and the number of Algorithm 1's sub-patch
    (meta['subpatch']; the first one's where several are numbered)."""
    patch: TriangularBezier
    distance: float
    source_patch: int
    name: str
    subpatch: int = 0

    def numbered(self, subpatch: int) -> "PieceSource":
        """The same source for the sub-patch of that number."""
        return replace(self, subpatch=subpatch)


@dataclass(frozen=True, eq=False)
class Construction:
    """One cover's construction on a sub-patch (Algorithms 2-3): the cover (Cover, or
    exact_poles.OneParameterCover), the Gauss image's kind (meta['gauss_image']), the
    offset's degree, its pieces of positive weights and the sub-triangles of the cover's
    (s, t) given up (flagged), the sub-patch's edge cones (38) (None: a one-parameter
    normal's pieces, which have neither cones nor a cover ratio) and the sub-patch's triangle
    in the input patch's (u, v); cone_trims: the trims (39) of all the cones on this cover
    where the construction made them already (the cover ratio's region; None: made from the
    cones here)."""
    cover: Cover
    gauss_image: str
    degree: int
    kept: list[PositivePiece]
    lost: list[Points]
    cones: list[Cone | None] | None
    triangle: ArrayLike
    cone_trims: list[TrimPolynomial] | None = None

    @property
    def complete(self) -> bool:
        """Whether no part of positive weight was given up."""
        return not self.lost


def domain_triangle(sub: TriangularBezier) -> list | Points:
    """The triangle (rows T0, T1, T2) of a sub-patch in the input patch's (u, v)."""
    return sub.meta.get("domain_triangle", IDENTITY_TRIANGLE.tolist())


def base_parameters(piece: TriangularBezier, s: ArrayLike, t: ArrayLike) -> tuple[Values, Values]:
    """(u, v) in the base patch of the offset piece's points at (s, t) (the construction's
    reparameterisation (36)); the piece's point is a(u, v) + d N(u, v)."""
    return BaseMap.from_meta(piece.meta["base_map"]).parameters(s, t)


def cover_parameters(piece: TriangularBezier, normals: Points) -> tuple[Values, Values]:
    """(s, t) of the piece whose covering-sphere point is each unit normal (N, 3), in the
    piece's own parameters (its cover triangle may be a part of the covering patch's)."""
    s, t = cover_coordinates(Cover.from_meta(piece.meta["cover"]), normals)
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


def _swap_st(cover: Cover, homogeneous: Array, degree: int, trims: list[TrimPolynomial],
             base: BaseMap) -> tuple[Cover, Array, list[TrimPolynomial], BaseMap]:
    """The same construction with s and t exchanged (coefficient (i, j, k) <- (j, i, k), the
    cover's s and t vertices swapped): reverses the offset patch's orientation."""
    return (cover.swapped(), st_swapped(homogeneous, degree),
            [TrimPolynomial.canonical(g.degree, st_swapped(g.coeffs, g.degree)) for g in trims],
            base.swapped())


def _signed_homogeneous(part, cover, x, w, degree):
    """(X, W) with W > 0 at the covering parameters of the sub-patch's centre normal, scaled
    to max |W| = 1."""
    centre_normal = _unit(_normal_polynomial(power_coefficients(part))(1 / 3, 1 / 3))
    s0, t0 = cover_coordinates(cover, centre_normal)
    sign = np.sign(evaluate_bernstein(w, degree, s0, t0)[0])
    homogeneous = np.column_stack([x, w]) * sign
    return homogeneous / np.max(np.abs(homogeneous[:, -1]))


def _make_pieces(construction: Construction, source: PieceSource) -> list[TriangularBezier]:
    """The offset patches of a construction's pieces whose trim has area (_has_area), each
    with its meta: the source, the cover and the piece's triangle in it, the cover ratio and
    the cones (38) (where the construction has cones), the base map (36) in the input patch's
    (u, v), and a flag when parts of positive weight were given up."""
    made = construction
    if made.cones is not None:
        ratio = _cover_ratio(made.cover, made.cone_trims if made.cone_trims is not None
                             else _full_trims(made.cover, made.cones))
    flags = []
    if made.lost:
        flags.append(f"denominator not positive on {len(made.lost)} small parts of the "
                     f"{made.cover.TRIANGLE_NAME} near its trim: those parts are left out")
    out = []
    for piece in made.kept:
        if not _has_area(piece.trims):
            continue
        meta = {"role": "offset", "method": "exact", "source_patch": source.source_patch,
                "gauss_image": made.gauss_image, "degree": made.degree,
                "distance": source.distance, "source": [source.patch.name],
                "subpatch": source.subpatch,
                "subpatch_triangle": np.asarray(made.triangle).tolist(),
                "cover": made.cover.to_meta(),
                "cover_triangle": np.asarray(piece.triangle).tolist()}
        if made.cones is not None:
            meta["cover_ratio"] = ratio
            meta["cones"] = [None if c is None else [c[0], np.asarray(c[1]).tolist()]
                             for c in made.cones]
        meta["base_map"] = piece.base.in_patch(made.triangle).to_meta()
        if flags:
            meta["flags"] = list(flags)
        hom = piece.homogeneous
        out.append(TriangularBezier.canonical(made.degree, hom[:, :-1] / hom[:, -1:],
                                              hom[:, -1], trim=piece.trims, name=source.name,
                                              meta=meta))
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
    return [cone_trim(cone, bn, cover.kind == "angle") for cone in cones if cone is not None]


def _cover_ratio(cover, trims):
    """Share of the covering patch's spherical area that the Gauss image fills (sphere_area
    of the trimmed part over the whole: one evaluation of the area elements for both)."""
    jac = _area_elements(cover, AREA_RESOLUTION)
    scale = 0.5 / AREA_RESOLUTION ** 2
    total = float(np.sum(jac) * scale)
    inside = _trims_hold(trims, "centroids", AREA_RESOLUTION)
    return float(np.sum(jac * inside) * scale) / total if total > 0 else 0.0
