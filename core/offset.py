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

Trims (formats.trims: a surface's trimming loops in (u, v), from a CAD file) are the one thing
done here for every method, after it returns (carry_trims): a result of a method that keeps
its base surface's parameter domain (methods.KEEPS_DOMAIN: S + d N at the base's own (u, v)) on that
same domain gets the base's `trims` exactly and `meta["trims_from_source"] = True`; any other
result of a trimmed base says `trims_from_source: False` and why in `trims_not_carried` (the
pair method's nets live in their own frames, the exact method's pieces are triangular patches:
no (u, v) of the base), never a silent loss. Untrimmed bases' results are as before.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from . import methods
from .splines import triangular
from .splines.bspline import bounding_box_diagonal, check_normals
from .splines.entities import Entity
from .errors import InputError


def offset(entities: Sequence[Entity], method: str, distance: float, tolerance: float | None = None,
           **options: Any) -> list[Entity]:
    """Offset `entities` (engine objects) by `distance` (a length, signed along S_u x S_v)."""
    if not entities:
        raise InputError("nothing to offset: no surface or curve given")
    if not isinstance(distance, (int, float)):
        raise InputError(f"distance must be a finite length, got {distance!r}")
    check_finite(distance)
    if distance == 0 and options.get("distance_field") is None:
        raise InputError("distance must not be 0 (give a length, or a distance field)")
    check_tolerance(tolerance)
    chosen = methods.method(method)
    check_work(entities)
    for entity in entities:
        if getattr(entity, "kind", None) == "bspline_surface":
            check_normals(entity)
        elif getattr(entity, "kind", None) == "triangular_bezier":
            triangular.check_normals(entity)
    options = {key: value for key, value in options.items() if value is not None}
    results = chosen.offset_entities(list(entities), float(distance), tolerance, **options)
    return carry_trims(entities, results, chosen.name)


# ---------------------------------------------------------------- the one rule for lengths
# The batch (batch/cli.py, batch/inspect.py through batch/inputs.py) and every operator that
# takes a length (operators/offset.py, paint.py, shell_preview.py) check their distance,
# tolerance and shell thickness here, before any work, with these very messages.

DISTANCE_TO_MODEL = 1e6  # an offset distance beyond 1e6 bounding-box diagonals of the model
# is refused, as is a distance or a model larger than this: squares and products of lengths
# stay far inside float64, coordinates inside the float32 of the meshes (PLY, Blender: 3.4e38)
LARGEST_LENGTH = 1e30
SMALLEST_LENGTH = 1e-30  # a model (or a distance) smaller than this is refused the same way:
# squares and products of its lengths would leave float64 at the other end (underflow)


def check_finite(value: float, what: str = "distance") -> float:
    """InputError for a length that is not a finite number (NaN, inf)."""
    if not math.isfinite(float(value)):
        raise InputError(f"{what} must be a finite length, got {value!r}")
    return float(value)


def check_distance_scale(entities: Sequence[Entity], distance: float,
                         what: str = "distance") -> float:
    """InputError for an offset distance absurd for the model: not finite (check_finite),
    |distance| beyond DISTANCE_TO_MODEL bounding-box diagonals of its control points, or
    beyond LARGEST_LENGTH, or a model whose diagonal is beyond LARGEST_LENGTH or below
    SMALLEST_LENGTH (no practical extent: any distance is absurd for it), or a distance below
    SMALLEST_LENGTH. 0 passes (whether 0 means anything is the caller's to say)."""
    return check_length_for_size(distance, bounding_box_diagonal(*entities) if entities else None,
                                 what)


def check_length_for_size(distance: float, diagonal: float | None,
                          what: str = "distance") -> float:
    """check_distance_scale's rule for a model of this bounding-box diagonal (None: no model,
    only the distance's own range is checked); for a caller holding the size, not the
    entities (a shell preview's live update: its welded vertices' diagonal)."""
    check_finite(distance, what)
    size, has_model = abs(float(distance)), diagonal is not None
    diagonal = float(diagonal) if has_model else 0.0
    if not diagonal <= LARGEST_LENGTH:
        raise InputError(f"the model is too large to compute with (its bounding-box diagonal is"
                         f" {diagonal:.4g}, at most {LARGEST_LENGTH:g} is possible): scale it down")
    if has_model and diagonal < SMALLEST_LENGTH:
        raise InputError(f"the model is too small to compute with (its bounding-box diagonal is"
                         f" {diagonal:.4g}, at least {SMALLEST_LENGTH:g} is needed): scale it up")
    if 0 < size < SMALLEST_LENGTH:
        raise InputError(f"{what} {distance:g} is too small to compute with: give a length of"
                         f" at least {SMALLEST_LENGTH:g} in the model's units (scale the model"
                         f" up with it)")
    if math.isfinite(diagonal) and diagonal > 0 and size > DISTANCE_TO_MODEL * diagonal:
        raise InputError(f"{what} {distance:g} is absurd for this model (its bounding-box"
                         f" diagonal is {diagonal:.4g}): give a length of at most"
                         f" {DISTANCE_TO_MODEL:g} x the diagonal"
                         f" ({DISTANCE_TO_MODEL * diagonal:.4g})"
                         f" in the model's units")
    if size > LARGEST_LENGTH:
        raise InputError(f"{what} {distance:g} is too large to compute with: give a length of"
                         f" at most {LARGEST_LENGTH:g} in the model's units")
    return float(distance)


