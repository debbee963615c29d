"""`demo --out DIR`: the tour of the extension, built in code and rendered with Workbench.

First the embedded default scene (DIR/demo.png): the bottle of core.models (body and shoulder
joining G1 along a common boundary) and Blender's own NURBS torus next to it, converted to
engine surfaces (bridge.nurbs_read), tessellated with exact normals (core.tessellate), written
as meshes (bridge.mesh_write) and rendered (bridge.render) with a caption. Then the tour
(`TOUR`), one picture each with its colour legend drawn into it, in DIR/tour/, and every figure
in DIR/report.json. Captions and legends are the batch's (bridge.legend), the colours the
scales of core.inspection.scales (anchored to the tolerances, as the batch's pictures):
- pair.png: the G1 bottle offset with the pair method against its baselines, crease painted;
- elber.png: the Elber-Cohen offset of the bottle painted with its errors;
- exact.png: exact rational offsets of the C1 quadratic spline of Bastl's Example 3 (on the
  scale of their default tolerance: the spline's 2 % approximation error shows beyond it);
- torus_cusps.png: shell previews of a three-quarter torus, cusps in red.
A part that fails does not stop the tour (the other parts are still worth having): it is
recorded as {part: reason} under "failed" in the returned summary and in report.json, and
reported on stderr, one line per failed part (the demo command then exits 1).
"""
import json
import math
import pathlib
import sys
import time
from dataclasses import dataclass

import numpy as np

from ..core.formats import blender_knots
from ..core.inspection import tessellate
from ..core.models import models
from ..core.splines import differential

PICTURE = "demo.png"
REPORT = "report.json"
TOUR_FOLDER = "tour"   # the tour's pictures: DIR/tour/<part>.png
RESOLUTION = {"Body": 8, "Shoulder": 8}   # samples per knot span of each bottle surface
TORUS_RESOLUTION = 10
COLOURS = {"Body": (0.10, 0.30, 0.55, 1.0), "Shoulder": (0.30, 0.52, 0.78, 1.0),
           "Torus": (0.85, 0.38, 0.10, 1.0)}  # linear RGBA: two blues for the bottle's two surfaces
# Blender's torus primitive has outer radius 1 and tube radius 0.25: scaled by 20 it is half as
# high as the bottle; it stands upright on the bottle's ground plane, to its right.
TORUS_SCALE = 20.0
TORUS_LOCATION = (44.0, 0.0, 20.0)
TORUS_ROTATION_DEG = (90.0, 0.0, 24.0)


def run(out_dir, tour=None):
    """Build, convert, tessellate, write and render the demo scene and the tour (`TOUR`
    unless given); return the summary: the tour's pictures (or failure reasons) under "parts",
    {part: reason} of the failed parts under "failed" (empty when all went well), report.json
    under "report"."""
    import bpy

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    clock = Stopwatch()
    summary = default_scene(bpy, out, clock)
    parts = {part.name: run_part(bpy, part, out / TOUR_FOLDER, clock)
             for part in (TOUR if tour is None else tour)}
    failed = {name: entry["failed"] for name, entry in parts.items() if "failed" in entry}
    report = out / REPORT
    report.write_text(json.dumps({"default_scene": summary, "parts": parts, "failed": failed},
                                 indent=2, default=str))
    summary["parts"] = {name: entry.get("png", entry.get("failed"))
                        for name, entry in parts.items()}
    summary["failed"] = failed
    summary["report"] = str(report.resolve())
    summary["seconds"] = clock.laps
    return summary


def default_scene(bpy, out, clock):
    """The bottle and Blender's torus, converted and rendered to demo.png; their figures."""
    from ..bridge import mesh_write, nurbs_read, render

    render.clear_scene()
    bottle = models.bottle()
    torus_object = add_blender_torus(bpy)
    torus = nurbs_read.entities_from_object(torus_object)
    conversion_error = blender_agreement(bpy, torus_object, torus[0])
    torus_object.hide_render = torus_object.hide_viewport = True  # its tessellation is shown
    clock.lap("build and convert")

    meshes = []
    for surface in bottle:
        meshes.append(write_surface(mesh_write, nurbs_read, surface, RESOLUTION[surface.name],
                                    COLOURS[surface.name]))
    for surface in torus:
        meshes.append(write_surface(mesh_write, nurbs_read, surface, TORUS_RESOLUTION,
                                    COLOURS["Torus"], name=f"{surface.name} (converted)"))
    clock.lap("tessellate and write")

    join = bottle_join(bottle)
    png = render_tour_picture(bpy, out / PICTURE, [obj for obj, _ in meshes],
                              lambda o: default_scene_legend(o, join, conversion_error),
                              view=render.VIEW_DIRECTION)
    clock.lap("render")
    return {
        "png": png,
        "objects": [obj.name for obj, _ in meshes],
        "vertices": sum(len(t.vertices) for _, t in meshes),
        "faces": sum(len(t.faces) for _, t in meshes),
        "degenerate_vertices": int(sum(t.degenerate.sum() for _, t in meshes)),
        "bottle_join": join,
        "torus_conversion_error": conversion_error,
    }


