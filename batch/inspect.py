"""The batch inspection behind `diagnose` and `render` (cli calls diagnose(args) / render(args)).

diagnose IN --distance D --out DIR [--tolerance T]: the surfaces of IN (any input of
inputs.read_entities) are offset by D, each method with one tolerance (Settings: T, else 1e-3 of
the file's diagonal), with every batch method that accepts them (--methods, default METHODS;
pair on every two surfaces that join G1: pair_runs; exact also works, its
offsets are Bastl et al.'s of the quadratic spline, on the --grid given or its default; a
method refusing the input is listed in the report with its reason), and every object, base or
offset, gets an inspection mesh with its diagnostics (core.diagnostics) written as a binary PLY
with the oi_* vertex attributes, oi_patch per face and the vertex colours of its headline
diagnostic. An offset object is one result entity, except for the exact method: its pieces of
one surface are ONE object "<surface>.offset" (bridge.result_groups; oi_patch tells the pieces
apart), the triangles of the quadratic spline they are exact offsets of are counted with it
(approximation_triangles), not shown as offsets. report.json holds "settings" and "defaults"
(every setting of the run, and how those not given were chosen), "counts" ({method: offsets
(objects), offset_pieces (their entities), approximation_triangles}) and the figures per object
("objects", one record per base and per method's offset object), each measured on that
object's own inspection mesh:
- name, role ("base" | "offset"), method, source (an offset's base: the list of its names,
  null for a base), bound (the method's certified bound of the distance from S + d N; where
  part of the result is only sampled, bound_measure "certified + sampled" and bound the larger
  of the two), mesh (the PLY), vertices, counted_vertices (those inside the trims: the maxima
  below are taken over them, and are null when there are none, e.g. a patch whose trim holds
  none of its mesh's vertices; areas are 0 then), degenerate_points;
- the exact method's objects: offset_pieces, approximation_triangles, grid (of the spline);
  method_figures the largest over its pieces (flags one per kind, with how many pieces carry
  it);
- gap, crease_deg: the largest gap and crease angle (degrees) along common boundaries;
- surface_area: the area of the object's mesh;
- cusp_area: the part of that area where the offset at distance D folds, i.e. where
  oi_cusp = d * kappa of the base >= 1 (a base: at its own points; an offset: at the base
  points it was made from, those its offset error is measured against), each triangle
  weighted by the fraction of its corners that fold; max_cusp: the largest oi_cusp;
- offsets only: tolerance (the one the method was given or took), max_offset_error (the
  largest oi_offset_error of the record's own mesh: the
  distance from the exact S + d N sampled at its vertices inside the trims, from the result to
  the offset, core.diagnostics.offset_error), method_figures (the method's own figures:
  max_gap, max_crease_deg; max_error, the distance from the exact offset sampled both ways on
  a dense grid with nearest-point refinement, the larger of max_error_to_offset and
  max_error_from_offset, with error_measure saying how it was taken, "sampled" or "exact";
  the exact method's spline_distance, its quadratic spline's distance from the surface;
  elber's certified_radial_bound (the paper's radial measure) and, where some spans have no
  certificate, sampled_spans and sampled_bound (the distance sampled there: not certified);
  and flags);
- offsets only: loops {count, area, measure}: where the offset is not the true offset, its
  vertices closer than |d| - tolerance (the run's) to the base, every surface of the file
  (core.inspection.loops: area as measure says, count the connected loops; oi_loop in the PLY);
  for a file with trimmed surfaces {not_looked_for: why} (loops.not_looked_for);
- timings: diagnostics, joins (and offset) in seconds.

render IN --distance D --diagnostic NAME[,NAME] --out DIR [--engine workbench|cycles] [--views]:
the same inspection (once, whatever the diagnostics), then for each diagnostic one picture per
object group showing it (the bases for
curvature, cusp, zebra, draft, gap and crease; each method's offsets for offset error, gap and
crease), with the colour legend drawn into the picture (bridge.legend; every picture on one
colour scale, core.inspection.scales), from one view
or, with --views, from four (objects with no face are left out of the pictures, a group with
none gets no picture); index.html shows every picture with its figures. Zebra pictures are
drawn on meshes fine enough for their vertex colours (diagnostics.zebra_mesh) and, in Cycles,
per pixel (bridge.zebra_shader). Zebra stripes
are the reflections, as the front view sees them, of light lines along ZEBRA_AXIS: in the picture
plane, 60 degrees from its vertical, so that they cross the ring-shaped joins of upright
shapes (the bottle, the teapot) obliquely and kink visibly at a G1 join (see ZEBRA_AXIS).

File names are made from the object names (safe_name: non-ASCII letters as their ASCII base
letter, anything else unsafe as "_"), distinct in every output (unique_names: a numeric suffix
".2", ".3" where two names give the same file name, ignoring case); report.json keeps the
original name. Every file is written whole or not at all (core.exchange.atomic_path: a
temporary file in the folder renamed into place), report.json with null for a figure that is not
a finite number (JSON has no NaN or Infinity).

Bad input (a missing or corrupt file, no NURBS surface in it, distance 0 or absurd for the model,
an unknown diagnostic, no offset to show, trimesh missing for diagnose, bpy missing for render)
raises InputError before the output folder is made: batch.cli prints one line and exits 2. A
failure once the folder is made removes what the command added (inputs.new_output_folder).
"""
import contextlib
import dataclasses
import html
import json
import math
import os
import re
import sys
import time
import unicodedata

