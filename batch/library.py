"""diagnose / render of a library: many models (files, folders, globs) on a local pool of worker
processes, gathered into one report.json and one index.html (issue 19, its local part).

`python <repo> diagnose|render IN [IN ...] --out DIR [--workers N] ...`: every input is a model
file, a folder (every file in it whose suffix a reader takes: MODEL_SUFFIXES, not its
subfolders) or a glob (`*`, `?`, `[`; `**` reaches into subfolders); one input naming a file
is no library (batch/inspect.py's single-model run, its output unchanged). Each model is one
task: the single-model command itself (batch.cli.run_parsed, passed in as `runner`: the one
implementation) with its --out a temporary folder DIR/.partial-<folder>, renamed to
DIR/<folder> (the model's file name, inspect.safe_name / unique_names) once it succeeded, so
nothing half-written is ever in place. The tasks run on `--workers` processes (default the
machine's cores, 1 in Blender: its own Python has no bpy to spawn) of the 'spawn' start
method, each worker thread of this process owning a pool of one process: a worker process that
dies (killed, crashed) breaks only its own task, which is retried once in a fresh pool and then
listed as failed; --workers 1 runs the tasks one after the other in this process.

A model refused the way a single run is (exit 2, its one line) is listed as failed with that
line as its reason, and the rest completes. report.json: the command, its options, the
package version and one record per model (LIBRARY_RECORD_KEYS: its file, folder, content hash
of the file's bytes + the options + the package version, status ok / failed, reason,
attempts, when it was inspected, its seconds, its worst figures, its own report.json's content
as "report"); index.html: a table of the models sortable by any column (a few lines of inline
JavaScript), each linking to the model's own index.html (render) or report.json (diagnose).
Rerunning the same command skips each model whose content hash matches its record in the
existing report.json with status ok and whose folder is there (its record kept as it was,
inspected_at included) and redoes the rest. Exit status: 0 when every model is ok, 1 when one
or more failed (the rest written), 2 for bad input before any work (no model found, a bad
option, an output folder that cannot be made).
"""
import argparse
import concurrent.futures
import contextlib
import copy
import dataclasses
import datetime
import glob
import hashlib
import html
import io
import json
import multiprocessing
import os
import pathlib
import runpy
import shutil
import signal
import sys
import threading
import time
import tomllib
import traceback
from collections.abc import Callable
from concurrent.futures.process import BrokenProcessPool

from ..core.errors import InputError
from ..core.formats import cad
from .inputs import PROG, check_output_folder, new_output_folder, note, say

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = __name__.rsplit(".", 2)[0]  # the name the extension runs as (offset_inspector)
MODEL_SUFFIXES = (".json", ".bpt", ".blend", *cad.FORMATS)  # inputs.read_entities' readers
GLOB_CHARACTERS = "*?["
PARTIAL = ".partial-"  # a model's folder while it is written (renamed when done)
REPORT, INDEX = "report.json", "index.html"
ATTEMPTS = 2  # a task whose worker process died is retried once, in a fresh pool
# test-only: a task of the model of this file name kills its own worker process (SIGKILL);
# "NAME@1": on its first attempt only (never in the command's own process: --workers 1)
KILL_VARIABLE = "OFFSET_INSPECTOR_TEST_KILL_MODEL"
OPTION_NAMES = ("distance", "methods", "grid", "tolerance", "diagnostic", "engine", "views")
# the worst figures of a model in index.html: the largest over its objects (its report's)
WORST_KEYS = ("max_offset_error", "bound", "gap", "crease_deg", "max_cusp", "cusp_area")
LIBRARY_RECORD_KEYS = ("file", "folder", "content_hash", "options", "status", "reason",
                       "attempts", "inspected_at", "seconds", "worst", "notes", "report")

Runner = Callable[[argparse.Namespace], int]