def default_scene_legend(overlay, join, conversion_error):
    """demo.png's caption, as the tour's: what is shown, its colours, and its figures."""
    from ..bridge import legend
    items = [(COLOURS["Body"], "bottle body"), (COLOURS["Shoulder"], "bottle shoulder"),
             (COLOURS["Torus"], "Blender's NURBS torus, converted")]
    angle = math.degrees(join["max_normal_angle_rad"])
    legend.draw_swatches(overlay, f"G1 join: normals within {angle:.1g} deg; torus within "
                                  f"{conversion_error:.1g} of Blender's (relative)", items,
                         "the bottle of core.models and Blender's torus, tessellated with exact "
                         "normals")


class Stopwatch:
    def __init__(self):
        self.laps, self._last = {}, time.perf_counter()

    def lap(self, name):
        now = time.perf_counter()
        self.laps[name] = round(now - self._last, 3)
        self._last = now


def add_blender_torus(bpy):
    """Blender's NURBS torus primitive, placed and scaled next to the bottle."""
    bpy.ops.surface.primitive_nurbs_surface_torus_add(location=TORUS_LOCATION)
    torus = bpy.context.active_object
    torus.name = "Torus"
    # Set on the object: the operator ignores its scale argument, and with a rotation argument
    # it builds a flat annulus (bpy 5.0.1: the control points get squashed onto a plane).
    torus.scale = (TORUS_SCALE,) * 3
    torus.rotation_euler = tuple(math.radians(a) for a in TORUS_ROTATION_DEG)
    bpy.context.view_layer.update()  # matrix_world is stale until the view layer updates
    return torus


def blender_agreement(bpy, obj, surface):
    """Largest distance between Blender's own tessellation of the one-spline surface `obj`
    (world space) and the converted engine surface at the same parameters, relative to the
    bounding-box diagonal (Blender evaluates in single precision: about 1e-7)."""
    spline = obj.data.splines[0]
    params = [blender_knots.KnotMode(getattr(spline, f"point_count_{axis}"),
                                     getattr(spline, f"order_{axis}"),
                                     getattr(spline, f"use_endpoint_{axis}"),
                                     getattr(spline, f"use_bezier_{axis}"),
                                     getattr(spline, f"use_cyclic_{axis}"),
                                     ).surface_parameters(getattr(spline, f"resolution_{axis}"))
              for axis in "uv"]
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    try:
        local = np.empty(3 * len(mesh.vertices), dtype=np.float32)
        mesh.vertices.foreach_get("co", local)
    finally:
        evaluated.to_mesh_clear()
    matrix = np.array(obj.matrix_world)
    blender = local.reshape(-1, 3).astype(float) @ matrix[:3, :3].T + matrix[:3, 3]
    engine = surface.evaluate(params[0], params[1], grid=True).reshape(-1, 3)
    if engine.shape != blender.shape:
        raise RuntimeError(f"{obj.name}: Blender made {len(blender)} vertices, expected "
                           f"{len(engine)}")
    diagonal = np.linalg.norm(np.ptp(engine, axis=0))
    return float(np.linalg.norm(engine - blender, axis=1).max() / diagonal)


def write_surface(mesh_write, nurbs_read, surface, resolution, colour, name=None):
    """Tessellate one engine surface into a mesh object (exact normals, oi_patch per face, its
    colour as object colour and as oi_color), keeping the exact spline data on the object.
    Returns (object, tessellation)."""
    mesh = tessellate.tessellate_surface(surface, resolution)
    obj = mesh_write.write_mesh(name or surface.name, mesh.vertices, mesh.faces, mesh.normals,
                                point_attributes={"oi_color": uniform(len(mesh.vertices), colour)},
                                face_attributes={"oi_patch": mesh.patch}, color=colour)
    mesh_write.set_active_color(obj.data, "oi_color")  # shown as the tour's, legend and all
    nurbs_read.store(obj, [surface])
    return obj, mesh