import numpy as np

from ..bridge import result_groups
from ..core import methods, offset
from ..core.formats import exchange
from ..core.inspection import diagnostics, loops, scales
from ..core.methods.satoh.pair import DEFAULT_ANGLE_DEG
from ..core.splines.bspline import DEFAULT_RELATIVE_TOLERANCE, default_tolerance
from ..core.errors import InputError
from .inputs import check_distance_scale, import_bpy, new_output_folder, read_entities, say

# Offset methods the batch runs by default (--methods chooses; core.methods marks them: exact is
# left out, 80 s for a torus through Bastl's quadratic spline)
METHODS = methods.BATCH_DEFAULT


def methods_of(args):
    """The methods a command runs: its --methods, else METHODS."""
    return getattr(args, "methods", None) or METHODS


def grid_of(args):
    """The exact method's spline grid a command gives (--grid), else None (its default)."""
    return getattr(args, "grid", None)


@dataclasses.dataclass
class Settings:
    """What one diagnose / render run offsets with: the given options, None where the default
    is used (`used` and `defaults` say what the default came to and how)."""
    methods: tuple = METHODS
    tolerance: float = None  # --tolerance
    grid: tuple = None       # --grid (exact)
    given_methods: bool = False
    engine: str = None       # render: --engine (None: diagnose, or the default)
    views: bool = None       # render: --views (None: diagnose)

    @classmethod
    def of(cls, args):
        return cls(methods_of(args), getattr(args, "tolerance", None), grid_of(args),
                   getattr(args, "methods", None) is not None, getattr(args, "engine", None),
                   getattr(args, "views", None))

    def tolerance_for(self, surfaces):
        """The one tolerance every method of the run is given: --tolerance, else 1e-3 of the
        bounding-box diagonal of all the file's surfaces (the exact method's grid is the one it
        asks for)."""
        if self.tolerance is not None:
            return self.tolerance
        return default_tolerance(*surfaces)

    def used(self, surfaces):
        """The report's "settings": every setting of the run, given or defaulted."""
        out = {"methods": list(self.methods), "tolerance": self.tolerance_for(surfaces)}
        if "exact" in self.methods:
            out["grid"] = "x".join(map(str, self.grid)) if self.grid else None
        if "pair" in self.methods:
            out["angle_tolerance_deg"] = DEFAULT_ANGLE_DEG
        if self.views is not None:  # render
            out["engine"] = self.engine or DEFAULT_ENGINE
            out["views"] = list(VIEWS if self.views else ("front",))
        return out

    def defaults(self):
        """The report's "defaults": {setting: how its default was chosen} of those not given."""
        out = {}
        if not self.given_methods:
            out["methods"] = "the batch's default methods (core.methods batch_default)"
        if self.tolerance is None:
            out["tolerance"] = (f"{DEFAULT_RELATIVE_TOLERANCE:g} of the bounding-box diagonal"
                                " of the file's surfaces")
        if "exact" in self.methods and self.grid is None:
            out["grid"] = ("exact: the grid the tolerance asks for per surface (each "
                           "object's grid)")
        if "pair" in self.methods:
            out["angle_tolerance_deg"] = "the pair method's (Satoh et al.'s) 1 degree"
        if self.views is not None and self.engine is None:
            out["engine"] = DEFAULT_ENGINE
        if self.views is False:
            out["views"] = "the front view only (--views: four)"
        return out
BASE_DIAGNOSTICS = ("CURVATURE", "CUSP", "ZEBRA", "DRAFT")
JOIN_DIAGNOSTIC = "GAP"             # writes oi_gap and oi_crease_deg
HEADLINE = {"base": "oi_cusp", "offset": "oi_offset_error"}  # the PLY vertex colours
VIEWS = {"front": (0.55, -1.0, 0.42), "back": (-0.55, 1.0, 0.42), "top": (0.05, -0.3, 1.0),
         "below": (0.35, -0.7, -0.6)}
RESOLUTION = (960, 540)
DEFAULT_ENGINE = "workbench"  # render without --engine
RESOLUTION_PER_SPAN = 16  # mesh samples per knot span (fewer on big surfaces: VERTEX_BUDGET)
ZEBRA_VIEW = tuple(-c for c in VIEWS["front"])  # zebra stripes as the front view sees them
# The zebra stripes: light lines in the front view's picture plane, inclined
# diagnostics.ZEBRA_TILT_DEG from its vertical (why: the comment at diagnostics.ZEBRA_TILT_DEG)
ZEBRA_AXIS = diagnostics.picture_plane_direction(ZEBRA_VIEW)


# ---------------------------------------------------------------- inspection of a file

def read_surfaces(path):
    """The surfaces of an exchange JSON file or a .blend (InputError when there are none)."""
    surfaces = diagnostics.surfaces_of(read_entities(path))
    if not surfaces:
        raise InputError(f"{path}: holds no NURBS surface")
    return surfaces


