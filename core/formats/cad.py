"""The CAD files the engine reads and writes, by suffix, one `read` and one `write` for all of
them: what the batch command (batch/inputs.py, batch/cli.py) and Blender's File > Import
(operators/import_cad.py) and File > Export (operators/export_cad.py) share.

FORMATS maps a suffix (lower case) to the reader module of core.formats and the format's name;
`read(path, progress)` picks the reader by the suffix (case-insensitive) and returns its
(entities, report). Every failure is an InputError naming the file: a missing file, a missing
reader package (pyiges, rhino3dm: bundled wheels of the extension), a file the reader refuses,
an error a reader meets in a corrupted file it did not check for, a file holding nothing the
engine reads (with the report's reasons). `write(path, entities)` picks the writer the same way
(rhino / iges / step `write`); what a format cannot hold (NOT_WRITTEN, the writer's
`not_written`) is counted and named in its report, never dropped silently.
"""
from __future__ import annotations

import copy
import importlib
import os
import pathlib
from collections.abc import Callable, Sequence

from ..errors import InputError
from ..splines.bspline import BSplineCurve, BSplineSurface
from .skips import Skipped

# suffix (lower case) -> (module of core.formats, name of the format)
FORMATS = {".igs": ("iges", "IGES"), ".iges": ("iges", "IGES"),
           ".stp": ("step", "STEP"), ".step": ("step", "STEP"),
           ".3dm": ("rhino", "Rhino .3dm")}


def format_of(path: str | os.PathLike) -> tuple[str, str] | None:
    """(module name, format name) of a CAD file's suffix (case-insensitive), or None."""
    return FORMATS.get(pathlib.Path(os.fspath(path)).suffix.lower())


def read(
        path: str | os.PathLike, progress: Callable[[float], None] | None = None
) -> tuple[list[BSplineSurface | BSplineCurve], list[str]]:
    """(entities, report) of the CAD file at `path` through its reader (core.formats.iges /
    step / rhino); `progress(fraction)` as the reader goes. InputError naming the file for
    anything wrong with it."""
    path = pathlib.Path(os.fspath(path))
    found = format_of(path)
    if found is None:
        raise InputError(f"{path}: not a CAD file this reads (suffixes: {', '.join(FORMATS)})")
    module, name = found
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if not path.is_file():
        raise InputError(f"{path}: not a file")
    reader = importlib.import_module(f".{module}", __package__)
    try:
        entities, report = reader.read(path, progress=progress)
    except InputError:
        raise
    except ImportError as err:
        raise InputError(f"{path}: reading {name} files needs the Python package "
                         f"{err.name or err} (pip install it, or use the extension's "
                         "bundled wheels)") from None
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, RuntimeError) as err:
        # what a reader meets in a corrupted file it did not check for: the file's fault
        raise InputError(f"{path}: a corrupted {name} file: {type(err).__name__}: "
                         f"{str(err)[:200]}") from None
    if not entities:
        skipped = f" ({'; '.join(report)})" if report else ""
        raise InputError(f"{path}: holds no surface or curve the engine reads{skipped}")
    return entities, report


# ---------------------------------------------------------------------------------- writing

# metres per unit of the units every writer here has (IGES's unit flags, STEP's SI prefixes and
# conversion-based units, Rhino's unit systems): the choices of Blender's File > Export
WRITTEN_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254, "ft": 0.3048}


def scaled(entity: object, factor: float, **meta: object) -> object:
    """A copy of the entity with its control points times `factor` and `meta` added to its
    meta: the same rational geometry in other units (weights, knots and trims unchanged; a
    meta value None removes the key)."""
    result = copy.copy(entity)
    result.points = entity.points * float(factor)
    result.meta = {key: value for key, value in {**entity.meta, **meta}.items()
                   if value is not None}
    return result