def bottle_join(bottle, samples=181):
    """Figures of the common boundary: largest normal angle (G1 says 0) and the ratio of the
    cross-boundary derivatives (C1 would say 1)."""
    body, shoulder = bottle
    v = np.linspace(0.0, 1.0, samples)
    body_ders = body.derivatives(np.ones_like(v), v, 2)
    shoulder_ders = shoulder.derivatives(np.zeros_like(v), v, 2)
    nb, _ = differential.unit_normals(body_ders)
    ns, _ = differential.unit_normals(shoulder_ders)
    angle = np.arctan2(np.linalg.norm(np.cross(nb, ns), axis=1), np.einsum("ij,ij->i", nb, ns))
    ratio = (np.linalg.norm(shoulder_ders[1, 0], axis=1)
             / np.linalg.norm(body_ders[1, 0], axis=1))
    return {"max_normal_angle_rad": float(angle.max()),
            "gap": float(np.linalg.norm(body_ders[0, 0] - shoulder_ders[0, 0], axis=1).max()),
            "cross_derivative_ratio": [float(ratio.min()), float(ratio.max())]}


# ================================================================ the tour

@dataclass
class Part:
    """One picture of the tour: `build(bpy, out)` -> figures (with "png")."""
    name: str
    build: object


def run_part(bpy, part, out, clock):
    """The part's figures, or {"failed": reason} (reported on stderr in one line)."""
    from ..bridge import render
    render.clear_scene()
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        figures = part.build(bpy, out)
    except Exception as err:  # one broken part must not cost the rest of the tour
        reason = " ".join(f"{type(err).__name__}: {err}".split())  # one line
        print(f"demo: {part.name}: failed: {reason}", file=sys.stderr)
        figures = {"failed": reason}
    figures["seconds"] = round(time.perf_counter() - start, 3)
    clock.lap(part.name)
    return figures


# ---------------------------------------------------------------- pictures with a legend

LEGEND_ROOM = 1.4          # the camera steps back by this factor to leave room for the legend
LEGEND_LIFT = 0.36         # ... and the objects move up by this fraction of the half height
TOUR_VIEW = (0.25, -1.0, 0.38)  # from the scene's centre towards the camera: rows side by side


def render_tour_picture(bpy, path, objects, draw_legend, labels=(), view=None):
    """Render `objects` (attribute colours) with room below for the legend drawn by
    draw_legend(overlay) (a bridge.legend.Overlay: the batch's legend renderer), and
    [(objects, text)] labels under groups of objects."""
    from ..bridge import legend, render
    scene = bpy.context.scene
    camera = render.frame_attribute_colours(scene, objects, view or TOUR_VIEW)
    leave_room_below(bpy, camera, objects)
    overlay = legend.Overlay(scene)
    draw_legend(overlay)
    overlay.labels_below(labels)
    return render.write_png(scene, path)


def leave_room_below(bpy, camera, objects):
    """Step the framed camera back and down so the objects fill the upper part of the frame."""
    from mathutils import Vector
    from ..bridge import render
    corners = render.world_bounding_corners(objects)
    centre = Vector(0.5 * (corners.min(axis=0) + corners.max(axis=0)))
    rotation = camera.matrix_world.to_3x3()
    forward, up = rotation @ Vector((0, 0, -1)), rotation @ Vector((0, 1, 0))
    distance = (centre - camera.location).dot(forward) * LEGEND_ROOM
    half = 0.5 * camera.data.sensor_width / camera.data.lens * 9 / 16
    camera.location = centre - forward * distance - up * (LEGEND_LIFT * half * distance)
    bpy.context.view_layer.update()


def write_painted(name, mesh, rgba, offset=(0.0, 0.0, 0.0), attributes=None):
    """A mesh object of a tessellation coloured per vertex, moved by `offset`."""
    from ..bridge import mesh_write
    points = dict(attributes or {}, oi_color=rgba)
    obj = mesh_write.write_mesh(name, mesh.vertices + np.asarray(offset), mesh.faces,
                                mesh.normals, point_attributes=points)
    mesh_write.set_active_color(obj.data, "oi_color")
    return obj