def is_library(inputs: list[str]) -> bool:
    """Whether the inputs are a library: more than one, or a folder, or a glob that is not the
    name of a file."""
    if len(inputs) != 1:
        return True
    path = pathlib.Path(inputs[0])
    return path.is_dir() or (not path.exists() and any(c in inputs[0] for c in GLOB_CHARACTERS))


def model_files(inputs: list[str], out: str) -> list[pathlib.Path]:
    """The models of the inputs, each once, in order (a folder's and a glob's sorted), none
    inside the output folder; InputError for an input that names nothing or no model."""
    found, out_folder = {}, pathlib.Path(out).resolve()
    for text in inputs:
        path = pathlib.Path(text)
        if path.is_file():
            matched = [path]
        elif path.is_dir():
            matched = sorted(p for p in path.iterdir()
                             if p.is_file() and p.suffix.lower() in MODEL_SUFFIXES)
            if not matched:
                raise InputError(f"{text}: a folder with no model file in it (suffixes "
                                 f"{', '.join(MODEL_SUFFIXES)})")
        elif any(c in text for c in GLOB_CHARACTERS):
            matched = sorted(pathlib.Path(p) for p in glob.glob(text, recursive=True)
                             if pathlib.Path(p).is_file()
                             and pathlib.Path(p).suffix.lower() in MODEL_SUFFIXES)
            if not matched:
                raise InputError(f"{text}: the pattern matches no model file")
        else:
            raise InputError(f"{text}: no such file or folder")
        for model in matched:
            resolved = model.resolve()
            if out_folder not in resolved.parents:
                found.setdefault(resolved, model)
    if not found:
        raise InputError(f"every model given is inside the output folder {out}")
    return list(found.values())


def options_of(args: argparse.Namespace) -> dict:
    """The options a model's results depend on (its content hash holds them)."""
    return {"command": args.command, **{name: getattr(args, name, None)
                                        for name in OPTION_NAMES}}


def package_version() -> str:
    """The extension's version (blender_manifest.toml): a new version redoes every model."""
    with open(ROOT / "blender_manifest.toml", "rb") as handle:
        return str(tomllib.load(handle)["version"])


def content_hash(path: pathlib.Path, options: dict, version: str) -> str:
    """sha256 of the model file's bytes, the options (as JSON) and the package version."""
    digest = hashlib.sha256()
    try:
        digest.update(path.read_bytes())
    except OSError as err:
        raise InputError(f"{path}: cannot read: {err.strerror or err}") from None
    digest.update(json.dumps(options, sort_keys=True, default=str).encode())
    digest.update(version.encode())
    return digest.hexdigest()


@dataclasses.dataclass
class Task:
    """One model of the library: its file, output folder name, hash and the command line it
    runs with (args: the library's, input and out replaced)."""
    file: str
    folder: str
    content_hash: str
    out: str
    args: argparse.Namespace
    attempt: int = 1


def run_model(task: Task, runner: Runner) -> dict:
    """The single-model run of one task (in a worker process or in this one): runner(args)
    with --out DIR/.partial-<folder>, its stdout and stderr kept; {status, reason, notes,
    report, seconds}. The partial folder stays for the caller to rename (finish)."""
    kill, name = os.environ.get(KILL_VARIABLE, ""), pathlib.Path(task.file).name
    if kill in (name, f"{name}@{task.attempt}") and multiprocessing.parent_process():
        os.kill(os.getpid(), signal.SIGKILL)
    partial = pathlib.Path(task.out) / (PARTIAL + task.folder)
    shutil.rmtree(partial, ignore_errors=True)
    model_args = copy.copy(task.args)
    model_args.input, model_args.out = [task.file], str(partial)
    stdout, stderr = io.StringIO(), io.StringIO()
    started = time.perf_counter()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = runner(model_args)
    lines = [line.removeprefix(f"{PROG}: ") for line in stderr.getvalue().splitlines()
             if not line.startswith(f"{PROG}: progress: ")]
    result = {"seconds": time.perf_counter() - started, "notes": lines}
    if code != 0:
        return {**result, "status": "failed", "notes": lines[:-1],
                "reason": lines[-1] if lines else f"exit status {code}"}
    report = json.loads((partial / REPORT).read_text(encoding="utf-8"))
    return {**result, "status": "ok", "reason": None, "report": report}


