"""The three offset approximations Satoh et al. compare against, each surface on its own:
farouki (bicubic Hermite patches from exact corner data), hoschek (adaptive bicubic Bezier
patches made C1 by Becker's adjustments), independent (one least-squares bicubic B-spline);
each measured like the pair method, with the gap and crease of two joined results.
Paper: Satoh et al., Sec. 2 (Farouki 1986, Hoschek et al. 1989, Piegl-Tiller 1999).
Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .. import fitting
from ...geometry import boundary, nearest
from ...splines.basis import basis_matrix
from ...splines.bspline import BSplineSurface, default_tolerance
from ...splines.entities import Entity
from ...errors import InputError
from .becker import becker_c1
from ...splines.types import Array, ControlPoints, Knots, Mask, Parameters, Points

BASELINES = ("farouki", "hoschek", "independent")
MAX_ROUNDS = 8                     # refinements (each doubles or bisects cells)
MAX_CELLS = 512                    # per direction: beyond this the tolerance is given up (flagged)
CHECK_PER_CELL = 6                 # error samples per cell and direction while refining
EDGE_SAMPLES = 8                   # Hoschek: samples inside each patch edge
INNER_SAMPLES = 6                  # Hoschek: inner samples per patch and direction
SAMPLES_PER_SPAN = 4               # independent: least-squares samples per knot span
REPORT_GRID = fitting.MEASURE_GRID  # dense grid of the final max_error (plus every knot)
RETRY_FACTOR = 0.5                 # tighter target when the dense grid misses the tolerance


def offset_entities(entities: Sequence[Entity], distance: float, tolerance: float | None,
                    baseline: str, angle_tolerance: float | None = None,
                    progress: Callable[[float, str], None] | None = None,
                    **options: Any) -> list[BSplineSurface]:
    """Offset each surface by `distance` with the named baseline (docs/methods/satoh.md).

    angle_tolerance is accepted so that one command line serves pair and its baselines; the
    Sec. 2 methods have no angle tolerance and do not use it."""
    if baseline not in BASELINES:
        raise InputError(f"unknown baseline '{baseline}' (choose from {', '.join(BASELINES)})")
    if options:
        raise InputError(f"method {baseline}: option(s) {', '.join(sorted(options))} not "
                         f"supported (it takes distance, tolerance and angle_tolerance)")
    for entity in entities:
        if not isinstance(entity, BSplineSurface):
            raise InputError(f"method {baseline}: {entity.name} is a {entity.kind}, it offsets "
                             f"B-spline surfaces only")
    if tolerance is None:
        tolerance = default_tolerance(*entities)
    fit = FITS[baseline]
    results = []
    for index, source in enumerate(entities):
        if progress:
            progress(index / len(entities), f"{baseline}: {source.name}")
        start = time.perf_counter()
        result, flags = fit(source, distance, tolerance)
        measured = fitting.offset_distances(result, source, distance, REPORT_GRID, tolerance)
        if measured.max_error > tolerance and not flags:
            # within the tolerance at the refinement samples but not in the dense measure
            # (both ways): once more with a tighter target
            result, flags = fit(source, distance, RETRY_FACTOR * tolerance)
            measured = fitting.offset_distances(result, source, distance, REPORT_GRID,
                                                tolerance)
        if measured.max_error > tolerance:
            flags.append(f"tolerance not reached on the dense check grid (both ways): "
                         f"max_error {measured.max_error:.3g} > {tolerance:.3g}")
        flags += cusp_flags(source, distance)
        result.name = f"{source.name}.offset"
        result.meta = {"method": baseline, "distance": distance, "tolerance": tolerance,
                       "source": [source.name], "degree": [3, 3], **measured.meta(),
                       "seconds": time.perf_counter() - start}
        if flags:
            result.meta["flags"] = flags
        results.append(result)
    if len(entities) == 2:
        add_join_figures(entities, results)
    if progress:
        progress(1.0, f"{baseline}: done")
    return results


def add_join_figures(sources: Sequence[BSplineSurface], results: Sequence[BSplineSurface]) -> None:
    """max_gap / max_crease_deg of the two results along their sources' common boundary."""
    try:
        common = boundary.find_common_boundary(*sources)
    except InputError:
        return  # two surfaces that do not touch: nothing to measure
    join = boundary.measure_join(results[0], results[1], common)
    for result in results:
        result.meta["max_gap"] = join.max_gap
        result.meta["max_crease_deg"] = join.max_crease_deg


