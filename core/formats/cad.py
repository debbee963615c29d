"""The CAD files the engine reads, by suffix, and one `read` for all of them: what the batch
command (batch/inputs.py) and Blender's File > Import (operators/import_cad.py) share.

FORMATS maps a suffix (lower case) to the reader module of core.formats and the format's name;
`read(path, progress)` picks the reader by the suffix (case-insensitive) and returns its
(entities, report). Every failure is an InputError naming the file: a missing file, a missing
reader package (pyiges, rhino3dm: bundled wheels of the extension), a file the reader refuses,
an error a reader meets in a corrupted file it did not check for, a file holding nothing the
engine reads (with the report's reasons).
"""
from __future__ import annotations

import importlib
import os
import pathlib
from collections.abc import Callable

from ..errors import InputError
from ..splines.bspline import BSplineCurve, BSplineSurface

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
