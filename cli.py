"""The batch command of DESIGN.md, one parser for `python <repo> SUB ...` and
`blender --command offset_inspector SUB ...`.

Subcommands: convert (a .blend's NURBS objects to the JSON exchange format), demo (the embedded
default model), and offset / diagnose / render (not available yet). `main(argv)` returns the exit
code: 0 on success, 2 on bad input with one line "offset_inspector: <reason>" on stderr.
bpy is imported only inside the subcommands that need it, so this module imports without it.
"""
import argparse
import importlib
import json
import math
import pathlib
import sys

from .core.errors import InputError

PROG = "offset_inspector"
EXIT_OK, EXIT_BAD_INPUT = 0, 2
BLEND_MAGIC = (b"BLENDER", b"\x1f\x8b", b"\x28\xb5\x2f\xfd")  # plain, gzip, zstd .blend files


class UsageError(Exception):
    """A bad command line, raised instead of argparse's usage print and exit."""


class _Parser(argparse.ArgumentParser):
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


def build_parser():
    parser = _Parser(prog=PROG, allow_abbrev=False,
                     description="Offset Inspector batch command (DESIGN.md, 'Batch command').")
    subs = parser.add_subparsers(dest="command", required=True, metavar="SUBCOMMAND")

    convert = subs.add_parser("convert", help="NURBS objects of a .blend to an exchange JSON file")
    convert.add_argument("input", metavar="IN.blend")
    convert.add_argument("-o", "--output", required=True, metavar="OUT.json")

    offset = subs.add_parser("offset", help="offset every entity of a file")
    offset.add_argument("input", metavar="IN.json|IN.blend")
    offset.add_argument("--method", required=True,
                        choices=("elber", "pair", "exact", "farouki", "hoschek", "independent"))
    offset.add_argument("--distance", required=True, type=finite_float, metavar="D")
    offset.add_argument("--tolerance", type=positive_float, metavar="T")
    offset.add_argument("--distance-field", metavar="FILE",
                        help="variable distance: a JSON file holding one bspline_scalar entity")
    offset.add_argument("--fit", choices=("polygon", "interpolate"),
                        help="elber: how the approximation is made (default: fewer points)")
    offset.add_argument("--no-trim", action="store_true", help="elber: keep the curve loops")
    offset.add_argument("--angle-tolerance", type=positive_float, metavar="DEG",
                        help="pair: angle tolerance in degrees")
    offset.add_argument("--grid", type=grid_size, metavar="MxN",
                        help="exact: the spline grid of the quadratic approximation")
    offset.add_argument("-o", "--output", required=True, metavar="OUT.json")

    diagnose = subs.add_parser("diagnose", help="meshes with oi_* attributes and report.json")
    diagnose.add_argument("input", metavar="IN")
    diagnose.add_argument("--distance", required=True, type=finite_float, metavar="D")
    diagnose.add_argument("--out", required=True, metavar="DIR")

    render = subs.add_parser("render", help="render a diagnostic to PNG")
    render.add_argument("input", metavar="IN")
    render.add_argument("--distance", required=True, type=finite_float, metavar="D")
    render.add_argument("--diagnostic", required=True, metavar="NAME")
    render.add_argument("--out", required=True, metavar="DIR")
    render.add_argument("--engine", choices=("workbench", "cycles"), default="workbench")
    render.add_argument("--views", action="store_true", help="render from four directions")

    demo = subs.add_parser("demo", help="the embedded default: a G1 bottle and a torus")
    demo.add_argument("--out", required=True, metavar="DIR")
    return parser


def _require_blend(path):
    path = pathlib.Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if not path.is_file():
        raise InputError(f"{path}: not a file")
    try:
        with open(path, "rb") as handle:
            head = handle.read(7)
    except OSError as err:
        raise InputError(f"{path}: cannot read: {err.strerror or err}") from None
    if not head.startswith(BLEND_MAGIC):
        raise InputError(f"{path}: not a .blend file")
    return path


def _output_folder(path):
    path = pathlib.Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        reason = err.strerror or err
        raise InputError(f"{path}: cannot create the output folder: {reason}") from None
    return path


