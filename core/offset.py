"""One entry point for every offset method: `offset(entities, method, distance, ...)`.

Each method (core.methods.METHODS, the one table of them) has a function
`offset_entities(entities, distance, tolerance, **options) -> list of entities`; the result
entities carry `meta` (method, distance, tolerance, bound / gap / crease, seconds, ...). This
module only validates the common arguments and dispatches; the batch command and the `offset`
operator both come through here.

Options (each method takes the ones it understands and refuses unknown ones):
  fit="polygon"|"interpolate", trim=True, distance_field=<ScalarSpline>, angle_tolerance=deg,
  grid=(m, n), progress=callable(fraction, message) or None.
  distance_field is ONE exchange.ScalarSpline on the entities' (shared) domain, used for every
  entity given; a caller with a field per entity (the offset operator's ramps and radius
  fields, bridge/distance_fields.py: a dict entity name -> field) calls offset() once per
  entity with that entity's field.
"""
import math

from . import methods
from .splines.bspline import check_normals
from .errors import InputError


def offset(entities, method, distance, tolerance=None, **options):
    """Offset `entities` (engine objects) by `distance` (a length, signed along S_u x S_v)."""
    if not entities:
        raise InputError("nothing to offset: no surface or curve given")
    if not (isinstance(distance, (int, float)) and math.isfinite(distance)):
        raise InputError(f"distance must be a finite length, got {distance!r}")
    if distance == 0 and options.get("distance_field") is None:
        raise InputError("distance must not be 0 (give a length, or a distance field)")
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance must be a positive length, got {tolerance!r}")
    chosen = methods.method(method)
    check_work(entities)
    for entity in entities:
        if getattr(entity, "kind", None) == "bspline_surface":
            check_normals(entity)
    options = {key: value for key, value in options.items() if value is not None}
    if chosen.name == "pair" and "angle_tolerance" in options:
        check_pair_work(list(entities), float(distance), options["angle_tolerance"])
    return chosen.offset_entities(list(entities), float(distance), tolerance, **options)


MAX_PATCHES = 40000  # Bezier patches (knot spans) of one entity an offset or an inspection takes:
# elber's own refinement cap (elber.MAX_PIECES); memory grows with them: elber on a bicubic
# 200 x 200 net (38,809 patches) peaked at 1.5 GB after 38 s, a 1000 x 1000 net (994,009)
# ran out of 6 GB after 98 s; the inspection mesh has a vertex per span corner at least


def patch_counts(entity):
    """The knot spans (Bezier pieces) of an entity in each of its directions: distinct knots
    inside its domain, less one (a triangular patch: one)."""
    import numpy as np
    kind = getattr(entity, "kind", None)
    if kind == "bspline_surface":
        knots, degrees = entity.knots, entity.degree
    elif kind == "bspline_curve":
        knots, degrees = (entity.knots,), (entity.degree,)
    else:  # a triangular patch (one piece); anything else is the method's to refuse
        return (1,)
    counts = []
    for k, p in zip(knots, degrees):
        k = np.asarray(k, float)
        lo, hi = k[p], k[len(k) - p - 1]
        counts.append(max(1, len(np.unique(k[(k >= lo) & (k <= hi)])) - 1))
    return tuple(counts)


def check_work(entities, limit=None):
    """InputError, before any work, for an entity of more than MAX_PATCHES Bezier patches
    (the work and the memory of every method and of the inspection grow with them), saying
    what to do."""
    import numpy as np
    limit = MAX_PATCHES if limit is None else limit
    for entity in entities:
        counts = patch_counts(entity)
        total = int(np.prod(counts))
        if total > limit:
            raise InputError(
                f"{entity.name}: {total:,} Bezier patches ({' x '.join(map(str, counts))} knot "
                f"spans) are more than the {limit:,} one surface may have here (time and memory "
                f"grow with them: minutes and gigabytes beyond it): reduce its control net "
                f"(fewer knots: refit or decimate it) or split it into surfaces of at most "
                f"{limit:,} patches each")


PAIR_BYTES_PER_SAMPLE = 256      # peak memory of the pair method per sample of its first grid
PAIR_MEMORY_BUDGET = 1.5 * 2**30  # (measured on the bottle: 2.2e6 samples at 0.3 degrees ran in
# 0.6 GB, 9.8e6 at 0.1 in 2.5 GB, 1.5e7 at 0.03 in 3.8 GB; 0.01 ran out of 4 GB after 38 s)
PAIR_SUGGESTED_ANGLES = (0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0)