def check_distance(distance, surfaces=()):
    """The distance as a float; InputError for 0, NaN / inf, or a length absurd for the
    surfaces (inputs.check_distance_scale: beyond 1e6 bounding-box diagonals)."""
    if not np.isfinite(distance) or distance == 0:
        raise InputError(f"distance must be a non-zero finite length, got {distance!r}")
    return check_distance_scale(surfaces, distance)


@dataclasses.dataclass
class MethodRuns:
    """What run_methods made: results {method: [results of one run]} (one run per method; the
    pair method one per G1 pair, each inspected on its own), refused {method: reason},
    skipped {method: reason} (pair with no G1 pair in the file), pairs (the pair method's runs:
    [{"surfaces": [a, b], "status": "ran" | "refused: ..."}])."""
    results: dict = dataclasses.field(default_factory=dict)
    refused: dict = dataclasses.field(default_factory=dict)
    skipped: dict = dataclasses.field(default_factory=dict)
    pairs: list = dataclasses.field(default_factory=list)


def run_methods(surfaces, distance, settings=None, progress=None):
    """MethodRuns of the methods of the Settings on the surfaces (each with its tolerance, the
    exact method with its grid; pair on every two surfaces that join G1: pair_runs; progress:
    a batch.progress.Progress, or None)."""
    settings = settings or Settings()
    runs = MethodRuns()
    tolerance = settings.tolerance_for(surfaces)
    for method in settings.methods:
        stage = None if progress is None else progress.stage(f"offset {method}")
        if method == "pair":
            pair_runs(surfaces, distance, tolerance, runs, stage)
            continue
        try:
            runs.results[method] = [offset.offset(
                surfaces, method, distance, tolerance,
                grid=settings.grid if method == "exact" else None, progress=stage)]
        except InputError as err:
            runs.refused[method] = str(err)
    return runs


def pair_runs(surfaces, distance, tolerance, runs, progress=None):
    """The pair method (Satoh et al.: two G1-joined surfaces) on every two B-spline surfaces of
    the file that join G1 (core.geometry.boundary.g1_joins, at the method's angle tolerance),
    into runs: one result list per pair, a pair the method refuses (a cusp at this distance,
    edges parameterised apart) in runs.pairs with its reason. No G1 pair: the method is
    skipped (say_skipped: one line on stderr once the command succeeded). Unless the file is
    just that pair, the results are named "<surface>.offset (with <partner>)": a surface of
    several pairs has an offset in each."""
    from ..core.geometry import boundary
    candidates = [s for s in surfaces if s.kind == "bspline_surface"]
    joins, found = boundary.g1_joins(candidates, DEFAULT_ANGLE_DEG)
    if not joins:
        reason = (f"no two surfaces share a G1 boundary (unit normals within "
                  f"{DEFAULT_ANGLE_DEG:g} degree along a common edge; {found} common "
                  f"boundar{'y' if found == 1 else 'ies'} found, none G1)")
        runs.skipped["pair"] = reason
        return
    whole = len(joins) == 1 and len(candidates) == len(surfaces) == 2
    made, reasons = [], []
    for number, (i, j, _) in enumerate(joins):
        a, b = candidates[i], candidates[j]
        if progress is not None:
            progress(number / len(joins), f"{a.name} + {b.name}")
        try:
            results = offset.offset([a, b], "pair", distance, tolerance)
        except InputError as err:
            runs.pairs.append({"surfaces": [a.name, b.name], "status": f"refused: {err}"})
            reasons.append(str(err))
            continue
        if not whole:
            for result, partner in zip(results, (b, a)):
                result.name = f"{result.name} (with {partner.name})"
        runs.pairs.append({"surfaces": [a.name, b.name], "status": "ran"})
        made.append(results)
    if made:
        runs.results["pair"] = made
    else:
        runs.refused["pair"] = (f"every one of the {len(joins)} G1 pair(s) refused: "
                                f"{'; '.join(dict.fromkeys(reasons))}")


def inspect_group(groups, role, distance, bases=None, method=None, progress=None, loop_base=None,
                  tolerance=None):
    """One record per object (a bridge.result_groups.Group: a base surface, one offset, or the
    exact method's pieces of one surface): {name, role, method, entities, meta, inspection,
    values}: the per-surface diagnostics of its role (bases: curvature, cusp, zebra, draft;
    offsets: offset error, and with loop_base (core.inspection.loops.base_distance of every
    base surface of the run) the loops at the run's tolerance: oi_loop and record["loops"]),
    and gap / crease along the common boundaries of all the groups' surfaces. progress: a
    batch.progress.Progress, or None."""
    title = "base surfaces" if role == "base" else f"{method} offsets"
    step = (lambda fraction, message="": None) if progress is None else progress.stage(
        f"diagnostics of the {title}", len(groups))
    records = []
    for index, group in enumerate(groups):
        step(index / len(groups), group.name)
        start = time.perf_counter()
        inspection = diagnostics.inspection_mesh(group.entities, RESOLUTION_PER_SPAN)
        values = {}
        for name in (BASE_DIAGNOSTICS if role == "base" else ("OFFSET_ERROR",)):
            values.update(diagnostics.inspect(name, inspection, distance=distance, bases=bases,
                                              view=ZEBRA_VIEW, axis=ZEBRA_AXIS))
        found = None
        if loop_base is not None:
            found = loops.loops(inspection, loop_base, tolerance)
            values["oi_loop"] = found.flagged
        records.append({"name": group.name, "role": role, "method": method,
                        "entities": group.entities, "meta": group.meta,
                        "inspection": inspection, "values": values, "loops": found,
                        "seconds": time.perf_counter() - start})
    step(1.0, f"{len(groups)} done; joins next")
    start = time.perf_counter()
    everything = [e for group in groups for e in group.entities]
    joint = diagnostics.inspection_mesh(everything, RESOLUTION_PER_SPAN)
    joins = diagnostics.split(joint, diagnostics.inspect(JOIN_DIAGNOSTIC, joint, bases=bases))
    seconds = time.perf_counter() - start
    first = 0
    for record in records:  # each object's entities' parts, in order (merge keeps them so)
        count = len(record["entities"])
        for name in joins[0] if joins else ():
            record["values"][name] = np.concatenate(
                [join[name] for join in joins[first:first + count]])
        first += count
        record["join_seconds"] = seconds
    return records


