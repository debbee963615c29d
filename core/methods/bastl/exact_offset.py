"""Exact rational offsets of quadratic triangular Bezier patches, and of any surface through its
C1 quadratic spline. The method's entry: offset_patch (one patch's dispatch: planar,
one-parameter normal or singular corner (exact_poles), else Algorithms 1-3), offset_entities
and measure_pieces; the steps are the modules beside it.
Paper: Bastl et al., Sec. 2-4 (Algorithms 1-3, Eqs. 36-39) and Sec. 5. Notes: docs/methods/bastl.md.
"""
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .. import fitting
from ...errors import InputError
from ...splines.bspline import BSplineSurface, bounding_box_diagonal, default_tolerance
from ...splines.entities import Entity
from ...splines.triangular import TriangularBezier
from ...splines.types import ArrayLike, Values
from .bernstein import IDENTITY_TRIANGLE
from .power_form import parabolic_lines, parabolic_polynomial, power_coefficients
from .subdivision import SLIVER_AREA, _line_values, subdivide_along_parabolic_lines
from .congruence import congruent_groups, moved_pieces
from .cover import _area
from .pieces import PieceSource, base_parameters
from .subpatches import MAX_SPLITS, NEEDLE_ASPECT, _singular_point, _subpatch_pieces

PLANAR_TOLERANCE = 1e-12    # relative deviation from a plane for a planar patch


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


def _planar_offset(patch, normal, distance, source_patch, name):
    meta = {"role": "offset", "method": "exact", "source_patch": source_patch,
            "gauss_image": "point", "degree": 2, "distance": distance, "planar": True,
            "source": [patch.name]}
    return [TriangularBezier.canonical(2, patch.points + distance * normal, name=name,
                                       meta=meta)]


def offset_patch(patch: TriangularBezier, distance: float, source_patch: int = 0,
                 name: str | None = None) -> list[TriangularBezier]:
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
    source = PieceSource(patch, float(distance), source_patch, name)
    form = exact_poles.one_parameter_normal(a)
    if form is not None:
        pieces = exact_poles.one_parameter_offset(a, form, source)
        return _finish_pieces(patch, pieces, [], [], [], [], started, name)
    corner = exact_poles.singular_corner(a)
    if corner is not None:
        pieces, left_out, needles = exact_poles.corner_offset(base, a, corner, source)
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
    pieces, left_out, needles = _subpatch_pieces(base, triangles, lines, source)
    return _finish_pieces(patch, pieces, left_out, needles, tiny, lines, started, name)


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

def cylinder_parameters(piece: TriangularBezier, patch: TriangularBezier, u: ArrayLike,
                        v: ArrayLike) -> tuple[Values, Values]:
    """(s, t) of a parabolic cylinder's offset piece at the base parameters (u, v)
    (exact_poles.one_parameter_parameters: the cylinder is a patch with a one-parameter
    normal)."""
    from .exact_poles import one_parameter_parameters
    return one_parameter_parameters(piece, np.asarray(u, float), np.asarray(v, float))


# ================================================================ the method's entry point

def offset_entities(entities: Sequence[Entity], distance: float, tolerance: float | None = None,
                    grid: tuple[int, int] | None = None,
                    progress: Callable[[float, str], None] | None = None,
                    **options: Any) -> list[TriangularBezier]:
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
      the surface's bounding-box diagonal, meta tolerance_default) is the one aimed at.

    The grid of the spline: `grid` when given; else the one the tolerance (given, or the
    default one) asks for (quadratic_spline.adaptive_grid: the spline's exact offset within
    the tolerance of O, sampled by nearest points both ways)."""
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
            # The tolerance, given or the default one, chooses the grid
            # (quadratic_spline.adaptive_grid) unless a grid is given.
            triangles = quadratic_spline.approximate(entity, grid=grid, tolerance=own_tolerance,
                                                     distance=distance)
            first = len(results)
            results += triangles
            pieces, made = [], {}
            motions = congruent_groups(triangles, bounding_box_diagonal(entity))
            for index, triangle in enumerate(triangles):
                motion = motions[index]
                own = None if motion is None else moved_pieces(
                    made[motion[0]], motion[1], motion[2], f"{triangle.name}.offset",
                    triangles[motion[0]].name)
                made[index] = _offset_with_meta(triangle, distance, own_tolerance, first + index,
                                                [entity.name], own)
                pieces += made[index]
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


def _offset_with_meta(patch, distance, tolerance, source_patch, source, pieces=None):
    """Offset pieces are exact for their quadratic patch (max_error 0, error_measure "exact").
    The offset of a patch approximating a B-spline surface (Section 5) is exact for the
    approximation, not for the surface: its error figures are measured against the surface's
    own offset afterwards (measure_pieces); until then it has none. pieces: the patch's
    pieces when already made (congruence.moved_pieces), else offset_patch makes them."""
    if pieces is None:
        pieces = offset_patch(patch, distance, source_patch=source_patch)
    spline = patch.meta.get("role") == "approximation"
    for piece in pieces:
        piece.meta.update({"method": "exact", "distance": distance, "tolerance": tolerance,
                           "source": source, "exact_for": patch.name,
                           "source_patch": source_patch})
        if spline:
            piece.meta["spline_distance"] = float(patch.meta["spline_distance"])
        else:
            piece.meta.update({"max_error": 0.0, "max_error_to_offset": 0.0,
                               "max_error_from_offset": 0.0, "error_measure": "exact"})
    return pieces


def surface_parameters(piece: TriangularBezier, triangle: TriangularBezier, s: ArrayLike,
                       t: ArrayLike) -> tuple[Values, Values]:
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


def measure_pieces(surface: BSplineSurface, distance: float, pieces: Sequence[TriangularBezier],
                   triangles: Sequence[TriangularBezier], of_piece: Sequence[int],
                   tolerance: float | None = None) -> fitting.OffsetDistance:
    """Each piece's error figures against the exact offset O = S + d N of the original surface
    (fitting.piece_distances, both ways: the pieces' points to O, and O to the union of the
    pieces, i.e. the exact offset of the spline (quadratic_spline.SplineSurface), the points of
    O nearest to a triangle's offset counting for each of its pieces), in its meta with
    error_measure "sampled"; flagged where a tolerance is given and missed. triangles: the
    whole spline's (quadratic_spline's triangle order), of_piece[k] the index of the triangle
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
