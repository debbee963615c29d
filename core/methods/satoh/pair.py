"""Offsets of two G1-joined surfaces as two C1 bicubic B-splines with no gap and no crease on
their common boundary: Satoh, Matsuyama, Konno, Tokuyama, "High-quality approximation technique
for two G1-continuous offset surfaces" (Sections 3.2-3.3, Eqs. 3.1-3.30, Appendix). This module
is the method's entry: the input checks (two B-spline surfaces, a common boundary joined G1 and
parameterised alike, no cusp) and the results; the steps live beside it.

Each surface is handled in a canonical parameter frame (s, t) in [0, 1]^2 (frame): s runs across
the common boundary (s = 0 on it, into the surface), t along it, the same way on both surfaces.
The piecewise bicubic Bezier patches of one surface form a tensor grid (s breaks x t breaks),
stored as one C0 control net of (3 ms + 1) x (3 mt + 1) points (surface): patch (i, j) is
net[3i:3i+4, 3j:3j+4]; nodes, patch edges and the Becker adjustments are slices of it. Both
surfaces share the t breaks, so their patches meet one-on-one along the common boundary
(Step 4), and they share row 0 of the net (the common boundary curves R, Sec. 3.3.1).

Pipeline (one round per refinement, repeated until every patch is within the tolerance:
refinement):
  Step 1  patch edges (edges): constrained least squares on adaptive samples (angle
          tolerance); inner points (surface): least squares on the product samples.
  Step 3  Becker's C1 adjustments, Eqs. 3.1-3.6 (becker; the least moves of Appendix A:
          least_moves).
  Step 4  at least four couples along the common boundary, one-on-one (shared t breaks).
  3.3     G1 + C1 along the common boundary (constraints): alpha (3.14), gamma = 0 at the
          couples' joints (3.12), V_k (3.15), the least-squares moves 3.16-3.30 (Appendix
          A.1-A.3).
  Step 2  profile error by Newton nearest points at the fitting samples and a check grid;
          bisection of the failing patches (their grid row / column) (profile_errors).
  check   once every sample passes: the error of the two B-splines as docs/DESIGN.md defines it,
          the distance from the exact offset measured both ways on a dense grid with
          nearest-point refinement (fitting.offset_distances); where it misses the tolerance,
          Step 2's bisection of the patches holding the missing samples, and again (at most
          MAX_DENSE_REFINEMENTS times; still missing: flagged).
Finally the nets become two bicubic B-splines with interior knots of multiplicity 2
(frame.native_surface).

Each result's meta: method, distance, tolerance, angle_tolerance, source, degree, patches,
grid, couples, alpha, rounds (refinement rounds, dense ones included), dense_refinements,
closed_boundary, max_gap and max_crease_deg (boundary.measure_join of the two results), and
the error figures of fitting.OffsetDistance.meta: max_error (the sampled Hausdorff distance
from the exact offset, the larger direction), max_error_to_offset (result -> offset),
max_error_from_offset (offset -> result), error_measure ("sampled"), measured on a
REPORT_GRID^2 grid of the source's domain plus every knot.
"""
import time

import numpy as np

from ...errors import InputError
from ...geometry import boundary as common
from ...splines.bspline import BSplineSurface, default_tolerance
from ...splines.differential import norm
from ..fitting import dot, fold_region
from .frame import frame_of, native_surface
from .refinement import fit_pair
from .work import check_first_grid

DEFAULT_ANGLE_DEG = 1.0          # the paper's angle tolerance
JOIN_SAMPLES = 400               # boundary points of meta["max_gap"] / meta["max_crease_deg"]
PARAMETER_MATCH = 1e-4           # the two edges' parameters must agree to this fraction


def _check_entities(entities, options):
    if options:
        raise InputError(f"offset method 'pair' does not take the option(s) "
                         f"{', '.join(sorted(options))}")
    if len(entities) != 2 or not all(isinstance(e, BSplineSurface) for e in entities):
        kinds = ", ".join(f"{getattr(e, 'name', '?')} ({type(e).__name__})" for e in entities)
        raise InputError(f"offset method 'pair' needs exactly two B-spline surfaces joined along "
                         f"a common boundary; got {len(entities)} entities: {kinds}")