def uniform(count, colour):
    return np.tile(np.asarray(colour, dtype=float), (count, 1))


# ---------------------------------------------------------------- the parts

PAIR_DISTANCE, PAIR_TOLERANCE = 1.5, 0.01   # the bottle is 80 tall, 32 wide
PAIR_BASELINES = ("independent", "farouki", "hoschek")
BOTTLE_SPACING = 40.0
JOIN_BAND = 4.0             # vertices this close to the common boundary show its crease
NEUTRAL = (0.42, 0.42, 0.45, 1.0)


def pair_part(bpy, out):
    """The bottle's pair offset and each baseline on main, side by side; a band along the
    common boundary shows the crease there, measured by core.boundary, on the crease scale
    (log from its floor to the pair method's angle tolerance: core.inspection.scales)."""
    from ..bridge import legend
    from ..core import offset
    from ..core.geometry import boundary
    from ..core.inspection import scales
    from ..core.methods.satoh import pair
    bottle = models.bottle()
    join = boundary.find_common_boundary(*bottle)
    methods = ["pair", *PAIR_BASELINES]
    rows = []
    for method in methods:
        start = time.perf_counter()
        results = offset.offset(bottle, method, PAIR_DISTANCE, PAIR_TOLERANCE)
        seconds = time.perf_counter() - start
        figures = boundary.measure_join(results[0], results[1], join)
        rows.append((method, results, figures, seconds))
    scale = scales.scale_of("oi_crease_deg",
                            np.concatenate([f.crease_deg for _, _, f, _ in rows]),
                            angle_tolerance_deg=pair.DEFAULT_ANGLE_DEG)
    objects, labels, report = [], [], {}
    for index, (method, results, figures, seconds) in enumerate(rows):
        mesh = tessellate.merge([tessellate.tessellate_surface(r, 6) for r in results])
        obj = write_painted(f"{method} offset", mesh, join_band(mesh, figures, scale),
                            (index * BOTTLE_SPACING, 0.0, 0.0))
        objects.append(obj)
        labels.append(([obj], f"{method}: gap {figures.max_gap:.1e}\n"
                              f"crease {figures.max_crease_deg:.1e} deg"))
        report[method] = {"max_gap": figures.max_gap, "max_crease_deg": figures.max_crease_deg,
                          "meta_max_gap": max(r.meta.get("max_gap", float("nan")) for r in results),
                          "meta_max_crease_deg": max(r.meta.get("max_crease_deg", float("nan"))
                                                     for r in results),
                          "max_error": max(r.meta.get("max_error", 0.0) for r in results),
                          "flags": [f for r in results for f in r.meta.get("flags", [])],
                          "seconds": round(seconds, 3)}
    png = render_tour_picture(
        bpy, out / "pair.png", objects,
        lambda o: legend.draw_scale(
            o, scale, f"the G1 join of body and shoulder, offsets at d = {PAIR_DISTANCE}, "
                      f"angle tolerance {pair.DEFAULT_ANGLE_DEG:g} deg"),
        labels)
    return {"png": png, "distance": PAIR_DISTANCE, "tolerance": PAIR_TOLERANCE,
            "crease_scale": {"floor_deg": scale.floor, "hi_deg": scale.hi,
                             "beyond": scale.above},
            "methods": report}


def join_band(mesh, figures, scale):
    """Per-vertex colours: neutral, and within JOIN_BAND of the common boundary the crease
    of its nearest measured point on the crease scale (core.inspection.scales.Scale)."""
    rgba = uniform(len(mesh.vertices), NEUTRAL)
    points = figures.points
    for lo in range(0, len(mesh.vertices), 4096):  # (chunk, samples) distances at a time
        chunk = mesh.vertices[lo:lo + 4096]
        distance2 = ((chunk ** 2).sum(axis=1)[:, None] + (points ** 2).sum(axis=1)[None, :]
                     - 2.0 * chunk @ points.T)
        nearest = np.argmin(distance2, axis=1)
        near = distance2[np.arange(len(chunk)), nearest] <= JOIN_BAND ** 2
        rgba[lo:lo + 4096][near] = scale.colours(figures.crease_deg[nearest[near]])
    return rgba