def cusp_flags(source: BSplineSurface, distance: float) -> list[str]:
    """Where the offset folds: 1 - d k = 0 for a principal curvature k (signed along N, so that
    O_u = (1 - d k) S_u along a principal direction); the region is named, not fitted silently."""
    folds = fitting.fold_region(source, distance)  # an adaptive search (folded_spans)
    if folds is None:
        return []
    _, (ua, ub), (va, vb) = folds
    return [f"cusps: the offset of {source.name} by {distance:g} folds where d * curvature >= 1,"
            f" u in [{ua:.4g}, {ub:.4g}], v in [{va:.4g}, {vb:.4g}]"]


# ---------------------------------------------------------------- grids and their errors

def knot_breaks(knots: Knots, degree: int) -> Parameters:
    """The distinct knots inside (and at the ends of) the domain: the Bezier piece breaks."""
    lo, hi = knots[degree], knots[len(knots) - degree - 1]
    return np.unique(np.clip(knots, lo, hi))


def cell_samples(breaks: Parameters, per_cell: int) -> Parameters:
    """per_cell equally spaced parameters in each interval, its ends included: (cells, per_cell)."""
    local = np.linspace(0.0, 1.0, per_cell)
    return breaks[:-1, None] + np.diff(breaks)[:, None] * local


def cell_errors(result: BSplineSurface, source: BSplineSurface, distance: float,
                breaks_u: Parameters, breaks_v: Parameters,
                per_cell: int = CHECK_PER_CELL) -> Array:
    """Distance from the exact offset to the result at per_cell^2 samples in each cell (its
    edges included): (cells_u, cells_v, per_cell, per_cell)."""
    su, sv = cell_samples(breaks_u, per_cell), cell_samples(breaks_v, per_cell)
    uu = np.broadcast_to(su[:, None, :, None], (len(su), len(sv), per_cell, per_cell)).ravel()
    vv = np.broadcast_to(sv[None, :, None, :], (len(su), len(sv), per_cell, per_cell)).ravel()
    exact = fitting.offset_points(source, distance, uu, vv)
    dist, _ = nearest.distances(result, exact, np.column_stack([uu, vv]))
    return dist.reshape(len(su), len(sv), per_cell, per_cell)


def node_grid(source: BSplineSurface, distance: float, breaks_u: Parameters,
              breaks_v: Parameters) -> tuple[Points, ...]:
    """(O, O_u, O_v, O_uv) of the exact offset at every node of the grid: each (mu+1, mv+1, 3)."""
    uu, vv = (a.ravel() for a in np.meshgrid(breaks_u, breaks_v, indexing="ij"))
    shape = (len(breaks_u), len(breaks_v), 3)
    return tuple(d.reshape(shape) for d in fitting.offset_derivatives(source, distance, uu, vv))


def too_fine(breaks_u: Parameters, breaks_v: Parameters) -> bool:
    return max(len(breaks_u), len(breaks_v)) - 1 > MAX_CELLS


def gave_up(source: BSplineSurface, tolerance: float) -> list[str]:
    return [f"tolerance {tolerance:.3g} not reached for {source.name} within {MAX_ROUNDS} "
            f"refinements / {MAX_CELLS} cells"]


def doubled_until_within(
        source: BSplineSurface, tolerance: float,
        fit_cells: Callable[[Parameters, Parameters], tuple[BSplineSurface, float]]
) -> tuple[BSplineSurface, list[str]]:
    """Farouki's and the independent fit's refinement: every Bezier piece cut into n x n equal
    cells, n = 1, 2, 4, ..., until fit_cells(breaks_u, breaks_v) -> (result, error at the cell
    samples) is within the tolerance; flagged when the cells would become too many."""
    base_u = knot_breaks(source.knots[0], source.degree[0])
    base_v = knot_breaks(source.knots[1], source.degree[1])
    n = 1
    for _ in range(MAX_ROUNDS + 1):
        result, error = fit_cells(fitting.subdivide(base_u, n), fitting.subdivide(base_v, n))
        if error <= tolerance:
            return result, []
        if too_fine(fitting.subdivide(base_u, 2 * n), fitting.subdivide(base_v, 2 * n)):
            break
        n *= 2
    return result, gave_up(source, tolerance)


# ---------------------------------------------------------------- Farouki: Hermite patches

def farouki(source: BSplineSurface, distance: float,
            tolerance: float) -> tuple[BSplineSurface, list[str]]:
    """Bicubic Hermite patches on n x n equal cells of each Bezier piece, n = 1, 2, 4, ..."""
    def hermite_patches(breaks_u, breaks_v):
        corner = node_grid(source, distance, breaks_u, breaks_v)
        net = fitting.hermite_nets(corner, np.diff(breaks_u), np.diff(breaks_v))
        result = fitting.net_surface(net, breaks_u, breaks_v, source.name)
        return result, cell_errors(result, source, distance, breaks_u, breaks_v).max()
    return doubled_until_within(source, tolerance, hermite_patches)


