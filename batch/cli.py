"""The batch command of docs/DESIGN.md, one parser for `python <repo> SUB ...` and
`blender --command offset_inspector SUB ...`.

Subcommands: convert (a .blend's NURBS objects, a CAD file's surfaces and curves - IGES, STEP,
Rhino .3dm, core/formats/cad.py FORMATS - or an exchange file to the JSON exchange format or,
by the output's suffix, to a CAD file), offset (every entity of a file by one method, written
the same way), diagnose / render (batch/inspect.py: inspection meshes with the oi_* diagnostics
and report.json; PNG pictures and index.html; of a library of models - several inputs, folders,
globs - batch/library.py, on worker processes) and demo (the embedded default model).
`main(argv)` returns the exit code: 0 on success, 2 on bad input with one line
"offset_inspector: <reason>" on stderr and no output folder left behind that was not there
before; that includes a file system error (OSError: the path and its reason) and a computation
out of floating-point range or memory. numpy's floating-point warnings are never printed: a
command runs with them recorded, and a result that came out NaN or infinite (or an error raised
after such a warning) is refused in one line saying what to do. Every output file is written
whole or not at all (core.exchange.write_atomic). Programming errors keep their traceback.
bpy is imported only inside the subcommands that need it, so this module imports without it.
The inputs are read and checked, the output folders made, by batch/inputs.py; diagnose /
render (inspect, library) and demo are imported when they run. Exit 1 also when a library's
model failed (the rest written).
"""
import argparse
import json
import math
import pathlib
import re
import sys
import warnings

import numpy as np

from ..core import methods
from ..core.errors import InputError
from ..core.formats import cad
from ..core.inspection import diagnostics
from .inputs import (PROG, check_distance_scale, new_output_folder, read_entities,
                     release_stdout, say, write_entities)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
FIELD_DISTANCE = 0.0  # the constant distance core.offset is given with a distance field: the
# field alone is the distance (core.offset refuses 0 only without one; elber reads d(u, v))


class UsageError(Exception):
    """A bad command line, raised instead of argparse's usage print and exit."""


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # a value like -4e6 or -1e-3 is a negative number, not an option (argparse of Python
        # 3.11 knows -4 and -0.5 only and says "--distance: expected one argument")
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message):
        sub = self.prog[len(PROG):].strip()
        raise UsageError(f"{sub}: {message}" if sub else message)


def finite_float(text):
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


finite_float.__name__ = "number"  # argparse says "invalid number value: 'x'"


def positive_float(text):
    value = finite_float(text)
    if value <= 0:
        raise ValueError(text)
    return value


positive_float.__name__ = "positive number"


def grid_size(text):
    m, n = (int(part) for part in text.lower().split("x"))
    if m < 1 or n < 1:
        raise ValueError(text)
    return m, n


grid_size.__name__ = "MxN grid"


def output_path(text):
    if not text.strip():
        raise ValueError(text)
    return text


output_path.__name__ = "path (not empty)"

def method_name(text):
    """A method's name as the engine spells it: any case (the panel shows ELBER)."""
    return text.strip().lower()


method_name.__name__ = "method name"


def method_list(text):
    chosen = tuple(dict.fromkeys(part.strip().lower() for part in text.split(",")))
    if not chosen or any(m not in methods.NAMES for m in chosen):
        raise ValueError(text)
    return chosen


method_list.__name__ = f"comma-separated list of {'/'.join(methods.NAMES)}"


def worker_count(text):
    count = int(text)
    if count < 1:
        raise ValueError(text)
    return count


worker_count.__name__ = "worker count (a whole number, at least 1)"


CAD_SUFFIXES = "/".join(cad.FORMATS)
INPUT_METAVAR = "IN.json|IN.bpt|IN.blend|IN.igs|IN.stp|IN.3dm"
METHOD_CHOICES = ", ".join(methods.NAMES)
DIAGNOSTIC_CHOICES = ", ".join(name.lower() for name in diagnostics.ATTRIBUTES)
# offset's options by the engine's option name (core.methods.Method.options: which a method takes)
OPTION_FLAGS = {"fit": "--fit", "trim": "--no-trim", "distance_field": "--distance-field",
                "angle_tolerance": "--angle-tolerance", "grid": "--grid"}