ELBER_DISTANCE, ELBER_TOLERANCE = 1.5, 0.01
ELBER_RESOLUTION = 2        # mesh samples per knot span of the (refined) offsets
ELBER_SPACING = 52.0


def elber_part(bpy, out):
    """The bottle's Elber-Cohen offset painted twice on one colour scale anchored to the
    tolerance, [0, tolerance]: with the inspection's oi_offset_error (core.diagnostics: the
    distance from S + d N, the measure of the tolerance, bounded by core.elber's
    certified_bound) and with the paper's radial error | |A - S| - d | (Elber-Cohen Eq. 5:
    eps = |A - S|^2 - d^2, bounded by certified_radial_bound)."""
    from ..bridge import legend
    from ..core import offset
    from ..core.inspection import diagnostics, scales
    bottle = models.bottle()
    bases = {surface.name: surface for surface in bottle}
    start = time.perf_counter()
    results = offset.offset(bottle, "elber", ELBER_DISTANCE, ELBER_TOLERANCE, fit="interpolate")
    seconds = time.perf_counter() - start
    inspection = diagnostics.inspection_mesh(results, ELBER_RESOLUTION)
    painted = diagnostics.inspect("OFFSET_ERROR", inspection, bases=bases)["oi_offset_error"]
    radial = np.zeros(len(painted))
    for result, where, uv in inspection.parts():
        base = diagnostics.base_of(result, bases)
        gap = inspection.mesh.vertices[where] - base.evaluate(uv[:, 0], uv[:, 1])
        radial[where] = np.abs(np.linalg.norm(gap, axis=1) - ELBER_DISTANCE)
    # one scale for both, [0, tolerance]: a miss of either shows in the colour beyond it
    scale = scales.scale_of("oi_offset_error", np.concatenate([painted, radial]),
                            tolerance=ELBER_TOLERANCE)
    bound = max(r.meta.get("certified_bound", float("nan")) for r in results)
    radial_bound = max(r.meta["certified_radial_bound"] for r in results)
    points = sum(int(np.prod(r.shape)) for r in results)
    objects = []
    for index, (name, error) in enumerate((("oi_offset_error", painted),
                                           ("radial error", radial))):
        objects.append(write_painted(f"elber {name}", inspection.mesh, scale.colours(error),
                                     (index * ELBER_SPACING, 0.0, 0.0), {"oi_error": error}))
    labels = [([objects[0]], f"distance from S + d N\nsampled max {painted.max():.2g}\n"
                             f"certified bound {bound:.2g}"),
              ([objects[1]], f"radial error | |A - S| - d |\nsampled max {radial.max():.2g}\n"
                             f"certified bound {radial_bound:.2g}")]
    png = render_tour_picture(
        bpy, out / "elber.png", objects,
        lambda o: legend.draw_scale(o, scale, f"Elber-Cohen, d = {ELBER_DISTANCE}, tolerance "
                                              f"{ELBER_TOLERANCE}: certified bound {bound:.2g}, "
                                              f"{points} control points"),
        labels)
    return {"png": png, "distance": ELBER_DISTANCE, "tolerance": ELBER_TOLERANCE,
            "fit": "interpolate", "certified_bound": bound,
            "certified_radial_bound": radial_bound, "radial_max_error": float(radial.max()),
            "painted_max_offset_error": float(painted.max()),
            "surfaces": elber_surfaces(inspection, radial, painted), "control_points": points,
            "meta_max_error": max(r.meta.get("max_error", 0.0) for r in results),
            "flags": [f for r in results for f in r.meta.get("flags", [])],
            "offset_seconds": round(seconds, 3)}


def elber_surfaces(inspection, radial, painted):
    """Per offset surface: its certificates (core.elber: certified_bound of the distance from
    S + d N, certified_radial_bound of the radial error, and the spans only sampled, where no
    certificate exists) and the largest radial and painted errors on its vertices."""
    figures = {}
    for result, where, _ in inspection.parts():
        meta = result.meta
        figures[result.name] = {
            "certified_bound": meta.get("certified_bound"),
            "certified_radial_bound": meta["certified_radial_bound"],
            "sampled_spans": meta.get("sampled_spans", 0),
            "radial_max_error": float(radial[where].max()),
            "painted_max_offset_error": float(painted[where].max())}
    return figures