def _programming_error(err: BaseException) -> dict:
    return {"status": "failed", "reason": f"internal error: {type(err).__name__}: {err}",
            "traceback": "".join(traceback.format_exception(err)), "notes": []}


def worker_sys_path() -> list[str]:
    """This process's sys.path for the worker processes, without the folders an imported bpy
    put on it (its scripts under Blender's resource folders: through them a worker's `import
    bpy` would find Blender's Python package bpy instead of the bpy module)."""
    bpy = sys.modules.get("bpy")
    if bpy is None or not hasattr(bpy, "utils"):
        return list(sys.path)
    roots = [pathlib.Path(bpy.utils.resource_path(kind)).resolve()
             for kind in ("LOCAL", "USER", "SYSTEM") if bpy.utils.resource_path(kind)]
    return [p for p in sys.path if not p or not any(
        pathlib.Path(p).resolve().is_relative_to(root) for root in roots)]


class _WorkerPools:
    """Each thread's pool of one worker process (spawn), made when first needed and again
    after its process died; shutdown() ends them all."""

    def __init__(self) -> None:
        self.local, self.lock, self.pools = threading.local(), threading.Lock(), []

    def run(self, task: Task, runner: Runner) -> dict | None:
        """The task's result in this thread's pool; None when its worker process died."""
        pool = getattr(self.local, "pool", None)
        if pool is None:
            main = str(ROOT / "__main__.py")  # loads the package in the worker: __main__.py
            pool = concurrent.futures.ProcessPoolExecutor(
                1, mp_context=multiprocessing.get_context("spawn"), initializer=runpy.run_path,
                initargs=(main, {"WORKER_PACKAGE": PACKAGE, "WORKER_SYS_PATH": worker_sys_path()},
                          "__offset_inspector_worker__"))
            self.local.pool = pool
            with self.lock:
                self.pools.append(pool)
        try:
            return pool.submit(run_model, task, runner).result()
        except BrokenProcessPool:
            self.local.pool = None
            pool.shutdown(wait=True)
            return None
        except Exception as err:  # noqa: BLE001 (a programming error: its traceback kept)
            return _programming_error(err)

    def shutdown(self) -> None:
        for pool in self.pools:
            pool.shutdown(wait=True)


def run_tasks(tasks: list[Task], workers: int, runner: Runner,
              done: Callable[[Task, dict], None]) -> None:
    """Every task's result passed to done(task, result) as it comes: one after the other in
    this process (workers 1), else on `workers` worker processes, a task whose process died
    retried once in a fresh pool and then failed."""
    if workers == 1:
        for task in tasks:
            try:
                result = run_model(task, runner)
            except Exception as err:  # noqa: BLE001 (a programming error: listed, not fatal)
                result = _programming_error(err)
            done(task, {**result, "attempts": 1})
        return
    pending = tasks
    for attempt in range(1, ATTEMPTS + 1):
        pools, died = _WorkerPools(), []
        for task in pending:
            task.attempt = attempt

        def one(task: Task) -> None:
            result = pools.run(task, runner)
            if result is None:
                shutil.rmtree(pathlib.Path(task.out) / (PARTIAL + task.folder),
                              ignore_errors=True)  # what the dead process half-wrote
                died.append(task)
            else:
                done(task, {**result, "attempts": attempt})
        try:
            with concurrent.futures.ThreadPoolExecutor(min(workers, len(pending))) as threads:
                list(threads.map(one, pending))
        finally:
            pools.shutdown()
        pending = died
        if not pending:
            return
    for task in pending:
        done(task, {"status": "failed", "attempts": ATTEMPTS, "notes": [],
                    "reason": f"its worker process ended abruptly (killed or crashed) on each "
                              f"of its {ATTEMPTS} attempts"})