def pair_samples(entities, distance, angle_deg):
    """The number of exact offset points the pair method samples on its first patch grid at
    this angle tolerance (its Step 1: every patch edge bisected until the end tangents of its
    sections differ by less than the angle, at most 2^MAX_EDGE_DEPTH times; then each surface's
    union grid of the edges' parameters). Later rounds refine where the error asks, so the
    method's peak memory is about PAIR_BYTES_PER_SAMPLE times this or more. The edges are
    sampled as the method samples them (1-D work: a fraction of a second)."""
    import numpy as np

    from . import boundary, pair
    a, b = entities
    found = boundary.find_common_boundary(a, b, 1e-6 * boundary.model_size(a, b))
    frames = [pair.frame_of(a, distance, found.edge_a, False),
              pair.frame_of(b, distance, found.edge_b, found.reversed)]
    s_breaks = [pair.knot_breaks(f.surface.knots[f.cross_axis], f.s_range) for f in frames]
    t_breaks = np.union1d(*[pair.knot_breaks(f.surface.knots[1 - f.cross_axis], f.t_range)
                            for f in frames])
    while len(t_breaks) - 1 < pair.MIN_COUPLES:
        t_breaks = pair.bisect(t_breaks, np.ones(len(t_breaks) - 1, bool))
    total = 0
    for frame, breaks in zip(frames, s_breaks):
        ms, mt = len(breaks) - 1, len(t_breaks) - 1
        ii, jj = (x.ravel() for x in np.meshgrid(np.arange(ms + 1), np.arange(mt), indexing="ij"))
        kk, ll = (x.ravel() for x in np.meshgrid(np.arange(ms), np.arange(mt + 1), indexing="ij"))
        starts = np.concatenate([np.stack([breaks[ii], t_breaks[jj]], axis=1),
                                 np.stack([breaks[kk], t_breaks[ll]], axis=1)])
        steps = np.concatenate([np.stack([np.zeros(ii.size), np.diff(t_breaks)[jj]], axis=1),
                                np.stack([np.diff(breaks)[kk], np.zeros(kk.size)], axis=1)])
        edge, tau, _, _ = pair._adaptive_samples(frame, starts, steps, angle_deg)
        along_t = edge < ii.size  # edges along t (patch column jj), the others along s (row kk)
        columns = np.unique(np.column_stack([jj[edge[along_t]], tau[along_t]]), axis=0)
        rows = np.unique(np.column_stack([kk[edge[~along_t] - ii.size], tau[~along_t]]), axis=0)
        total += len(rows) * len(columns)
    return total


def check_pair_work(entities, distance, angle_deg):
    """InputError, before any work, when the pair method at this angle tolerance would sample
    more than PAIR_MEMORY_BUDGET holds (pair_samples), saying which angle tolerance fits; other
    bad arguments are left to the method to refuse."""
    from .bspline import BSplineSurface
    angle = float(angle_deg)
    if not (len(entities) == 2 and all(isinstance(e, BSplineSurface) for e in entities)
            and math.isfinite(angle) and 0 < angle < 90):
        return
    try:
        samples = pair_samples(entities, distance, angle)
    except InputError:
        return  # no common boundary and the like: the method says so itself
    if samples * PAIR_BYTES_PER_SAMPLE <= PAIR_MEMORY_BUDGET:
        return
    fits = next((a for a in PAIR_SUGGESTED_ANGLES if a > angle and pair_samples(
        entities, distance, a) * PAIR_BYTES_PER_SAMPLE <= PAIR_MEMORY_BUDGET), None)
    advice = (f"give an angle tolerance of at least {fits:g} degrees (--angle-tolerance; the "
              f"default is 1)" if fits is not None else
              "this model's knot grid is too fine for the pair method (use elber)")
    raise InputError(
        f"pair: an angle tolerance of {angle:g} degrees needs about "
        f"{samples * PAIR_BYTES_PER_SAMPLE / 2**30:.1f} GB ({samples:,} samples of the exact "
        f"offset on the first patch grid alone; at most "
        f"{PAIR_MEMORY_BUDGET / 2**30:.1f} GB are allowed): {advice}")


# the quality figures of a result (docs/DESIGN.md "Tolerance, error and bounds"): certified_bound
# proved from the coefficients; max_error the sampled distance from the exact offset S + d N,
# both ways (the larger of max_error_to_offset, result -> offset, and max_error_from_offset,
# offset -> result: core.fitting.OffsetDistance); spline_distance the exact method's quadratic
# spline's own distance from the surface (not its offsets' error)
SUMMARY_KEYS = ("certified_bound", "sampled_spans", "sampled_bound", "max_gap", "max_crease_deg", "max_error",
                "max_error_to_offset", "max_error_from_offset", "spline_distance", "degree",
                "degenerate_points", "flags")


def summary_lines(results):
    """One human line per result: its name and the quality figures its method measured."""
    lines = []
    for entity in results:
        figures = [f"{key}={entity.meta[key]}" for key in SUMMARY_KEYS if key in entity.meta]
        lines.append(" ".join([entity.name] + figures))
    return lines