EXACT_DISTANCE, EXACT_GRID = 0.3, (3, 3)   # the paper's grid
# a tolerance the paper's 3 x 3 grid meets (its spline 2.15 % of the diameter from the surface,
# its pieces about 0.10 from the surface's offset), so that the picture's scale [0, tolerance]
# shows where the error lies; the default one (1e-3 of the diagonal, 0.0044) would paint
# everything in the colour beyond the tolerance
EXACT_TOLERANCE = 0.12
EXACT_SPACING = 3.8
BASE_COLOUR = (0.55, 0.55, 0.58, 1.0)


def exact_part(bpy, out):
    """Bastl's Example 3: the surface, and the exact rational offsets of its C1 quadratic spline
    painted with their distance from the original surface's exact offset. Figures: the
    spline's distance from the surface relative to the bounding-box diameter (the paper's
    2.1 %), the pieces' max_error (their distance from the original surface's exact offset,
    both ways, sampled: the tool's one measure of an offset's error), and the pieces' distance
    from their own triangles' exact offsets (own_offset_error: rounding)."""
    from ..bridge import legend
    from ..core import offset
    from ..core.inspection import diagnostics, scales
    from ..core.methods.bastl import quadratic_spline
    from ..core.methods.satoh import pair
    surface = quadratic_spline.example3_surface()
    start = time.perf_counter()
    results = offset.offset([surface], "exact", EXACT_DISTANCE, EXACT_TOLERANCE,
                            grid=EXACT_GRID)
    seconds = time.perf_counter() - start
    triangles = [r for r in results if r.meta.get("method") != "exact"]
    pieces = [r for r in results if r.meta.get("method") == "exact"]
    base_mesh = diagnostics.inspection_mesh(triangles).mesh
    base = write_painted("quadratic spline", base_mesh,
                         uniform(len(base_mesh.vertices), BASE_COLOUR))
    inspection = diagnostics.inspection_mesh(pieces)
    values = diagnostics.inspect("OFFSET_ERROR", inspection, bases={surface.name: surface})
    error, inside = values["oi_offset_error"], diagnostics.counted(values)
    hi = float(error[inside].max())  # inside the trims
    scale = scales.shared_scale("oi_offset_error", [(pieces, values)], pair.DEFAULT_ANGLE_DEG)
    exact = write_painted("exact offsets", inspection.mesh, scale.colours(error),
                          (EXACT_SPACING, 0.0, 0.0), {"oi_offset_error": error})
    approximation = max(t.meta["spline_distance"] for t in triangles)
    pieces_error = max(p.meta["max_error"] for p in pieces)
    diameter = quadratic_spline.bounding_box_diameter(surface)
    own = own_offset_error(inspection, results)[inside]
    degrees = sorted({int(np.max(p.degree)) for p in pieces})  # a number, not a list
    labels = [([base], f"C1 quadratic spline of Example 3, {len(triangles)} triangles\n"
                       f"{approximation:.2g} from the surface "
                       f"({100 * approximation / diameter:.2f} % of the diameter)"),
              ([exact], f"{len(pieces)} exact offset pieces, degree "
                        f"{', '.join(map(str, degrees))}\n"
                        f"max_error {pieces_error:.2g} (both ways, sampled)\n"
                        f"off their triangles' offsets by {own.max():.0e}")]
    png = render_tour_picture(
        bpy, out / "exact.png", [base, exact],
        lambda o: legend.draw_scale(o, scale, f"Example 3's exact pieces (d = {EXACT_DISTANCE}, "
                                              f"tolerance {EXACT_TOLERANCE:g}) against the "
                                              f"surface's own offset"),
        labels)
    return {"png": png, "distance": EXACT_DISTANCE, "grid": list(EXACT_GRID),
            "triangles": len(triangles), "pieces": len(pieces), "degrees": degrees,
            "approximation_max_error": approximation, "bounding_box_diameter": diameter,
            "approximation_relative_error": approximation / diameter,
            "pieces_max_error": pieces_error,
            "painted_max_error": hi, "tolerance": scale.hi,
            "pieces_own_offset_error": float(own.max()),
            "offset_seconds": round(seconds, 3)}