def worst_figures(report: dict) -> dict:
    """{key: the largest value over the model's objects} of WORST_KEYS (None: none has one)."""
    out = {}
    for key in WORST_KEYS:
        values = [o[key] for o in report.get("objects", ()) if o.get(key) is not None]
        out[key] = max(values) if values else None
    return out


def finish(task: Task, result: dict) -> dict:
    """The model's library record; an ok model's partial folder renamed into place (replacing
    the folder of an earlier run), a failed one's removed."""
    out = pathlib.Path(task.out)
    partial, final = out / (PARTIAL + task.folder), out / task.folder
    if result["status"] == "ok":
        if final.exists():
            old = out / (PARTIAL + "old-" + task.folder)
            final.rename(old)
            shutil.rmtree(old)
        partial.rename(final)
    else:
        shutil.rmtree(partial, ignore_errors=True)
    report = result.get("report")
    record = {"file": task.file, "folder": task.folder, "content_hash": task.content_hash,
              "options": options_of(task.args), "status": result["status"],
              "reason": result.get("reason"), "attempts": result["attempts"],
              "inspected_at": datetime.datetime.now(datetime.timezone.utc).isoformat(),
              "seconds": result.get("seconds"),
              "worst": worst_figures(report) if report else None,
              "notes": result.get("notes", []), "report": report}
    if "traceback" in result:
        record["traceback"] = result["traceback"]
    return record