LIBRARY_HELP = ("one model file, or several, folders (every model file in them, by suffix) and "
                "globs: a library, each model in its own subfolder of --out, one report.json "
                "and index.html for all")
WORKERS_HELP = ("a library's worker processes (default: this machine's cores; 1: one model "
                "after the other in this process; in Blender: 1)")
OUTPUTS = "OUT.json|OUT.3dm|OUT.igs|OUT.stp"  # the writer by the suffix (inputs.write_entities)


def build_parser():
    parser = _Parser(prog=PROG, allow_abbrev=False,
                     description="Offset Inspector batch command (docs/DESIGN.md, "
                                 "'Batch command').")
    subs = parser.add_subparsers(dest="command", required=True, metavar="SUBCOMMAND")

    convert = subs.add_parser("convert", help="NURBS objects of a .blend, the patches of a "
                                              ".bpt file, the surfaces and curves of a CAD file "
                                              "(" + CAD_SUFFIXES + ") or an exchange file, to "
                                              "an exchange JSON file or a CAD file (by OUT's "
                                              "suffix)")
    convert.add_argument("input", metavar=INPUT_METAVAR)
    convert.add_argument("-o", "--output", required=True, type=output_path, metavar=OUTPUTS)

    offset = subs.add_parser("offset", help="offset every entity of a file")
    offset.add_argument("input", metavar=INPUT_METAVAR)
    offset.add_argument("--method", required=True, type=method_name, choices=methods.NAMES,
                        help=f"one of {METHOD_CHOICES} (any case)")
    distance = offset.add_mutually_exclusive_group(required=True)  # a field is the distance
    distance.add_argument("--distance", type=finite_float, metavar="D")
    distance.add_argument("--distance-field", metavar="FILE",
                          help="variable distance d(u, v), instead of --distance: a JSON file "
                               "holding one bspline_scalar entity")
    offset.add_argument("--tolerance", type=positive_float, metavar="T")
    offset.add_argument("--fit", choices=("polygon", "interpolate"),
                        help="elber: how the approximation is made (default: fewer points)")
    offset.add_argument("--no-trim", action="store_true", help="elber: keep the curve loops")
    offset.add_argument("--angle-tolerance", type=positive_float, metavar="DEG",
                        help="pair: angle tolerance in degrees")
    offset.add_argument("--grid", type=grid_size, metavar="MxN",
                        help="exact: the spline grid of the quadratic approximation")
    offset.add_argument("-o", "--output", required=True, type=output_path, metavar=OUTPUTS)

    diagnose = subs.add_parser("diagnose", help="meshes with oi_* attributes and report.json")
    diagnose.add_argument("input", nargs="+", metavar=INPUT_METAVAR, help=LIBRARY_HELP)
    diagnose.add_argument("--distance", required=True, type=finite_float, metavar="D")
    diagnose.add_argument("--out", required=True, type=output_path, metavar="DIR")
    methods_help = (f"offset methods to run and inspect, comma-separated, any case, of "
                    f"{METHOD_CHOICES} (default {','.join(methods.BATCH_DEFAULT)}; exact "
                    f"takes seconds for a torus, minutes for a large file)")
    diagnose.add_argument("--methods", type=method_list, metavar="M,M", help=methods_help)
    grid_help = "exact: the spline grid of the quadratic approximation (as offset --grid)"
    diagnose.add_argument("--grid", type=grid_size, metavar="MxN", help=grid_help)
    tolerance_help = ("the tolerance every method is given (default 1e-3 of the bounding-box "
                      "diagonal of the file's surfaces; exact: of each surface's); report.json "
                      "records it with every default used")
    diagnose.add_argument("--tolerance", type=positive_float, metavar="T", help=tolerance_help)
    diagnose.add_argument("--workers", type=worker_count, metavar="N", help=WORKERS_HELP)

    render = subs.add_parser("render", help="render diagnostics to PNG")
    render.add_argument("input", nargs="+", metavar=INPUT_METAVAR, help=LIBRARY_HELP)
    render.add_argument("--distance", required=True, type=finite_float, metavar="D")
    render.add_argument("--diagnostic", required=True, metavar="NAME[,NAME]",
                        help=f"one or more, comma-separated, of {DIAGNOSTIC_CHOICES} (any "
                             "case): all pictured from one inspection")
    render.add_argument("--out", required=True, type=output_path, metavar="DIR")
    render.add_argument("--engine", choices=("workbench", "cycles"),
                        help="default workbench")
    render.add_argument("--views", action="store_true", help="render from four directions")
    render.add_argument("--methods", type=method_list, metavar="M,M", help=methods_help)
    render.add_argument("--grid", type=grid_size, metavar="MxN", help=grid_help)
    render.add_argument("--tolerance", type=positive_float, metavar="T", help=tolerance_help)
    render.add_argument("--workers", type=worker_count, metavar="N", help=WORKERS_HELP)

    demo = subs.add_parser("demo", help="the embedded default: a G1 bottle and a torus")
    demo.add_argument("--out", required=True, type=output_path, metavar="DIR")
    return parser