@dataclasses.dataclass
class Inspection:
    """What inspect_file found: records (the bases', then every method's offsets'), refused
    {method: reason}, counts {method: result_counts}, settings and defaults (Settings.used,
    Settings.defaults), seconds, skipped, pairs (MethodRuns), network (network_section)."""
    records: list
    refused: dict
    counts: dict
    settings: dict
    defaults: dict
    seconds: float
    skipped: dict = dataclasses.field(default_factory=dict)
    pairs: list = dataclasses.field(default_factory=list)
    network: dict = None


def network_section(surfaces, progress=None):
    """The report's "network": the G1 network of the file's B-spline surfaces
    (core.geometry.network, at the pair method's angle tolerance): its summary with that
    angle."""
    from ..core.geometry import network
    candidates = [s for s in surfaces if s.kind == "bspline_surface"]
    if progress is not None:
        progress.stage("the G1 network")(0.0, f"{len(candidates)} surfaces")
    found = network.network(candidates, DEFAULT_ANGLE_DEG)
    return {"angle_tolerance_deg": DEFAULT_ANGLE_DEG,
            **found.summary([s.name for s in candidates])}


def inspect_file(path, distance, settings=None, need_offsets=None, progress=None):
    """The Inspection of a file's surfaces offset by the distance with the Settings' methods.
    An offset record is one object (result_groups: the exact method's pieces of a surface are
    one, its quadratic spline's triangles counted with it, not shown). need_offsets: a
    message; InputError with it (and the methods' refusals) when every method refused, before
    the inspection. progress: a batch.progress.Progress (its lines on stderr for a long run,
    only once the inputs are checked), or None."""
    start = time.perf_counter()
    settings = settings or Settings()
    surfaces = read_surfaces(path)
    distance = check_distance(distance, surfaces)
    offset.check_work(surfaces)  # (every method and the inspection mesh: refused before work)
    runs = run_methods(surfaces, distance, settings, progress)
    if need_offsets and not runs.results:
        raise InputError(f"{need_offsets} (every method refused: "
                         f"{'; '.join({**runs.refused, **runs.skipped}.values())})")
    bases = {s.name: s for s in surfaces}
    network = network_section(surfaces, progress)
    # the loops' base: every surface of the file (two faces of one part interfere too); not
    # for trimmed files yet (LOOPS_NOT_LOOKED_FOR)
    tolerance = settings.tolerance_for(surfaces)
    loop_base = loops.base_distance(surfaces, tolerance) \
        if runs.results and not loops.not_looked_for(surfaces) else None
    records = inspect_group([result_groups.Group(s.name, [s], meta=dict(s.meta))
                             for s in surfaces], "base", distance, progress=progress)
    counts = {}
    for method, made in runs.results.items():
        every = []
        # each pair's offsets on their own (their joins measured with each other), under one
        # progress stage
        step = (lambda fraction, message="": None) if progress is None or len(made) == 1 \
            else progress.stage(f"diagnostics of the {method} offsets", len(made))
        for number, entities in enumerate(made):
            step(number / len(made))
            groups = result_groups.groups(diagnostics.surfaces_of(entities))
            every += groups
            if groups:
                records += inspect_group(groups, "offset", distance, bases, method,
                                         progress if len(made) == 1 else None, loop_base,
                                         tolerance)
        counts[method] = result_counts(every)
    for record in records:
        record["figures"] = figures(record)
    return Inspection(records, runs.refused, counts, settings.used(surfaces),
                      settings.defaults(), time.perf_counter() - start, runs.skipped, runs.pairs,
                      network)


def result_counts(groups):
    """{offsets: objects, offset_pieces: their entities, approximation_triangles: the exact
    method's spline triangles offset (not offsets themselves)} of one method's results."""
    return {"offsets": len(groups), "offset_pieces": sum(len(g.entities) for g in groups),
            "approximation_triangles": sum(len(g.triangles) for g in groups)}


# the figures an offset's method measured itself (meta), copied into its record
METHOD_FIGURES = ("max_gap", "max_crease_deg", "max_error", "max_error_to_offset",
                  "max_error_from_offset", "error_measure", "spline_distance",
                  "certified_radial_bound", "sampled_spans", "sampled_bound", "flags")


