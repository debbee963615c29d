"""The refinement loop: fit (Steps 1, 3), pair constraints (3.3), measure (Step 2), bisect,
until every sample of both surfaces is within the tolerance; then the dense check (the error
as docs/DESIGN.md defines it, both ways) bisects where it misses, at most
MAX_DENSE_REFINEMENTS times.
Paper: Satoh et al., Sec. 3.2-3.3 (Steps 1-4 repeated). Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..fitting import MEASURE_GRID, OffsetDistance, bisect, offset_distances
from .constraints import end_alpha, pair_constraints
from .frame import Frame, native_surface
from .profile_errors import profile_errors, subdivision
from .surface import SurfaceFit, fit_surface, patch_of
from ...splines.types import ControlPoints, Interval, Knots, Mask, Parameters

MIN_COUPLES = 4                  # Step 4: at least four couples of patches on the boundary
MAX_ROUNDS = 16                  # refinement rounds before giving up (and flagging)
REPORT_GRID = MEASURE_GRID       # per direction: the dense grid of meta["max_error"]
MAX_DENSE_REFINEMENTS = 3        # bisections where the dense check misses, before flagging


@dataclass
class PairFit:
    """The refinement's outcome: per surface its fit, final net and dense measure
    (fitting.OffsetDistance), and flags per surface."""
    fits: list
    nets: list
    alpha: float
    rounds: int
    max_sample_error: float
    converged: bool
    measured: list
    dense_refinements: int = 0
    flags: list = field(default_factory=lambda: [[], []])


def dense_check(fit: SurfaceFit, net: ControlPoints, tolerance: float) -> OffsetDistance:
    """The error of one surface's result as docs/DESIGN.md defines it: fitting.offset_distances of
    the C1 B-spline (native parameters) from the exact offset, both ways, on a REPORT_GRID^2
    grid plus every knot (independent of the fitting samples and the check grid)."""
    frame = fit.frame
    result = native_surface(frame, net, fit.s_breaks, fit.t_breaks, "check", {})
    return offset_distances(result, frame.surface, frame.distance, REPORT_GRID, tolerance)


def dense_subdivision(fit: SurfaceFit, net: ControlPoints, measured: OffsetDistance,
                      tolerance: float) -> tuple[Mask, Mask]:
    """Step 2's bisection requests (s intervals, t intervals) from the dense samples that miss
    the tolerance (either direction), by subdivision's rule: a missing sample on a patch edge
    along t (s) bisects the t (s) interval, one inside the patch the direction whose halves'
    excess errors differ more."""
    uv, dist = measured.missed(tolerance)
    s, t = fit.frame.canonical(uv[:, 0], uv[:, 1])
    st = np.column_stack([np.clip(s, 0.0, 1.0), np.clip(t, 0.0, 1.0)])

    def on_break(values, breaks):
        nearest = np.abs(values[:, None] - breaks[None, :]).min(axis=1)
        return nearest <= 1e-9
    kind = np.where(on_break(st[:, 0], fit.s_breaks), 0,
                    np.where(on_break(st[:, 1], fit.t_breaks), 1, 2))
    return subdivision(fit, net, st, kind, dist, tolerance)


def knot_breaks(knots: Knots, value_range: Interval) -> Parameters:
    """The distinct knots inside a parameter range, as canonical values in [0, 1]: the first
    grid (the exact offset is least smooth across the source's knot lines)."""
    lo, hi = value_range
    canonical = (np.unique(knots) - lo) / (hi - lo)
    inner = canonical[(canonical > 1e-9) & (canonical < 1 - 1e-9)]
    return np.unique(np.r_[0.0, np.round(inner, 12), 1.0])


def first_grid(frames: Sequence[Frame]) -> tuple[list[Parameters], Parameters]:
    """The first patch grid: each surface's s breaks and the shared t breaks are the sources'
    knot lines (one patch per knot span), the t breaks bisected until there are at least
    MIN_COUPLES couples (Step 4). Returns ([s breaks of each surface], t breaks)."""
    s_breaks = [knot_breaks(f.surface.knots[f.cross_axis], f.s_range) for f in frames]
    t_breaks = np.union1d(*[knot_breaks(f.surface.knots[1 - f.cross_axis], f.t_range)
                            for f in frames])
    while len(t_breaks) - 1 < MIN_COUPLES:  # Step 4: four or more couples (bisections)
        t_breaks = bisect(t_breaks, np.ones(len(t_breaks) - 1, bool))
    return s_breaks, t_breaks


def fit_pair(frames: Sequence[Frame], tolerance: float, angle_deg: float, periodic: bool,
             progress: Callable[[float, str], None] | None = None) -> PairFit:
    """Sections 3.2-3.3 repeated until every patch of both surfaces is within the tolerance:
    fit (Steps 1, 3), pair constraints (3.3), measure (Step 2), bisect. The first grid is the
    sources' knot lines (one patch per knot span; the paper starts from one patch). A patch that
    passes before the pair constraints but not after them lies in the boundary row: its
    cross-boundary interval is bisected (the moves of 3.3 shrink with that width). Once every
    sample passes, the dense check (dense_check, both ways) decides: where it misses, the
    patches holding the missing samples are bisected (dense_subdivision) and the rounds go on,
    at most MAX_DENSE_REFINEMENTS times."""
    s_breaks, t_breaks = first_grid(frames)
    dense_rounds = 0
    for rounds in range(1, MAX_ROUNDS + 1):
        fits = [fit_surface(frame, breaks, t_breaks, angle_deg, periodic)
                for frame, breaks in zip(frames, s_breaks)]
        # Step 4: the couples' boundary curves are the same curves (the mean of both fits:
        # identical for exactly G1 sources, halfway when their normals differ a little)
        common_row = 0.5 * (fits[0].net[0] + fits[1].net[0])
        fits[0].net[0], fits[1].net[0] = common_row, common_row
        nets = [fit.net.copy() for fit in fits]
        alpha = end_alpha(frames, fits, periodic)
        pair_constraints(nets[0], nets[1], t_breaks, alpha, periodic)
        worst, split_t = 0.0, np.zeros(len(t_breaks) - 1, bool)
        split_s = []
        for fit, net in zip(fits, nets):
            st, kind, after = profile_errors(fit, net, tolerance)
            worst = max(worst, float(after.max()))
            if worst > tolerance:  # the Step-3 patches (before 3.3) decide where to bisect
                before = profile_errors(fit, fit.net, tolerance)[2]
            else:
                before = after
            s_req, t_req = subdivision(fit, fit.net, st, kind, before, tolerance)
            new = (after > tolerance) & (before <= tolerance)
            if np.any(new):
                on_row = st[:, 0] <= 0.0
                t_req[patch_of(fit.t_breaks, st[new & on_row & (kind == 0), 1])] = True
                s_req[0] |= bool(np.any(new & ~(on_row & (kind == 0))))
            split_s.append(s_req)
            split_t |= t_req
        if progress is not None:
            progress(min(rounds / MAX_ROUNDS, 0.95),
                     f"pair offset: round {rounds}, {sum(f.shape[0] * f.shape[1] for f in fits)}"
                     f" patches, max error {worst:.3g}")
        if worst <= tolerance:
            measured = [dense_check(fit, net, tolerance) for fit, net in zip(fits, nets)]
            missed = [m.max_error > tolerance for m in measured]
            if not any(missed) or dense_rounds == MAX_DENSE_REFINEMENTS or rounds == MAX_ROUNDS:
                flags = [[f"tolerance not reached on the dense check grid (both ways): "
                          f"max_error {m.max_error:.3g} > {tolerance:.3g} after {dense_rounds} "
                          f"dense refinements"] if miss else []
                         for m, miss in zip(measured, missed)]
                return PairFit(fits, nets, alpha, rounds, worst, not any(missed), measured,
                               dense_rounds, flags)
            dense_rounds += 1
            split_t = np.zeros(len(t_breaks) - 1, bool)
            split_s = []
            for fit, net, m in zip(fits, nets, measured):
                s_req, t_req = dense_subdivision(fit, net, m, tolerance)
                split_s.append(s_req)
                split_t |= t_req
        s_breaks = [bisect(b, s) for b, s in zip(s_breaks, split_s)]
        t_breaks = bisect(t_breaks, split_t)
    measured = [dense_check(fit, net, tolerance) for fit, net in zip(fits, nets)]
    flag = (f"tolerance not reached: max error {worst:.3g} > {tolerance:.3g} at the fitting "
            f"samples after {MAX_ROUNDS} refinement rounds")
    return PairFit(fits, nets, alpha, MAX_ROUNDS, worst, False, measured, dense_rounds,
                   [[flag, f"max_error {m.max_error:.3g} on the dense check grid (both ways)"]
                    for m in measured])
