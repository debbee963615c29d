"""Reading the batch command's inputs and making its outputs, shared by its subcommands (cli,
inspect, demo import this; it imports none of them).

read_entities (an exchange JSON file, a .bpt file of Bezier patches (core.formats.bpt), a CAD
file read by the engine's readers - IGES .igs / .iges, STEP .stp / .step, Rhino .3dm:
cad_entities, no bpy - or a .blend whose NURBS objects are converted: bpy is imported then,
through import_bpy, which says in one InputError how to get it; the suffix decides,
case-insensitive),
check_distance_scale (core.offset's one rule, the operators' too: an offset distance absurd
for the model, or lengths out of the range double precision computes with),
new_output_folder (the output folder, removed again when the command fails after making it)
and say (one line "offset_inspector: ..." on stdout). Every
failure here is an InputError whose message is the one line the command prints.
"""
import contextlib
import math
import os
import pathlib
import shutil
import sys

from ..core.offset import check_distance_scale  # noqa: F401 (the batch's name for the one rule)
from ..core.errors import InputError

PROG = "offset_inspector"
BLEND_MAGIC = (b"BLENDER", b"\x1f\x8b", b"\x28\xb5\x2f\xfd")  # plain, gzip, zstd .blend files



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


def check_output_folder(path):
    """InputError, before any work, when the output folder cannot be made or written: the path
    is a file, or the nearest folder that exists above it is not a folder or not writable
    (new_output_folder makes it once the work is done; a fault after this check, a full disk
    say, is still refused then)."""
    path = pathlib.Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{path}: cannot create the output folder: it is a file, not a folder"
                         " (give a folder path)")
    existing = next((p for p in (path, *path.parents) if p.exists()), pathlib.Path("."))
    if not existing.is_dir():
        raise InputError(f"{path}: cannot create the output folder: {existing} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"{path}: cannot create the output folder: {existing} is not writable"
                         " (give a folder you can write to)")
    return path


@contextlib.contextmanager
def new_output_folder(path):
    """The output folder (created when missing) for the body of a with statement; when the body
    fails, what the command added is removed: the folders it created (the first missing one of
    `path` and its parents, with everything inside), or in a folder that was already there the
    entries that were not. Entries that were there before are never removed."""
    path = pathlib.Path(path)
    missing = [p for p in (path, *path.parents) if not p.exists() and not p.is_symlink()]
    before = None if missing else set(_entries(path))
    try:
        yield _output_folder(path)
    except BaseException:
        if missing:
            shutil.rmtree(missing[-1], ignore_errors=True)
        else:
            for entry in set(_entries(path)) - before:
                target = path / entry
                if target.is_dir() and not target.is_symlink():
                    shutil.rmtree(target, ignore_errors=True)
                else:
                    target.unlink(missing_ok=True)
        raise


def _entries(folder):
    try:
        return [p.name for p in folder.iterdir()]
    except OSError:
        return []


def say(line):
    """One line "offset_inspector: <line>" on stdout; a stdout that cannot be written (a full
    device, a closed pipe) is an InputError saying so."""
    try:
        print(f"{PROG}: {line}", flush=True)
    except (OSError, ValueError) as err:
        release_stdout()
        raise InputError("cannot write to standard output: "
                         f"{getattr(err, 'strerror', None) or err}") from None


def import_bpy():
    try:
        import bpy
    except ImportError:
        raise InputError("this subcommand needs Blender's bpy module (run it with a Python that"
                         " has bpy, or as `blender --command offset_inspector ...`)") from None
    return bpy


def blend_entities(path):
    """Every NURBS spline of the surface / curve objects of a .blend, as engine entities."""
    blend = _require_blend(path)
    bpy = import_bpy()
    from ..bridge import nurbs_read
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


PROGRESS_STEPS = 10  # a long read or write prints a progress line per 10 % (batch/progress.py)


def file_progress(path, doing="reading"):
    """The callable(fraction) a CAD reader or writer takes: a progress line per
    PROGRESS_STEPS-th of the reading (or writing) once the run is long (batch/progress.py:
    quiet for its first seconds)."""
    from .progress import Progress
    stage = Progress(every=0.0).stage(f"{doing} {pathlib.Path(path).name}")
    reached = [-1]

    def report(fraction, message=""):
        step = math.floor(min(max(float(fraction), 0.0), 1.0) * PROGRESS_STEPS)
        if step > reached[0]:
            reached[0] = step
            stage(step / PROGRESS_STEPS, message)
    return report


def cad_entities(path, notes=True):
    """(entities, report) of a CAD file through its engine reader (core.formats.iges / step /
    rhino: pure Python and the bundled wheels, no bpy). Each report line (an entity kind
    skipped, its count and why) is printed on stderr as "offset_inspector: <path>: <line>"
    unless notes=False. InputError naming the file for one that is missing, not of its format,
    truncated or corrupted, or holds nothing the engine reads."""
    from ..core.formats import cad
    progress = file_progress(path)
    entities, report = cad.read(path, progress=progress)
    progress(1.0)
    if notes:
        for line in report:
            note(f"{path}: {line}")
    return entities, report


BPT_SUFFIX = ".bpt"  # Newell's Bezier patch text (the tea set's own format: core.formats.bpt)


def is_bpt(path):
    return pathlib.Path(path).suffix.lower() == BPT_SUFFIX


def read_entities(path):
    """Entities of an exchange JSON file, of a .bpt file (its Bezier patches), of a CAD file
    (cad_entities: its report lines are printed on stderr) or of a .blend (converted); the
    suffix decides, case-insensitive."""
    from ..core.formats import bpt, cad, exchange
    suffix = pathlib.Path(path).suffix.lower()
    if suffix == ".blend":
        return blend_entities(path)
    if suffix in cad.FORMATS:
        return cad_entities(path)[0]
    if not pathlib.Path(path).is_file():
        problem = "not a file" if pathlib.Path(path).exists() else "no such file"
        raise InputError(f"{path}: {problem}")
    return bpt.read(path) if is_bpt(path) else exchange.read(path)


def write_entities(path, entities, units_from=None):
    """Write the entities to `path`: a CAD file by its suffix (core.formats.cad.write: .3dm,
    .igs / .iges, .stp / .step; in the unit of the entities `units_from` when given - an
    offset's input: its results carry no units - else the entities' own; what the
    format cannot hold is printed on stderr as "offset_inspector: <path>: skipped N x KIND:
    <reason>", with the writer's notes), else the exchange JSON. Returns the count written."""
    from ..core.formats import cad, exchange
    if cad.format_of(path) is None:
        exchange.write(path, entities)
        return len(entities)
    units = cad.units_of(units_from) if units_from is not None else None
    progress = file_progress(path, "writing")
    count, report = cad.write(path, entities, units, progress)
    progress(1.0)
    for line in report:
        note(f"{path}: {line}")
    return count


def note(line):
    """One line "offset_inspector: <line>" on stderr (a note: what an input skipped); a stderr
    that cannot be written is ignored (a note is no result)."""
    try:
        print(f"{PROG}: {line}", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def release_stdout():
    """After a failed write to stdout: point its descriptor at /dev/null, so that the
    interpreter's own flush at exit prints no second message."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)