def previous_records(out: pathlib.Path, command: str) -> dict:
    """{file: record} of the library report.json already in the output folder (the same
    command's), else {}."""
    try:
        earlier = json.loads((out / REPORT).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(earlier, dict) or earlier.get("command") != command:
        return {}
    return {r.get("file"): r for r in earlier.get("models", ()) if isinstance(r, dict)}


def check_options(args: argparse.Namespace) -> None:
    """The single-model run's refusals that do not depend on the model, before any work."""
    from . import inspect
    from .inputs import import_bpy
    inspect.check_distance(args.distance)
    if args.command == "render":
        inspect.diagnostics_of(args)
        import_bpy()
    else:
        inspect.import_trimesh()
    check_output_folder(args.out)


def worker_count(args: argparse.Namespace) -> int:
    """--workers, else the machine's cores (1 in Blender). More than 1: worker processes (a
    pool of at most one per task), however few the tasks; 1: in this process."""
    return args.workers or (1 if getattr(args, "in_blender", False) else os.cpu_count() or 1)


def run(args: argparse.Namespace, runner: Runner) -> int:
    """diagnose / render of the library args.input (the module's docstring); the exit
    status."""
    from . import inspect
    from .progress import Progress
    check_options(args)
    files = model_files(args.input, args.out)
    options, version = options_of(args), package_version()
    # (the library's own files' names taken first: a model called report.json gets another)
    folders = inspect.unique_names([REPORT, INDEX, *(inspect.safe_name(f.name) for f in files)])[2:]
    out = pathlib.Path(args.out)
    earlier = previous_records(out, args.command)
    records, tasks = {}, []
    for file, folder in zip(files, folders):
        digest = content_hash(file, options, version)
        kept = earlier.get(str(file))
        if (kept and kept.get("content_hash") == digest and kept.get("status") == "ok"
                and kept.get("folder") == folder and (out / folder).is_dir()):
            records[str(file)] = kept
        else:
            tasks.append(Task(str(file), folder, digest, str(out), args))
    started = time.perf_counter()
    workers = worker_count(args)
    step, lock = Progress().stage("models", len(tasks)), threading.Lock()

    def done(task: Task, result: dict) -> None:
        with lock:
            records[task.file] = finish(task, result)
            finished = sum(1 for t in tasks if t.file in records)
            step(finished / len(tasks), f"{task.file}: {result['status']}")
    with new_output_folder(out):
        for stale in out.glob(PARTIAL + "*"):  # left by a run that was itself killed
            shutil.rmtree(stale, ignore_errors=True)
        if tasks:
            run_tasks(tasks, workers, runner, done)
        models = [records[str(f)] for f in files]
        failed = [r for r in models if r["status"] != "ok"]
        library = {"command": args.command, "options": options, "version": version,
                   "workers": workers, "models": models,
                   "counts": {"models": len(models), "ok": len(models) - len(failed),
                              "failed": len(failed), "inspected": len(tasks),
                              "unchanged": len(models) - len(tasks)},
                   "seconds": time.perf_counter() - started}
        inspect.write_file(out / REPORT, inspect.report_text(library))
        inspect.write_file(out / INDEX, index_page(library))
    say(f"{len(models)} models ({len(tasks)} inspected, {len(models) - len(tasks)} unchanged, "
        f"{len(failed)} failed): {REPORT} and {INDEX} written to {out}")
    for record in failed:
        note(f"{record['file']}: failed: {record['reason']}")
    return 1 if failed else 0


def _cell(value: object) -> str:
    shown = f"{value:.4g}" if isinstance(value, float) else "" if value is None else str(value)
    return f'<td data-value="{html.escape(shown)}">{html.escape(shown)}</td>'


def index_page(library: dict) -> str:
    """index.html of the library: one row per model, its worst figures, sortable by a click on
    a column's head, the model's name linking to its own page (render) or report (diagnose)."""
    own = INDEX if library["command"] == "render" else REPORT
    heads = ("model", "status", "objects", *WORST_KEYS, "seconds", "reason")
    rows = []
    for record in library["models"]:
        worst = record.get("worst") or {}
        link = (f'<a href="{html.escape(record["folder"])}/{own}">'
                f'{html.escape(record["file"])}</a>' if record["status"] == "ok"
                else html.escape(record["file"]))
        objects = len((record.get("report") or {}).get("objects", ()))
        rows.append(f'<tr><td data-value="{html.escape(record["file"])}">{link}</td>'
                    + _cell(record["status"]) + _cell(objects)
                    + "".join(_cell(worst.get(k)) for k in WORST_KEYS)
                    + _cell(record.get("seconds")) + _cell(record.get("reason")) + "</tr>")
    head = "".join(f"<th>{h}</th>" for h in heads)
    counts = library["counts"]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Offset Inspector: {library["command"]} of {counts["models"]} models</title>
<style>body{{font-family:sans-serif;margin:2em}} table{{border-collapse:collapse}}
td,th{{border:1px solid #bbb;padding:2px 6px}} th{{cursor:pointer;background:#eee}}</style>
</head><body>
<h1>{library["command"]} of {counts["models"]} models at distance \
{library["options"]["distance"]:g}: {counts["ok"]} ok, {counts["failed"]} failed</h1>
<table id="models"><thead><tr>{head}</tr></thead><tbody>
{chr(10).join(rows)}
</tbody></table>
<script>
document.querySelectorAll("#models th").forEach(function (th, column) {{
  th.addEventListener("click", function () {{
    var body = document.querySelector("#models tbody"), rows = Array.from(body.rows);
    var down = th.getAttribute("data-order") !== "down";
    th.setAttribute("data-order", down ? "down" : "up");
    rows.sort(function (a, b) {{
      var x = a.cells[column].dataset.value, y = b.cells[column].dataset.value;
      var order = (x === "" || y === "" || isNaN(x) || isNaN(y)) ? x.localeCompare(y) : x - y;
      return down ? -order : order;
    }});
    rows.forEach(function (row) {{ body.appendChild(row); }});
  }});
}});
</script>
</body></html>
"""