NOT_WRITTEN = {  # kinds no CAD writer takes, and why (an untrimmed triangular patch is
    # converted exactly: TENSOR_NOTE)
    "triangular_bezier": "a trimmed triangular Bezier patch: {format} has no triangular patch "
                         "entity and its trim (polynomial inequalities on the triangle) no exact "
                         "(u, v) curve loops; not converted",
    "bspline_scalar": "a scalar function (a distance field), not geometry",
}
TENSOR_NOTE = ("written as degenerate tensor-product patches of degree (n, n), exactly "
               "(TriangularBezier.tensor_patch: S(s, t) = a(s, (1 - s) t), the edge s = 1 the "
               "vertex p_n00)")


def spline_problem(entity: object) -> str | None:
    """Why a CAD writer cannot take the entity as a B-spline surface or curve, or None: the
    `not_written` of the .3dm and IGES writers (cad.write asks each writer)."""
    if not isinstance(entity, (BSplineSurface, BSplineCurve)):
        return f"not a B-spline surface or curve ({type(entity).__name__})"
    if isinstance(entity, BSplineCurve) and entity.points.shape[1] not in (2, 3):
        return f"a curve of {entity.points.shape[1]}-D points (2-D and 3-D ones are written)"
    return None


def real(value: float) -> str:
    """A double as IGES and STEP write reals: repr's shortest text that reads back to the same
    double (at most 17 significant digits), with a decimal point and an E exponent."""
    text = repr(float(value))
    mantissa, _, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += "."
    return mantissa + ("E" + exponent if exponent else "")


def units_of(entities: Sequence[object]) -> str | None:
    """The one unit name (meta `units`) of the entities that have one, or None; InputError when
    they disagree (a file has one unit)."""
    found = sorted({str(e.meta["units"]) for e in entities
                    if getattr(e, "meta", {}).get("units")})
    if len(found) > 1:
        raise InputError(f"the entities are in different units ({', '.join(found)}): a CAD file "
                         "has one unit (convert them to one first)")
    return found[0] if found else None


def write(path: str | os.PathLike, entities: Sequence[object], units: str | None = None,
          progress: Callable[[float], None] | None = None) -> tuple[int, list[str]]:
    """Write the entities a CAD format holds to the file at `path` through the writer of its
    suffix (core.formats.rhino / iges / step `write(path, entities, units)`; `units` defaults
    to units_of(entities)). Returns (entities written, report lines): each kind not written,
    its count and why (Skipped), the untrimmed triangular patches converted (TENSOR_NOTE), and
    the writer's notes. InputError when nothing can be written, before the file is made.
    `progress(fraction)` as the writer goes."""
    path = pathlib.Path(os.fspath(path))
    found = format_of(path)
    if found is None:
        raise InputError(f"{path}: not a CAD file this writes (suffixes: {', '.join(FORMATS)})")
    module, name = found
    writer = importlib.import_module(f".{module}", __package__)
    kept, skipped, converted = [], Skipped(), 0
    for entity in entities:
        kind = getattr(entity, "kind", type(entity).__name__)
        if kind == "triangular_bezier" and not entity.trim:
            entity = entity.tensor_patch()
            entity.meta["converted_from"] = f"triangular_bezier: {TENSOR_NOTE}"
            kind, converted = entity.kind, converted + 1
        why = NOT_WRITTEN.get(kind) or writer.not_written(entity)
        if why:
            skipped.add(kind, why.format(format=name))
        else:
            kept.append(entity)
    if not kept:
        reasons = f" ({'; '.join(skipped.report())})" if skipped.counts else ""
        raise InputError(f"{path}: nothing to write as {name}{reasons}")
    try:
        notes = writer.write(path, kept, units if units is not None else units_of(entities),
                             progress=progress)
    except ImportError as err:
        raise InputError(f"{path}: writing {name} files needs the Python package "
                         f"{err.name or err} (pip install it, or use the extension's bundled "
                         "wheels)") from None
    conversions = [f"{converted} untrimmed triangular Bezier patches {TENSOR_NOTE}"
                   ] if converted else []
    return len(kept), skipped.report() + conversions + list(notes or [])