def bound_figures(meta):
    """bound: the certified bound; where some spans are only sampled (elber's sampled_spans)
    the larger of it and the sampled figure, named so by bound_measure."""
    if not meta.get("sampled_spans"):
        return {"bound": meta.get("certified_bound"), "bound_measure": "certified"}
    return {"bound": max(meta.get("certified_bound", 0.0), meta["sampled_bound"]),
            "bound_measure": "certified + sampled"}


def largest(values, kept):
    """The largest of values[kept] as a float, None when no vertex is kept (an object with no
    vertex inside its trims: a trimmed patch whose trim holds none of its mesh's vertices)."""
    chosen = np.asarray(values)[kept]
    return float(chosen.max()) if chosen.size else None


def figures(record):
    """The report figures of one record (JSON-ready), all measured on the record's own
    inspection mesh: surface_area its area; cusp_area the part of it where the offset at the
    distance folds (oi_cusp = d * kappa of the base >= 1: on a base at its own points, on an
    offset at the base points it was made from) and max_cusp the largest oi_cusp. Maxima are
    over the counted_vertices (inside the trims): null when there are none."""
    values, meta = record["values"], record["meta"]
    offset_result = record["role"] == "offset"
    cusp_area, surface_area = diagnostics.cusp_area(record["inspection"], values["oi_cusp"])
    kept = diagnostics.counted(values)  # maxima over the vertices inside the trims
    counted = len(values["oi_cusp"]) if isinstance(kept, slice) else int(np.sum(kept))
    out = {"name": record["name"], "role": record["role"], "method": record["method"],
           "source": exchange.source_names(record["entities"][0]) if offset_result else None,
           **bound_figures(meta),
           "gap": largest(values["oi_gap"], kept),
           "crease_deg": largest(values["oi_crease_deg"], kept),
           "cusp_area": cusp_area, "surface_area": surface_area,
           "max_cusp": largest(values["oi_cusp"], kept),
           "degenerate_points": int(values["oi_degenerate"].sum()),
           "vertices": int(len(record["inspection"].mesh.vertices)),
           "counted_vertices": counted,
           "timings": {"diagnostics": record["seconds"], "joins": record["join_seconds"]}}
    if offset_result:
        out["max_offset_error"] = largest(values["oi_offset_error"], kept)
        out["tolerance"] = meta.get("tolerance")
        if result_groups.PIECES in meta:  # the exact method: one object of many pieces
            out.update({key: meta[key] for key in (result_groups.PIECES,
                                                   result_groups.TRIANGLES, "grid")
                        if key in meta})
        out["method_figures"] = {k: meta[k] for k in METHOD_FIGURES if k in meta}
        out["loops"] = record["loops"].figures() if record["loops"] is not None else {
            "not_looked_for": loops.NOT_LOOKED_FOR}
        out["timings"]["offset"] = meta.get("seconds")
    return out


# ---------------------------------------------------------------- diagnose

def safe_name(name):
    """A file name part from an object name: accents dropped (é -> e), anything but ASCII
    letters, digits, '.', '_', '-' as '_'; "surface" when nothing is left."""
    ascii_name = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode()
    return re.sub(r"[^A-Za-z0-9._-]+", "_", ascii_name).strip("._") or "surface"


def unique_names(names):
    """The file names, made distinct (ignoring case, for case-insensitive file systems) by a
    suffix before the extension: a.inspection.ply, a.2.inspection.ply, ... in order."""
    taken, out = set(), []
    for name in names:
        stem, dot, rest = name.partition(".inspection")
        candidate, number = name, 1
        while candidate.lower() in taken:
            number += 1
            candidate = f"{stem}.{number}{dot}{rest}"
        taken.add(candidate.lower())
        out.append(candidate)
    return out


def json_ready(value):
    """The value with every float that is not finite as None (JSON has no NaN / Infinity)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.generic):
        return json_ready(value.item())
    return value


def write_file(path, data):
    """core.exchange.write_atomic: the whole file or none, an InputError naming it."""
    exchange.write_atomic(path, data)


def report_text(report_dict):
    return json.dumps(json_ready(report_dict), indent=1, allow_nan=False)


def import_trimesh():
    """The trimesh module (diagnose writes its PLY meshes with it), or InputError."""
    try:
        import trimesh
        import trimesh.exchange.ply
    except ImportError:
        raise InputError("trimesh is needed for diagnose (it writes the PLY meshes): pip install"
                         " trimesh, or run it in Blender with the extension installed, which"
                         " bundles it") from None
    return trimesh


def write_ply(path, record):
    """The inspection mesh as a binary PLY: oi_* vertex attributes (floats; oi_degenerate as
    uchar), oi_patch per face, vertex colours of the record's headline diagnostic (sRGB)."""
    trimesh = import_trimesh()
    mesh = record["inspection"].mesh
    faces = mesh.faces if mesh.faces.shape[1] == 3 else np.concatenate(
        [mesh.faces[:, [0, 1, 2]], mesh.faces[:, [0, 2, 3]]])
    patch = mesh.patch if mesh.faces.shape[1] == 3 else np.concatenate([mesh.patch, mesh.patch])
    out = trimesh.Trimesh(vertices=mesh.vertices, faces=faces, process=False,
                          vertex_normals=mesh.normals if len(mesh.vertices) else None)
    for name, values in record["values"].items():
        out.vertex_attributes[name] = np.asarray(values, dtype=np.uint8 if values.dtype == bool
                                                 else np.float64)
    out.face_attributes["oi_patch"] = patch.astype(np.int32)
    shown = HEADLINE[record["role"]]
    rgba = record_scale([record], shown).colours(record["values"][shown])
    srgb = np.where(rgba[:, :3] <= 0.0031308, 12.92 * rgba[:, :3],
                    1.055 * np.power(np.maximum(rgba[:, :3], 0.0031308), 1 / 2.4) - 0.055)
    if len(rgba):  # (trimesh cannot write the colours of no vertex)
        out.visual.vertex_colors = np.column_stack([np.round(255 * srgb),
                                                    np.full(len(rgba), 255)]).astype(np.uint8)
    write_file(path, trimesh.exchange.ply.export_ply(out, encoding="binary",
                                                     include_attributes=True))