# ---------------------------------------------------------------- Hoschek: adaptive patches

def edge_cubics(source: BSplineSurface, distance: float, corner: Sequence[Points],
                breaks_run: Parameters, breaks_fixed: Parameters,
                along_u: bool) -> tuple[ControlPoints, Parameters]:
    """Hoschek's boundary cubics on every grid line: (cells_run, lines, 4, 3) control points of
    the cubics from node to node along u (along_u) or v at the fixed lines' parameters."""
    o, ou, ov, _ = corner
    if not along_u:  # work as if the edges ran along u: swap the grid axes
        o, ou = np.swapaxes(o, 0, 1), np.swapaxes(ov, 0, 1)
    local = np.arange(1, EDGE_SAMPLES + 1) / (EDGE_SAMPLES + 1)
    steps = np.diff(breaks_run)
    run = breaks_run[:-1, None] + steps[:, None] * local             # (cells, samples)
    cells, lines = len(steps), len(breaks_fixed)
    run_all = np.broadcast_to(run[:, None, :], (cells, lines, EDGE_SAMPLES)).ravel()
    fixed_all = np.broadcast_to(breaks_fixed[None, :, None], (cells, lines, EDGE_SAMPLES)).ravel()
    uu, vv = (run_all, fixed_all) if along_u else (fixed_all, run_all)
    points = fitting.offset_points(source, distance, uu, vv).reshape(cells * lines, EDGE_SAMPLES, 3)
    scale = (steps / 3.0)[:, None, None]
    d0, d3 = (ou[:-1] * scale).reshape(-1, 3), (ou[1:] * scale).reshape(-1, 3)
    cubics = fitting.end_tangent_cubics(local, points, o[:-1].reshape(-1, 3),
                                        o[1:].reshape(-1, 3), d0, d3)
    return cubics.reshape(cells, lines, 4, 3), run


def hoschek_net(source: BSplineSurface, distance: float, breaks_u: Parameters,
                breaks_v: Parameters) -> ControlPoints:
    """The C0 net of Hoschek patches on the grid breaks_u x breaks_v (docs/methods/satoh.md)."""
    corner = node_grid(source, distance, breaks_u, breaks_v)
    mu, mv = len(breaks_u) - 1, len(breaks_v) - 1
    net = np.zeros((3 * mu + 1, 3 * mv + 1, 3))
    along_u, _ = edge_cubics(source, distance, corner, breaks_u, breaks_v, True)    # (mu, mv+1)
    along_v, _ = edge_cubics(source, distance, corner, breaks_v, breaks_u, False)   # (mv, mu+1)
    rows_u = 3 * np.arange(mu)[:, None] + np.arange(4)                             # (mu, 4)
    net[rows_u[:, None, :], (3 * np.arange(mv + 1))[None, :, None]] = along_u
    rows_v = 3 * np.arange(mv)[:, None] + np.arange(4)
    net[(3 * np.arange(mu + 1))[None, :, None], rows_v[:, None, :]] = along_v
    local = np.arange(1, INNER_SAMPLES + 1) / (INNER_SAMPLES + 1)
    lu, lv = (a.ravel() for a in np.meshgrid(local, local, indexing="ij"))
    uu = (breaks_u[:-1, None, None] + np.diff(breaks_u)[:, None, None] * lu).repeat(mv, 1)
    vv = np.broadcast_to(breaks_v[None, :-1, None] + np.diff(breaks_v)[None, :, None] * lv,
                         (mu, mv, len(lv)))
    points = fitting.offset_points(source, distance, uu.ravel(), vv.ravel())
    patches = fitting.patch_nets(net, mu, mv)
    patches = fitting.inner_points(patches, lu, lv, points.reshape(mu * mv, len(lu), 3))
    patches = patches.reshape(mu, mv, 4, 4, 3)
    for a in (1, 2):
        for b in (1, 2):
            rows, cols = 3 * np.arange(mu)[:, None] + a, 3 * np.arange(mv)[None, :] + b
            net[rows, cols] = patches[:, :, a, b]
    # C1 between neighbouring patches by Becker's least-moving adjustments (Eqs. 3.1-3.6; the
    # pair method's Step 3, shared)
    becker_c1(net, np.diff(breaks_u), np.diff(breaks_v), periodic=False)
    return net