def run_convert(args):
    """A CAD file (by its suffix: no bpy needed), an exchange or .bpt file or a .blend to the
    exchange format (version 2: the surfaces' trims kept, each entity's units in its meta) or
    to a CAD file (by the output's suffix: inputs.write_entities)."""
    entities = read_entities(args.input)
    count = write_entities(args.output, entities)
    units = sorted({str(e.meta.get("units")) for e in entities if e.meta.get("units")})
    unit_note = f" (units: {', '.join(units)})" if units else ""
    say(f"wrote {count} entities to {args.output}{unit_note}")
    return EXIT_OK


def check_method_options(args):
    """InputError, before any work, for an option of offset the chosen method does not take
    (core.methods.Method.options), naming what it takes and which method takes the option."""
    chosen = methods.method(args.method)
    given = {"fit": args.fit, "trim": args.no_trim or None, "distance_field":
             args.distance_field, "angle_tolerance": args.angle_tolerance, "grid": args.grid}
    foreign = [name for name, value in given.items()
               if value is not None and name not in chosen.options]
    if not foreign:
        return
    takes = ", ".join(OPTION_FLAGS[name] for name in chosen.options) or "none of them"
    owners = "; ".join(
        f"{OPTION_FLAGS[name]} is for "
        f"{' / '.join(m.name for m in methods.METHODS if name in m.options)}"
        for name in foreign)
    raise InputError(f"offset: the {chosen.name} method does not take "
                     f"{', '.join(OPTION_FLAGS[name] for name in foreign)} (it takes {takes}; "
                     f"{owners})")


def run_offset(args):
    from ..core import offset
    check_method_options(args)
    entities = read_entities(args.input)
    field = None
    if args.distance_field:
        fields = [e for e in read_entities(args.distance_field) if e.kind == "bspline_scalar"]
        if len(fields) != 1:
            raise InputError(f"{args.distance_field}: must hold exactly one bspline_scalar entity")
        field = fields[0]
        values = np.asarray(field.values, dtype=float)
        if not np.any(values):
            raise InputError(f"{args.distance_field}: the distance field is 0 everywhere: an"
                             " offset by 0 is the surface itself (give a field that is not 0)")
        check_distance_scale(entities, values.flat[np.argmax(np.abs(values))],
                             f"{args.distance_field}: distance field value")
    else:
        check_distance_scale(entities, args.distance)
    distance = FIELD_DISTANCE if field is not None else args.distance
    results = offset.offset(entities, args.method, distance, args.tolerance,
                            fit=args.fit, trim=False if args.no_trim else None,
                            distance_field=field, angle_tolerance=args.angle_tolerance,
                            grid=args.grid)
    count = write_entities(args.output, results, units_from=entities)
    say(f"wrote {count} entities to {args.output}")
    for line in offset.summary_lines(results):
        say(line)
    return EXIT_OK