def say_skipped(inspection):
    """One line on stderr per method skipped (pair with no G1 pair in the file), after the
    command's own line: a note, not a failure (exit 0)."""
    from .inputs import note
    for method, reason in inspection.skipped.items():
        note(f"{method}: skipped: {reason}")


def method_status(inspection, method):
    """"ran", "refused: <reason>" or "skipped: <reason>" (pair with no G1 pair)."""
    if method in inspection.refused:
        return f"refused: {inspection.refused[method]}"
    if method in inspection.skipped:
        return f"skipped: {inspection.skipped[method]}"
    return "ran"


def report(args, inspection):
    return {"input": str(args.input), "distance": float(args.distance),
            "settings": inspection.settings, "defaults": inspection.defaults,
            "methods": {m: method_status(inspection, m) for m in methods_of(args)},
            "pairs": inspection.pairs,
            "network": inspection.network,
            "counts": inspection.counts,
            "objects": [r["figures"] for r in inspection.records],
            "seconds": inspection.seconds}


def diagnose(args):
    from .inputs import check_output_folder
    from .progress import Progress
    import_trimesh()  # refused before any work
    check_output_folder(args.out)
    progress = Progress()
    inspection = inspect_file(args.input, args.distance, Settings.of(args), progress=progress)
    records = inspection.records
    names = unique_names([(f"{r['method']}." if r["method"] else "")
                          + f"{safe_name(r['name'])}.inspection.ply" for r in records])
    with new_output_folder(args.out) as out:
        step = progress.stage("writing the meshes", len(records))
        for index, (record, name) in enumerate(zip(records, names)):
            step(index / len(records), name)
            record["figures"]["mesh"] = name
            write_ply(out / name, record)
        write_file(out / "report.json", report_text(report(args, inspection)))
    say(f"{len(records)} inspection meshes and report.json written to {out}")
    say_skipped(inspection)
    return 0


# ---------------------------------------------------------------- render

def pictures_of(records, diagnostic, methods=METHODS):
    """[(title, records)] the diagnostic is shown on: the bases, and/or each method's offsets."""
    groups = []
    if diagnostic != "OFFSET_ERROR":
        groups.append(("input surfaces", [r for r in records if r["role"] == "base"]))
    if diagnostic in ("OFFSET_ERROR", "GAP", "CREASE"):
        for method in methods:
            shown = [r for r in records if r["method"] == method]
            if shown:
                groups.append((f"{method} offsets", shown))
    return groups


def diagnostics_of(args):
    """The canonical names of render's --diagnostic a,b,c (any case, each once, in order), or
    InputError naming the unknown one and the choices."""
    parts = [part for part in str(args.diagnostic).split(",") if part.strip()]
    if not parts:
        raise InputError(f"--diagnostic {args.diagnostic!r}: give one or more diagnostics, "
                         "comma-separated")
    return tuple(dict.fromkeys(diagnostics.diagnostic_name(part) for part in parts))


def render(args):
    """One inspection of the file, then the pictures of every diagnostic of --diagnostic
    a,b,c from it (one index.html and report.json for them all)."""
    from .progress import Progress
    chosen = diagnostics_of(args)  # refused before any work
    import_bpy()  # InputError without Blender's bpy
    from .inputs import check_output_folder
    check_output_folder(args.out)
    progress = Progress()
    inspection = inspect_file(
        args.input, args.distance, Settings.of(args),
        need_offsets=("offset_error: no offset to show" if "OFFSET_ERROR" in chosen else None),
        progress=progress)
    refused = {**inspection.refused, **inspection.skipped}
    pictures = {d: pictures_of(inspection.records, d, methods_of(args)) for d in chosen}
    for diagnostic, shown in pictures.items():
        if not shown:
            raise InputError(f"{diagnostic.lower()}: no offset to show (every method refused: "
                             f"{'; '.join(refused.values())})")
    views = VIEWS if args.views else {"front": VIEWS["front"]}
    with new_output_folder(args.out) as out:
        entries = []
        with blender_console_quiet() as stderr:
            progress.stream = stderr  # the command's own stderr, not Blender's (muted)
            for diagnostic in chosen:
                entries += render_pictures(out, pictures[diagnostic], diagnostic, views,
                                           args.engine or DEFAULT_ENGINE, progress)
        progress.stream = None
        write_index(out / "index.html", args, ", ".join(chosen), entries, refused)
        write_file(out / "report.json", report_text(report(args, inspection)))
    say(f"{len(entries)} picture(s) and index.html written to {out}")
    say_skipped(inspection)
    return 0