def hoschek_splits(errors: Array, tolerance: float) -> tuple[Mask, Mask]:
    """Which u / v intervals to bisect (Sec. 3.2 Step 2): a patch failing on its u-running
    edges is bisected in u, on its v-running edges in v; one failing inside is bisected across
    the direction whose halves' excess errors differ most. errors: (mu, mv, k, k) at the cell
    samples (their first / last rows lie on the patch edges)."""
    excess = np.maximum(errors - tolerance, 0.0)
    failing = errors.max(axis=(2, 3)) > tolerance
    edge_u = np.maximum(errors[:, :, :, 0], errors[:, :, :, -1]).max(axis=2) > tolerance
    edge_v = np.maximum(errors[:, :, 0, :], errors[:, :, -1, :]).max(axis=2) > tolerance
    half = errors.shape[2] // 2
    diff_u = np.abs(excess[:, :, :half].sum((2, 3)) - excess[:, :, -half:].sum((2, 3)))
    diff_v = np.abs(excess[:, :, :, :half].sum((2, 3)) - excess[:, :, :, -half:].sum((2, 3)))
    split_u = failing & (edge_u | (~edge_v & (diff_u >= diff_v)))
    split_v = failing & (edge_v | (~edge_u & (diff_v > diff_u)))
    return split_u.any(axis=1), split_v.any(axis=0)


def hoschek(source: BSplineSurface, distance: float,
            tolerance: float) -> tuple[BSplineSurface, list[str]]:
    """Hoschek-style patches on a tensor grid refined where the patches miss the tolerance."""
    breaks_u = knot_breaks(source.knots[0], source.degree[0])
    breaks_v = knot_breaks(source.knots[1], source.degree[1])
    for _ in range(MAX_ROUNDS + 1):
        net = hoschek_net(source, distance, breaks_u, breaks_v)
        result = fitting.net_surface(net, breaks_u, breaks_v, source.name)
        errors = cell_errors(result, source, distance, breaks_u, breaks_v)
        if errors.max() <= tolerance:
            return result, []
        split_u, split_v = hoschek_splits(errors, tolerance)
        new_u, new_v = fitting.bisect(breaks_u, split_u), fitting.bisect(breaks_v, split_v)
        if too_fine(new_u, new_v):
            break
        breaks_u, breaks_v = new_u, new_v
    return result, gave_up(source, tolerance)


# ---------------------------------------------------------------- independent B-spline fit

def cubic_knots(breaks: Parameters) -> Knots:
    return np.r_[[breaks[0]] * 3, breaks, [breaks[-1]] * 3]


def least_squares_surface(source: BSplineSurface, distance: float, breaks_u: Parameters,
                          breaks_v: Parameters) -> BSplineSurface:
    """The bicubic B-spline with simple knots at the breaks closest in least squares to the
    exact offset on a product grid of equally spaced samples (NURBS Book Sec. 9.4.3): the
    tensor structure splits the problem into one solve per direction."""
    ku, kv = cubic_knots(breaks_u), cubic_knots(breaks_v)
    su = fitting.subdivide(breaks_u, SAMPLES_PER_SPAN)
    sv = fitting.subdivide(breaks_v, SAMPLES_PER_SPAN)
    uu, vv = (a.ravel() for a in np.meshgrid(su, sv, indexing="ij"))
    points = fitting.offset_points(source, distance, uu, vv).reshape(len(su), len(sv), 3)
    nu, nv = basis_matrix(ku, 3, su)[0], basis_matrix(kv, 3, sv)[0]
    half = np.linalg.lstsq(nu, points.reshape(len(su), -1), rcond=None)[0]
    half = half.reshape(-1, len(sv), 3).transpose(1, 0, 2).reshape(len(sv), -1)
    net = np.linalg.lstsq(nv, half, rcond=None)[0].reshape(nv.shape[1], -1, 3).transpose(1, 0, 2)
    return BSplineSurface((3, 3), (ku, kv), net, name=source.name)


def independent(source: BSplineSurface, distance: float,
                tolerance: float) -> tuple[BSplineSurface, list[str]]:
    """One least-squares bicubic B-spline per surface, its knot spans doubled until it fits."""
    def fitted(breaks_u, breaks_v):
        result = least_squares_surface(source, distance, breaks_u, breaks_v)
        return result, cell_errors(result, source, distance, breaks_u, breaks_v).max()
    return doubled_until_within(source, tolerance, fitted)


FITS = {"farouki": farouki, "hoschek": hoschek, "independent": independent}
