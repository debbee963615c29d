"""Offsets of two G1-joined surfaces as two C1 bicubic B-splines with no gap and no crease on
their common boundary. This module is the method's entry: the input checks (two B-spline
surfaces, a common boundary joined G1 and parameterised alike, no cusp) and the results and
their meta; the steps live beside it.
Paper: Satoh et al., Sec. 3.2-3.3 (Steps 1-4, Eqs. 3.1-3.30, Appendix A).
Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ...errors import InputError
from ...geometry import boundary as common
from ...splines.bspline import BSplineSurface, default_tolerance
from ...splines.differential import norm
from ...splines.entities import Entity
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


def check_parameterisation(a: BSplineSurface, b: BSplineSurface,
                           boundary: common.CommonBoundary) -> None:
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


def is_closed(a: BSplineSurface, boundary: common.CommonBoundary, angle_deg: float) -> bool:
    """A closed common boundary (its ends meet, smoothly): the t direction is periodic."""
    lo, hi = boundary.domain_a
    ends = common.edge_derivatives(a, boundary.edge_a, np.array([lo, hi]), 1)
    gap = norm(ends[0, 0] - ends[0, 1])
    t0, t1 = ends[1, 0], ends[1, 1]
    cos = dot(t0, t1) / max(norm(t0) * norm(t1), 1e-300)
    return bool(gap <= boundary.tolerance and cos >= np.cos(np.radians(angle_deg)))


def cusp_check(surface: BSplineSurface, distance: float) -> None:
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


def offset_entities(entities: Sequence[Entity], distance: float, tolerance: float | None,
                    angle_tolerance: float | None = None,
                    progress: Callable[[float, str], None] | None = None,
                    **options: Any) -> list[BSplineSurface]:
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