def record_scale(records, shown):
    """The one core.inspection.scales.Scale of the attribute `shown` over these records
    (scales.shared_scale: anchored to the offsets' own tolerances, else the defaults)."""
    return scales.shared_scale(shown, [(r["entities"], r["values"]) for r in records],
                               DEFAULT_ANGLE_DEG)


def render_pictures(out, pictures, diagnostic, views, engine, progress=None):
    """Render every picture from every view; [(file name, title, view, scale, figures, where)].
    Every picture of the diagnostic shows one scale (record_scale of all of them). Each
    picture group's worst value (worst_place) is shown: a view that shows it is added when
    none of `views` does (views_showing), and `where` (worst_note, None for zebra) says where
    it is and which view shows it. progress: a batch.progress.Progress (a line per picture on
    a long run), or None."""
    total = len(pictures) * len(views)
    step = (lambda fraction, message="": None) if progress is None else progress.stage(
        "pictures", total)
    import bpy
    from ..bridge import inspection as bridge
    from ..bridge.render import clear_scene
    shown = diagnostics.ATTRIBUTES[diagnostic][0]
    scale = record_scale([r for _, group in pictures for r in group], shown)  # one for all
    zebra = diagnostics.zebra_light(ZEBRA_VIEW, ZEBRA_AXIS) if diagnostic == "ZEBRA" else None
    entries = []
    for title, group in pictures:
        clear_scene()
        objects = []
        shown_on = zebra_meshes(group, zebra) if zebra else [
            (r["inspection"], r["values"]) for r in group]
        for record, (mesh, values) in zip(group, shown_on):
            if len(mesh.mesh.faces) == 0:
                continue  # nothing to draw (a patch trimmed away): in the figures only
            attributes = dict(values, **{bridge.COLOR: scale.colours(values[shown],
                                                                     values.get(scales.LOOP))})
            objects.append(bridge.write_named(f"{record['name']} inspection", mesh,
                                              attributes, scale, zebra=zebra))
        place = worst_place(group, shown) if objects else None
        shown_views = views
        if place is not None and looks_like_zero(scale, place["value"]):
            place["views"] = None  # nothing for a view to look for
        elif place is not None:
            shown_views = views_showing(place, objects, views)
        note = None if place is None else worst_note(place)
        total += len(shown_views) - len(views)
        for view, direction in (shown_views.items() if objects else ()):
            name = f"{safe_name(diagnostic.lower())}.{safe_name(title)}.{view}.png"
            step(len(entries) / total, name)
            # (the temporary ends in .png: kept so); a picture Blender did not write whole is
            # an OSError of render.write_png, an InputError naming the file from atomic_path
            with exchange.atomic_path(out / name) as temporary:
                bridge.render_picture(temporary, bpy.context.scene, objects, scale,
                                      direction, engine, RESOLUTION, caption=title, zebra=zebra)
            entries.append((name, title, view, scale, [r["figures"] for r in group], note))
    step(1.0, f"{len(entries)} rendered")
    return entries


def worst_place(group, attribute):
    """Where the picture's worst value of `attribute` is (scales.worst_index over the records'
    vertices that count): {attribute, value, object, entity, uv, position, normal}; None when
    no value is worse than another (zebra) or none counts."""
    values = [np.asarray(r["values"][attribute], dtype=float) for r in group]
    counted = [np.zeros(len(v), dtype=bool) for v in values]
    for record, kept in zip(group, counted):
        kept[diagnostics.counted(record["values"])] = True
    index = scales.worst_index(attribute, np.concatenate(values), np.concatenate(counted))
    if index is None:
        return None
    ends = np.cumsum([len(v) for v in values])
    number = int(np.searchsorted(ends, index, side="right"))
    record, vertex = group[number], index - (ends[number - 1] if number else 0)
    mesh = record["inspection"]
    return {"attribute": attribute, "value": float(values[number][vertex]),
            "object": record["name"], "entity": mesh.entities[mesh.owner[vertex]].name,
            "uv": tuple(float(c) for c in mesh.mesh.uv[vertex]),
            "position": tuple(float(c) for c in mesh.mesh.vertices[vertex]),
            "normal": tuple(float(c) for c in mesh.mesh.normals[vertex]),
            "tolerance": default_tolerance(*[e for r in group for e in r["entities"]])}


def looks_like_zero(scale, value):
    """Whether the value sits within one step of a 256-colour map from the scale's zero (its
    bottom, "<= floor" on a log scale, a diverging scale's centre): it looks like zero (a gap
    of 1e-15), not a value a view must be found for."""
    zero = scale.centre if scale.centre is not None else scale.lo
    return abs(float(scale.position(value) - scale.position(zero))) < 1.0 / 256