def run_demo(args):
    from . import demo
    with new_output_folder(args.out) as out:
        summary = demo.run(out)
    say(f"demo written to {out}: {json.dumps(summary, default=str)}")
    if summary.get("failed"):  # the rest of the tour is written; the failures are on stderr
        print(f"{PROG}: demo: {len(summary['failed'])} part(s) failed: "
              f"{', '.join(summary['failed'])}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def run_inspection(args):
    """diagnose / render: batch/inspect.py does the work on one model; several inputs (or a
    folder, a glob) are a library, inspected model by model by batch/library.py."""
    from . import library
    if library.is_library(args.input):
        return library.run(args, run_parsed)
    from . import inspect
    args.input = args.input[0]
    return getattr(inspect, args.command)(args)


COMMANDS = {"convert": run_convert, "demo": run_demo,
            "offset": run_offset, "diagnose": run_inspection, "render": run_inspection}


def _os_reason(err):
    """"PATH: reason" of a file system error (both paths of a rename or link)."""
    reason = err.strerror or str(err) or type(err).__name__
    paths = [str(p) for p in (err.filename, err.filename2) if p is not None]
    return f"{' -> '.join(paths)}: {reason}" if paths else reason


def _fail(reason):
    print(f"{PROG}: {' '.join(str(reason).split())}", file=sys.stderr)  # one line, always
    return EXIT_BAD_INPUT


NON_FINITE_ADVICE = ("the computation left the range of double precision: the model's"
                     " coordinates, weights, knots or the distance are too extreme for it;"
                     " scale them towards 1 (knot spans and weights of one spline of similar"
                     " sizes)")


def _first_numpy_warning(caught):
    """"numpy: <message> (file:line)" of the first floating-point RuntimeWarning, or None."""
    for warning in caught:
        if issubclass(warning.category, RuntimeWarning):
            where = f"{pathlib.Path(warning.filename).name}:{warning.lineno}"
            return f"numpy: {warning.message} ({where})"
    return None


def main(argv=None, in_blender=False):
    """Run one subcommand; return the exit code (0 ok, 2 bad input with a one-line reason).
    in_blender: run by `blender --command` (diagnose / render of a library default to one
    worker there: batch/library.py)."""
    try:
        args = build_parser().parse_args(sys.argv[1:] if argv is None else list(argv))
    except UsageError as err:
        return _fail(f"{err} (see --help)")
    except SystemExit as exit_:  # --help / -h printed the help
        return exit_.code if isinstance(exit_.code, int) else EXIT_OK
    args.in_blender = in_blender
    return run_parsed(args)


def run_parsed(args):
    """Run the parsed command line of one subcommand: numpy's warnings recorded, the failures
    turned into exit codes (_run); a library's workers run each model's diagnose / render
    through this too (batch/library.py: the single-model code path)."""
    caught = []  # the first few warnings, recorded, never printed

    def record(message, category, filename, lineno, file=None, line=None):
        if len(caught) < 10:
            caught.append(warnings.WarningMessage(message, category, filename, lineno))

    with warnings.catch_warnings(), \
            np.errstate(over="warn", invalid="warn", divide="warn", under="ignore"):
        warnings.simplefilter("always", RuntimeWarning)
        warnings.showwarning = record
        code = _run(args, caught)
    try:
        sys.stdout.flush()
    except (OSError, ValueError) as err:
        release_stdout()
        return _fail(f"cannot write to standard output: {getattr(err, 'strerror', None) or err}")
    return code


def _run(args, caught):
    try:
        return COMMANDS[args.command](args)
    except exchange_non_finite() as err:
        numpy_warning = _first_numpy_warning(caught)
        return _fail(f"{err}: {NON_FINITE_ADVICE}" + (f" ({numpy_warning})" if numpy_warning
                                                        else ""))
    except InputError as err:
        return _fail(err)
    # the last net: bad input that got past the checks into the computation or the file system
    except OSError as err:
        return _fail(_os_reason(err))
    except (OverflowError, FloatingPointError) as err:
        return _fail(f"a computation went out of floating-point range ({err}): the distance or"
                     " the model's coordinates are too large; scale the model or the distance")
    except MemoryError:
        return _fail("out of memory: the model or the distance needs more than this machine"
                     " has; try a smaller model or distance")
    except (ValueError, ArithmeticError, IndexError) as err:
        numpy_warning = _first_numpy_warning(caught)
        if numpy_warning is None:
            raise  # a programming error: its traceback
        # the error followed a computation that went out of range (NaN or inf propagated)
        return _fail(f"{NON_FINITE_ADVICE} ({numpy_warning}; then {type(err).__name__}: "
                     f"{str(err)[:120]})")


def exchange_non_finite():
    from ..core.formats.exchange import NonFiniteResult
    return NonFiniteResult


def blender_command(argv):
    """The callback for bpy.utils.register_cli_command("offset_inspector", blender_command)."""
    return main(argv, in_blender=True)