def _import_bpy():
    try:
        import bpy
    except ImportError:
        raise InputError("this subcommand needs Blender's bpy module (run it with a Python that"
                         " has bpy, or as `blender --command offset_inspector ...`)") from None
    return bpy


def blend_entities(path):
    """Every NURBS spline of the surface / curve objects of a .blend, as engine entities."""
    blend = _require_blend(path)
    bpy = _import_bpy()
    from .bridge import nurbs_read
    try:
        bpy.ops.wm.open_mainfile(filepath=str(blend.resolve()), load_ui=False)
    except RuntimeError as err:
        reason = str(err).strip().removeprefix("Error: ")
        raise InputError(f"{blend}: Blender cannot open it: {reason}") from None
    entities = []
    for obj in sorted(bpy.data.objects, key=lambda o: o.name):
        if obj.type in nurbs_read.CONVERTIBLE_TYPES and len(obj.data.splines):
            entities.extend(nurbs_read.entities_from_object(obj))
    if not entities:
        raise InputError(f"{blend}: holds no NURBS surface or curve object")
    return entities


def read_entities(path):
    """Entities of an exchange JSON file or of a .blend (converted)."""
    from .core import exchange
    if str(path).lower().endswith(".blend"):
        return blend_entities(path)
    if not pathlib.Path(path).is_file():
        raise InputError(f"{path}: no such file")
    return exchange.read(path)


def run_convert(args):
    from .core import exchange
    entities = blend_entities(args.input)
    exchange.write(args.output, entities)
    print(f"{PROG}: wrote {len(entities)} entities to {args.output}")
    return EXIT_OK


def run_offset(args):
    from .core import exchange, offset
    entities = read_entities(args.input)
    field = None
    if args.distance_field:
        fields = [e for e in read_entities(args.distance_field) if e.kind == "bspline_scalar"]
        if len(fields) != 1:
            raise InputError(f"{args.distance_field}: must hold exactly one bspline_scalar entity")
        field = fields[0]
    results = offset.offset(entities, args.method, args.distance, args.tolerance,
                            fit=args.fit, trim=False if args.no_trim else None,
                            distance_field=field, angle_tolerance=args.angle_tolerance,
                            grid=args.grid)
    exchange.write(args.output, results)
    print(f"{PROG}: wrote {len(results)} entities to {args.output}")
    for line in offset.summary_lines(results):
        print(f"{PROG}: {line}")
    return EXIT_OK


def run_demo(args):
    out = _output_folder(args.out)
    from . import demo
    summary = demo.run(out)
    print(f"{PROG}: demo written to {out}: {json.dumps(summary, default=str)}")
    return EXIT_OK


def not_available(args):
    raise InputError(f"{args.command}: not available yet")


def run_inspection(args):
    """diagnose / render: inspect_batch.py (the inspection issue) does the work."""
    try:
        inspect_batch = importlib.import_module(".inspect_batch", __package__)
    except ModuleNotFoundError as err:
        if err.name and err.name.endswith("inspect_batch"):
            return not_available(args)
        raise
    return getattr(inspect_batch, args.command)(args)


COMMANDS = {"convert": run_convert, "demo": run_demo,
            "offset": run_offset, "diagnose": run_inspection, "render": run_inspection}


def _fail(reason):
    print(f"{PROG}: {' '.join(str(reason).split())}", file=sys.stderr)  # one line, always
    return EXIT_BAD_INPUT


def main(argv=None):
    """Run one subcommand; return the exit code (0 ok, 2 bad input with a one-line reason)."""
    try:
        args = build_parser().parse_args(sys.argv[1:] if argv is None else list(argv))
    except UsageError as err:
        return _fail(f"{err} (see --help)")
    except SystemExit as exit_:  # --help / -h printed the help
        return exit_.code if isinstance(exit_.code, int) else EXIT_OK
    try:
        return COMMANDS[args.command](args)
    except InputError as err:
        return _fail(err)


def blender_command(argv):
    """The callback for bpy.utils.register_cli_command("offset_inspector", blender_command)."""
    return main(argv)