def views_showing(place, objects, views):
    """The views to render so that one shows the worst value: `views`, with place["views"] set
    to those of them whose picture shows it (bridge.inspection.picture_shows); when none does,
    the first of VIEWS' others, then of the views along the worst point's normal and against
    it ("normal", "reverse_normal"), that does, added (place["added"]); place["views"] stays
    empty when none of them shows it (place["tried"]: every view tried)."""
    import bpy
    from ..bridge import inspection as bridge
    scene = bpy.context.scene

    def shows(direction):
        camera = bridge.frame_picture(scene, objects, direction, RESOLUTION)
        return bridge.picture_shows(scene, camera, place["position"], place["tolerance"])

    place["views"] = [view for view, direction in views.items() if shows(direction)]
    place["tried"] = list(views)
    if place["views"]:
        return views
    normal = np.asarray(place["normal"])
    others = [(v, d) for v, d in VIEWS.items() if v not in views] + [
        ("normal", tuple(normal)), ("reverse_normal", tuple(-normal))]
    for view, direction in others:
        place["tried"].append(view)
        if np.linalg.norm(direction) > 0 and shows(direction):
            place["views"], place["added"] = [view], True
            return {**views, view: direction}
    return views


def worst_note(place):
    """The caption's words on where the worst value is and which view shows it."""
    (u, v), position = place["uv"], ", ".join(f"{c:.4g}" for c in place["position"])
    text = (f"worst {place['attribute']} {place['value']:.4g} on {place['object']} "
            f"({place['entity']} at (u, v) = ({u:.4g}, {v:.4g}), position ({position}))")
    if place["views"] is None:
        return text + ": it looks like zero on the scale (no view sought)"
    if not place["views"]:
        return text + f": hidden in every view tried ({', '.join(place['tried'])})"
    seen = ", ".join(place["views"])
    added = " (added: no view asked for shows it)" if place.get("added") else ""
    return text + f": seen in the {seen} view{'s' if len(place['views']) > 1 else ''}{added}"


def zebra_meshes(group, light):
    """[(inspection, values)] of a picture's records for zebra: meshes fine enough for the
    vertex colours at the picture's size (diagnostics.zebra_mesh, for the diagonal of
    everything the picture frames)."""
    framed = [e for r in group for e in r["entities"]]
    out = []
    for record in group:
        mesh = diagnostics.zebra_mesh(record["entities"], light, framed)
        out.append((mesh, diagnostics.inspect("ZEBRA", mesh, view=light.view, axis=light.axis,
                                              stripes=light.stripes)))
    return out


@contextlib.contextmanager
def blender_console_quiet():
    """Blender's own console lines on stderr (its GPU set-up prints "EGL Error ..." headless)
    kept off the command's stderr while it renders: the command's one line stays the only one.
    Yields a text stream on the command's own stderr (progress lines), or None."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield None
        return
    try:
        with open(os.devnull, "wb") as null, \
                os.fdopen(saved, "w", closefd=False) as own:
            os.dup2(null.fileno(), 2)
            yield own
    finally:
        os.dup2(saved, 2)
        os.close(saved)


FIGURE_KEYS = ("method", "bound", "gap", "crease_deg", "cusp_area", "max_offset_error",
               "degenerate_points")


def _number(value):
    if isinstance(value, float):
        return f"{value:.4g}"
    return "" if value is None else html.escape(str(value))


def write_index(path, args, diagnostic, entries, refused):
    """index.html: every picture with its figures; a script marks each picture loaded
    (data-loaded = its natural width) so a headless browser can check them."""
    rows = []
    for name, title, view, scale, group, where in entries:
        shown = scale.attribute
        table = "".join(
            f"<tr><th>{html.escape(f['name'])}</th>"
            + "".join(f"<td>{_number(f.get(k))}</td>" for k in FIGURE_KEYS) + "</tr>"
            for f in group)
        head = "".join(f"<th>{k}</th>" for k in FIGURE_KEYS)
        rows.append(f"""<figure>
<img src="{html.escape(name)}" alt="{html.escape(shown)} on the {html.escape(title)}, {view}">
<figcaption>{html.escape(shown)} on the {html.escape(title)}, {view} view; colour scale:
{html.escape(scale.summary())}{"" if where is None else "<br>" + html.escape(where)}</figcaption>
<table><tr><th>object</th>{head}</tr>{table}</table>
</figure>""")
    notes = "".join(f"<li>{html.escape(m)}: {html.escape(r)}</li>" for m, r in refused.items())
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Offset Inspector: {diagnostic.lower()} at distance {args.distance:g}</title>
<style>body{{font-family:sans-serif;margin:2em}} img{{max-width:100%}}
table{{border-collapse:collapse}} td,th{{border:1px solid #bbb;padding:2px 6px}}</style>
</head><body>
<h1>{html.escape(diagnostic.lower())} of {html.escape(str(args.input))}, \
distance {args.distance:g}</h1>
{''.join(rows)}
<ul>{notes}</ul>
<script>
window.addEventListener("load", function () {{
  var images = document.images, loaded = 0;
  for (var i = 0; i < images.length; i++) {{
    images[i].setAttribute("data-loaded", images[i].naturalWidth);
    if (images[i].complete && images[i].naturalWidth > 0) loaded++;
  }}
  document.body.setAttribute("data-images", loaded + "/" + images.length);
}});
</script>
</body></html>
"""
    write_file(path, page)