def check_parameterisation(a, b, boundary):
    """The two edges must be parameterised alike (up to an affine map), so that the couples of
    patches (Step 4) and the shared boundary curves meet one-on-one."""
    (a0, a1), (b0, b1) = boundary.domain_a, boundary.domain_b
    ta = (boundary.samples_a - a0) / (a1 - a0)
    tb = (boundary.samples_b - b0) / (b1 - b0)
    if boundary.reversed:
        tb = 1.0 - tb
    worst = float(np.max(np.abs(ta - tb)))
    if worst > PARAMETER_MATCH:
        raise InputError(
            f"{a.name} {common.edge_label(boundary.edge_a)} and {b.name} "
            f"{common.edge_label(boundary.edge_b)} coincide but are parameterised differently "
            f"(relative parameter mismatch {worst:.3g}); the pair method needs edges whose "
            f"parameters match up to an affine map")


def is_closed(a, boundary, angle_deg):
    """A closed common boundary (its ends meet, smoothly): the t direction is periodic."""
    lo, hi = boundary.domain_a
    ends = common.edge_derivatives(a, boundary.edge_a, np.array([lo, hi]), 1)
    gap = norm(ends[0, 0] - ends[0, 1])
    t0, t1 = ends[1, 0], ends[1, 1]
    cos = dot(t0, t1) / max(norm(t0) * norm(t1), 1e-300)
    return bool(gap <= boundary.tolerance and cos >= np.cos(np.radians(angle_deg)))


def cusp_check(surface, distance):
    """A region where the offset cusps: d kappa >= 1 for a principal curvature kappa (signed
    along S_u x S_v, so positive d moves along the normal: O_u = (I - d W) S_u is singular at
    d kappa = 1). InputError naming the surface and the parameter box of the region."""
    folds = fold_region(surface, distance)  # an adaptive search (fitting.folded_spans)
    if folds is not None:
        worst, (ua, ub), (va, vb) = folds
        raise InputError(
            f"offset distance {distance:g} cusps on {surface.name}: d * kappa reaches "
            f"{worst:.3g} >= 1 in the parameter box u in [{ua:.4g}, {ub:.4g}], v in "
            f"[{va:.4g}, {vb:.4g}] (radius of curvature {abs(distance) / worst:.4g} < |d| on "
            f"the offset side)")


def offset_entities(entities, distance, tolerance, angle_tolerance=None, progress=None,
                    **options):
    """Satoh et al.'s pair method on exactly two G1-joined B-spline surfaces: two C1 bicubic
    B-spline offsets with no gap and no crease along their common boundary."""
    started = time.perf_counter()
    _check_entities(entities, options)
    a, b = entities
    size = common.model_size(a, b)
    tolerance = default_tolerance(a, b) if tolerance is None else float(tolerance)
    angle = DEFAULT_ANGLE_DEG if angle_tolerance is None else float(angle_tolerance)
    if not (np.isfinite(angle) and 0 < angle < 90):
        raise InputError(
            f"angle tolerance must be between 0 and 90 degrees, got {angle_tolerance!r}")
    found = common.find_common_boundary(a, b, min(1e-6 * size, 0.5 * tolerance))
    common.check_g1(a, b, found, angle)
    check_parameterisation(a, b, found)
    for surface in (a, b):
        cusp_check(surface, distance)
    periodic = is_closed(a, found, angle)
    frames = [frame_of(a, distance, found.edge_a, False),
              frame_of(b, distance, found.edge_b, found.reversed)]
    check_first_grid(frames, angle)  # a grid that cannot fit in memory: refused before the work
    result = fit_pair(frames, tolerance, angle, periodic, progress)
    outputs = []
    for source, frame, fit, net in zip((a, b), frames, result.fits, result.nets):
        meta = {"method": "pair", "distance": distance, "tolerance": tolerance,
                "angle_tolerance": angle, "source": [source.name], "degree": [3, 3],
                "patches": fit.shape[0] * fit.shape[1], "grid": list(fit.shape),
                "couples": fit.shape[1], "alpha": result.alpha, "rounds": result.rounds,
                "dense_refinements": result.dense_refinements, "closed_boundary": periodic}
        outputs.append(native_surface(frame, net, fit.s_breaks, fit.t_breaks,
                                      f"{source.name}.offset", meta))
    join = common.measure_join(outputs[0], outputs[1], found, JOIN_SAMPLES)
    for measured, flags, out in zip(result.measured, result.flags, outputs):
        out.meta.update(measured.meta())
        out.meta["max_gap"] = join.max_gap
        out.meta["max_crease_deg"] = join.max_crease_deg
        out.meta["flags"] = list(flags)
    seconds = time.perf_counter() - started
    for out in outputs:
        out.meta["seconds"] = seconds
    if progress is not None:
        progress(1.0, "pair offset: done")
    return outputs