def own_offset_error(inspection, results):
    """Per vertex of the inspected exact offset pieces: the distance from the exact offset
    T + d N of the piece's own quadratic triangle T (results[meta source_patch]), at the
    nearest point of T + d N (core.diagnostics.offset_error: footpoints with the distance).
    The pieces are exact for T (Bastl Algorithms 1-3): rounding inside their trims."""
    from ..core.inspection import diagnostics
    error = np.zeros(len(inspection.mesh.vertices))
    for piece, where, uv in inspection.parts():
        triangle = results[piece.meta["source_patch"]]
        error[where] = diagnostics.offset_error(piece, triangle, uv[:, 0], uv[:, 1],
                                                piece.meta["distance"])
    return error


TORUS_MAJOR, TORUS_MINOR = 2.0, 0.8
TORUS_THICKNESSES = (-0.5, -1.0, 1.4)   # inside the tube; beyond its radius; outwards past R - r
TORUS_VIEW = (0.2, -1.0, 0.8)
TORUS_GAP = 1.2            # between the shells' outlines


def three_quarter_torus():
    """The torus of core.primitives cut at v = 3/4 (its knot of full multiplicity there), so
    the shell's walls show its thickness."""
    from ..core.splines.bspline import BSplineSurface
    from ..core.models.primitives import torus
    whole = torus(TORUS_MAJOR, TORUS_MINOR)
    kv = whole.knots[1]
    keep = 7  # control columns up to v = 3/4
    knots = np.r_[kv[:keep + 2], kv[keep + 1]]
    return BSplineSurface(whole.degree, (whole.knots[0], knots), whole.points[:, :keep],
                          whole.weights[:, :keep], name="torus 3/4")


def offset_layer_areas(shell, thickness):
    """(cusp_area, surface_area) of a shell's offset layer at `thickness`, as report.json of the
    batch measures them on an offset's own mesh (core.diagnostics.folded_area: the area where
    d * kappa of the base >= 1, and the whole area)."""
    from ..core.inspection import diagnostics
    triangles = shell.triangles(thickness)
    layer = np.repeat(shell.layer, shell.sizes - 2)  # fan triangles follow their polygons
    return diagnostics.folded_area(shell.vertices(thickness), triangles[layer == 1],
                                   shell.cusp_indicator(thickness))


def torus_part(bpy, out):
    """Shell previews of a three-quarter torus at three thicknesses, cusps highlighted."""
    from ..bridge import legend, shell_objects
    from ..core.inspection import shell as core_shell
    surface = three_quarter_torus()
    shell = core_shell.build([surface], TORUS_THICKNESSES[0], resolution=12)
    objects, labels, figures = [], [], {}
    radii = [TORUS_MAJOR + TORUS_MINOR + max(thickness, 0.0) for thickness in TORUS_THICKNESSES]
    centres = np.cumsum([0.0] + [a + b + TORUS_GAP for a, b in zip(radii, radii[1:])])
    for centre, thickness in zip(centres, TORUS_THICKNESSES):
        obj = shell_objects.write_shell(f"torus shell {thickness:g}", shell, thickness)
        obj.location.x = centre
        objects.append(obj)
        fraction = float(np.mean(shell.cusp_mask(thickness)[:shell.count]))
        labels.append(([obj], f"d = {thickness:g}\n{100 * fraction:.0f} % cusps"))
        cusp_area, surface_area = offset_layer_areas(shell, thickness)
        figures[f"{thickness:g}"] = {"cusp_vertex_fraction": fraction,
                                     "surface_area": surface_area, "cusp_area": cusp_area,
                                     "max_cusp": float(shell.cusp_indicator(thickness).max())}
    items = [(shell_objects.SURFACE_COLOR, "surface"), (shell_objects.OFFSET_COLOR, "offset"),
             (shell_objects.CUSP_COLOR, "cusp: d * kappa >= 1")]
    png = render_tour_picture(
        bpy, out / "torus_cusps.png", objects,
        lambda o: legend.draw_swatches(o, "the offset folds where d * kappa >= 1", items,
                                       f"shell previews of a torus (R = {TORUS_MAJOR:g}, "
                                       f"r = {TORUS_MINOR:g})"),
        labels, view=TORUS_VIEW)
    return {"png": png, "major": TORUS_MAJOR, "minor": TORUS_MINOR,
            "vertices": 2 * shell.count, "thicknesses": figures}


TOUR = (
    Part("pair", pair_part),
    Part("elber", elber_part),
    Part("exact", exact_part),
    Part("torus_cusps", torus_part),
)