def check_tolerance(tolerance: float | None) -> float | None:
    """InputError for a tolerance that is not a positive finite length (None: the method's
    default, relative to the model, passes)."""
    if tolerance is not None and not (isinstance(tolerance, (int, float))
                                      and math.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance must be a positive length, got {tolerance!r}")
    return tolerance


def check_thickness(entities: Sequence[Entity], thickness: float) -> float:
    """InputError for a shell thickness of 0 (a shell needs a wall), or one absurd for the
    model as a distance is (check_distance_scale: NaN, inf, beyond 1e6 diagonals)."""
    check_finite(thickness, "shell thickness")
    if thickness == 0:
        raise InputError("shell thickness is 0: a shell needs a wall, set Shell Thickness in "
                         "the panel (negative: towards -S_u x S_v)")
    return check_distance_scale(entities, thickness, "shell thickness")


def carry_trims(entities: Sequence[Entity], results: list[Entity], method: str) -> list[Entity]:
    """The results, those of trimmed base surfaces with the base's trims (the same loops, the
    same curves) where the method keeps the base's parameter domain and the result lies on it,
    saying so in meta (`trims_from_source`, and `trims_not_carried` with the reason where the
    trims were not carried)."""
    trimmed = {e.name: e for e in entities
               if getattr(e, "kind", None) == "bspline_surface" and getattr(e, "trims", None)}
    if not trimmed:
        return results
    for result in results:
        source = getattr(result, "meta", {}).get("source", [])
        names = [source] if isinstance(source, str) else list(source)  # (a list of names)
        bases = [trimmed[name] for name in names if name in trimmed]
        if not bases:
            continue
        base = bases[0]
        reason = None
        if method not in methods.KEEPS_DOMAIN:
            reason = (f"the {method} method does not keep the base surface's parameter domain"
                      f" (u, v), so the trims of {base.name} do not apply to this result")
        elif getattr(result, "kind", None) != "bspline_surface" or len(bases) > 1:
            reason = (f"this result is not one surface on the parameter domain of {base.name}"
                      f" alone, so its trims do not apply")
        elif tuple(map(tuple, result.domain)) != tuple(map(tuple, base.domain)):
            reason = (f"this result's parameter domain {result.domain} is not that of"
                      f" {base.name} ({base.domain}), so its trims do not apply")
        if reason is None:
            result.trims = [list(loop) for loop in base.trims]
            result.meta["trims_from_source"] = True
        else:
            result.meta["trims_from_source"] = False
            result.meta["trims_not_carried"] = reason
    return results


MAX_PATCHES = 40000  # Bezier patches (knot spans) of one entity an offset or an inspection takes:
# elber's own refinement cap (elber.MAX_PIECES); memory grows with them: elber on a bicubic
# 200 x 200 net (38,809 patches) peaked at 1.5 GB after 38 s, a 1000 x 1000 net (994,009)
# ran out of 6 GB after 98 s; the inspection mesh has a vertex per span corner at least


def patch_counts(entity: Entity) -> tuple[int, ...]:
    """The knot spans (Bezier pieces) of an entity in each of its directions: distinct knots
    inside its domain, less one (a triangular patch: one)."""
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


def check_work(entities: Iterable[Entity], limit: int | None = None) -> None:
    """InputError, before any work, for an entity of more than MAX_PATCHES Bezier patches
    (the work and the memory of every method and of the inspection grow with them), saying
    what to do."""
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


# the quality figures of a result (docs/DESIGN.md "Tolerance, error and bounds"): certified_bound
# proved from the coefficients; max_error the sampled distance from the exact offset S + d N,
# both ways (the larger of max_error_to_offset, result -> offset, and max_error_from_offset,
# offset -> result: core.fitting.OffsetDistance); spline_distance the exact method's quadratic
# spline's own distance from the surface (not its offsets' error)
SUMMARY_KEYS = ("certified_bound", "sampled_spans", "sampled_bound", "max_gap", "max_crease_deg",
                "max_error",
                "max_error_to_offset", "max_error_from_offset", "spline_distance", "degree",
                "degenerate_points", "flags")


def summary_lines(results: Iterable[Entity]) -> list[str]:
    """One human line per result: its name and the quality figures its method measured."""
    lines = []
    for entity in results:
        figures = [f"{key}={entity.meta[key]}" for key in SUMMARY_KEYS if key in entity.meta]
        lines.append(" ".join([entity.name] + figures))
    return lines
