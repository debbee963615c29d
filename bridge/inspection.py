"""Inspection meshes: a diagnostic of core.inspection.diagnostics painted as oi_* attributes on a
mesh.

Every inspected object gets a mesh object "<object name> inspection" (created if missing,
rebuilt otherwise) made from its exact entities (core.inspection.diagnostics.inspection_mesh),
holding the
float attributes of the diagnostic, `oi_degenerate` (BOOLEAN, POINT), `oi_normal` (FLOAT_VECTOR,
POINT: the exact unit normals), `oi_patch` (INT, FACE) and `oi_color` (FLOAT_COLOR, POINT: the
shown attribute on its core.inspection.scales.Scale, one for everything painted together),
with the scale, its range and the shown attribute as custom properties of the mesh. An offset
result painted with CUSP or OFFSET_ERROR also gets `oi_loop` (BOOLEAN, POINT: its loops,
core.inspection.loops), which its cusp map shows in the loop colour (the CUSP/LOOP legend). A zebra
map also gets the per-pixel zebra material (bridge.zebra_shader: Material Preview, EEVEE and
Cycles; oi_color is what Solid shading and Workbench show). Everything is computed
for every object before the first object is touched (`plan` then `apply`), so an error changes
nothing. Each inspection object keeps the state of its source it was made from
(nurbs_read.source_state: control points, weights, orders, knot modes, matrix_world): `is_stale`
says when the source changed since, `stale_inspections` which of a scene's did.
"""
import bpy
import numpy as np

from ..core.inspection import diagnostics, loops, scales
from ..core.methods.satoh import pair
from ..core.errors import InputError
from ..core.offset import check_length_for_size
from ..core.splines.bspline import default_tolerance
from . import mesh_write, nurbs_read, zebra_shader

SUFFIX = " inspection"
SOURCE_PROPERTY = "oi_inspection_source"   # on the inspection object: its source object's name
STATE_PROPERTY = "oi_source_state"  # on the inspection object: nurbs_read.source_state of it
COLOR = "oi_color"
RANGE_MIN, RANGE_MAX, ACTIVE = "oi_range_min", "oi_range_max", "oi_diagnostic"
SCALE = "oi_scale"        # on the inspection mesh: its core.inspection.scales.Scale as JSON
LOOP_DIAGNOSTICS = ("CUSP", "OFFSET_ERROR")  # painted on an offset result, they add its oi_loop


def inspection_name(source):
    return f"{source.name}{SUFFIX}"


def source_of(obj):
    """The object an inspection mesh shows (the object itself if it is not one)."""
    name = obj.get(SOURCE_PROPERTY)
    return bpy.data.objects.get(name, obj) if isinstance(name, str) else obj


def entities_of(obj):
    """The exact entities of an object (nurbs_read.exact_entities), InputError when it has
    none."""
    entities = nurbs_read.exact_entities(obj)
    if entities:
        return entities
    raise InputError(f"{obj.name}: no exact spline data to inspect (select NURBS surfaces, "
                     "converted or offset objects)")


def sources(objects):
    """[(source object, entities)] of the objects (inspection meshes stand for their sources),
    each source once, by name."""
    unique = {source_of(obj).name: source_of(obj) for obj in objects}
    return [(obj, entities_of(obj)) for _, obj in sorted(unique.items())]


def known_bases():
    """{entity name: entity} of every object with stored data: the bases of offset results."""
    bases = {}
    for obj in bpy.data.objects:
        try:
            entities = nurbs_read.load(obj) or []
        except InputError:
            continue
        bases.update((e.name, e) for e in entities)
    return bases


def plan(groups, diagnostic, progress=None, zebra=None, **options):
    """[(source, inspection, values)]: the diagnostic of each group [(source, entities)].

    CREASE and GAP look at the common boundaries of all the groups' surfaces together (two
    selected objects joining along an edge); the others at each group on its own; OFFSET_ERROR
    at the offset results among the groups (their bases are found by name). ZEBRA takes its
    light, a diagnostics.ZebraLight, as `zebra`, on meshes fine enough for its vertex colours
    (diagnostics.zebra_mesh)."""
    diagnostic = diagnostics.diagnostic_name(diagnostic)
    mesh_of = diagnostics.inspection_mesh
    if diagnostic == "ZEBRA":
        if zebra is None:
            raise ValueError("plan: zebra needs its light (diagnostics.zebra_light)")
        options.update(view=zebra.view, axis=zebra.axis, stripes=zebra.stripes)
        mesh_of = lambda entities: diagnostics.zebra_mesh(entities, zebra)  # noqa: E731
    if diagnostic == "OFFSET_ERROR":  # the offset results of the selection (bases selected too)
        groups = [g for g in groups if any("method" in e.meta for e in g[1])] or groups
    if diagnostic in ("CREASE", "GAP") and len(groups) > 1:
        everything = [e for _, entities in groups for e in entities]
        inspection = diagnostics.inspection_mesh(everything)
        values = diagnostics.inspect(diagnostic, inspection, progress=progress, **options)
        return _split(groups, inspection, values)
    planned = []
    for index, (source, entities) in enumerate(groups):
        inspection = mesh_of(entities)
        part = None if progress is None else (
            lambda fraction, name, i=index: progress((i + fraction) / len(groups), name))
        planned.append((source, inspection, diagnostics.inspect(diagnostic, inspection,
                                                                progress=part, **options)))
    if diagnostic in LOOP_DIAGNOSTICS:
        add_loops(planned, options.get("bases") or {})
    return planned


def has_loops(entities):
    """Whether an object's entities are offset results at a constant distance (their loops
    are looked for: core.inspection.loops)."""
    return bool(entities) and all("method" in e.meta and "distance" in e.meta for e in entities)


def add_loops(planned, bases):
    """oi_loop (core.inspection.loops: closer than |d| - tolerance to the base, not the true
    offset) into the values of every planned offset result, the base being every stored
    surface of the file that is not an offset result itself, the tolerance the result's
    own."""
    offsets = [(inspection, values) for _, inspection, values in planned
               if has_loops(inspection.entities)]
    surfaces = diagnostics.surfaces_of(e for e in bases.values() if "method" not in e.meta)
    if not offsets or not surfaces or loops.not_looked_for(surfaces):
        return  # (trimmed bases: not looked for yet, as in the batch's diagnose)
    tolerances = [max(float(e.meta.get("tolerance") or default_tolerance(e))
                      for e in inspection.entities) for inspection, _ in offsets]
    query = loops.base_distance(surfaces, min(tolerances))
    for (inspection, values), tolerance in zip(offsets, tolerances):
        values[scales.LOOP] = loops.loops(inspection, query, tolerance).flagged


def _split(groups, inspection, values):
    """The joint inspection of several groups cut back into one per group."""
    planned, first = [], 0
    for source, entities in groups:
        count = len(diagnostics.surfaces_of(entities))
        part = diagnostics.inspection_mesh(entities)
        where = np.isin(inspection.owner, np.arange(first, first + count))
        planned.append((source, part, {k: v[where] for k, v in values.items()}))
        first += count
    return planned


def shown_attribute(diagnostic):
    return diagnostics.ATTRIBUTES[diagnostics.diagnostic_name(diagnostic)][0]


def shared_scale(planned, diagnostic):
    """The one core.inspection.scales.Scale of the shown attribute over every planned
    inspection (scales.shared_scale: anchored to the offsets' own tolerances, else the
    defaults, default_tolerance and the pair method's angle)."""
    return scales.shared_scale(shown_attribute(diagnostic),
                               [(inspection.entities, values) for _, inspection, values in planned],
                               pair.DEFAULT_ANGLE_DEG)


def apply(planned, diagnostic, zebra=None):
    """Write each planned inspection onto its inspection object, all on one scale (so that
    objects painted together compare); zebra: the diagnostics.ZebraLight of a zebra map (its
    per-pixel material). Returns the objects."""
    scale = shared_scale(planned, diagnostic)
    return [write(source, inspection,
                  dict(values, **{COLOR: scale.colours(values[scale.attribute],
                                                       values.get(scales.LOOP))}), scale, zebra)
            for source, inspection, values in planned]


def write(source, inspection, point_attributes, scale, zebra=None):
    """Create or rebuild the inspection object of `source` with these attributes."""
    obj = write_named(inspection_name(source), inspection, point_attributes, scale,
                      collection=source.users_collection[0] if source.users_collection else None,
                      zebra=zebra)
    obj[SOURCE_PROPERTY] = source.name
    obj[STATE_PROPERTY] = nurbs_read.source_state(source)
    return obj


def is_stale(obj):
    """An inspection object whose source changed since it was painted (its state differs from
    the one kept; one painted before states were kept counts as changed); False for any other
    object and for one whose source is gone (nothing to refresh it from)."""
    name = obj.get(SOURCE_PROPERTY)
    source = bpy.data.objects.get(name) if isinstance(name, str) else None
    return source is not None and obj.get(STATE_PROPERTY) != nurbs_read.source_state(source)


def stale_inspections(scene):
    """The scene's inspection objects whose source changed since they were painted, by name."""
    return sorted((obj for obj in scene.objects if obj.type == 'MESH' and is_stale(obj)),
                  key=lambda o: o.name)


def diagnostic_shown(obj):
    """The diagnostic (DIAGNOSTIC_ITEMS identifier) whose attribute an inspection object
    shows, or None."""
    shown = obj.data.get(ACTIVE) if obj.type == 'MESH' else None
    return next((name for name, attributes in diagnostics.ATTRIBUTES.items()
                 if shown is not None and attributes[0] == shown), None)


def write_named(name, inspection, point_attributes, scale, collection=None, zebra=None):
    """The mesh object `name` with the attributes, oi_normal, oi_patch, colour and its scale
    (range, shown attribute and the whole Scale as JSON, for the panel's legend), and with
    `zebra` (a diagnostics.ZebraLight) the zebra material of that light (without: no zebra
    material, which would show stale stripes). An existing one
    keeps the attributes of earlier diagnostics when it already holds this very mesh (same
    faces on the same positions); otherwise it is rebuilt and they go, as they describe other
    geometry."""
    mesh = inspection.mesh
    point_attributes = {k: np.asarray(v) for k, v in point_attributes.items()}
    point_attributes[zebra_shader.NORMAL] = np.asarray(mesh.normals, dtype=float)
    face_attributes = {"oi_patch": mesh.patch.astype(np.int32)}
    obj = bpy.data.objects.get(name)
    if obj is not None and obj.type == 'MESH':
        same = mesh_write.has_geometry(obj.data, mesh.vertices, mesh.faces)
        mesh_write.replace_geometry(obj, mesh.vertices, None if same else mesh.faces,
                                    mesh.normals, point_attributes, face_attributes)
    else:
        obj = mesh_write.write_mesh(name, mesh.vertices, mesh.faces, mesh.normals,
                                    point_attributes, face_attributes, collection=collection)
    mesh_write.set_active_color(obj.data, COLOR)
    keep_scale(obj.data, scale)
    if zebra is not None:
        zebra_shader.assign(obj.data, zebra)
    else:
        zebra_shader.detach(obj.data)
    return obj


def keep_scale(mesh, scale):
    mesh[RANGE_MIN], mesh[RANGE_MAX] = float(scale.lo), float(scale.hi)
    mesh[ACTIVE], mesh[SCALE] = scale.attribute, scale.to_json()


def follow_distance(scene, distance):
    """Live preview of the offset distance: every inspection mesh of the scene showing the cusp
    map gets oi_cusp = max(d kmin, d kmax) (core.inspection.diagnostics.cusp_indicator) at the new
    d from
    its stored principal curvatures, with its colours and range; returns the objects (none for
    a distance out of core.offset's range for any model, not finite or beyond 1e30: Paint
    refuses it)."""
    moved = []
    try:
        check_length_for_size(distance, None)
    except InputError:
        return moved
    for obj in scene.objects:
        mesh = obj.data if obj.type == 'MESH' else None
        if mesh is None or mesh.get(ACTIVE) != "oi_cusp" or not mesh.is_editable:
            continue  # (linked library data cannot be written)
        kmin, kmax = (mesh_write.read_float_attribute(mesh, k) for k in ("oi_kmin", "oi_kmax"))
        if kmin is None or kmax is None:
            continue  # painted before the curvatures were kept: paint again to follow
        cusp = diagnostics.cusp_indicator(kmin, kmax, distance)
        trimmed = mesh_write.read_bool_attribute(mesh, "oi_trimmed")
        rgba, scale = scales.colour("oi_cusp", cusp, diagnostics.counted({"oi_trimmed": trimmed}))
        mesh_write.write_point_attributes(mesh, {"oi_cusp": cusp, COLOR: rgba})
        keep_scale(mesh, scale)
        mesh.update()
        moved.append(obj)
    return moved


def show_attribute_colours(context):
    """Solid shading with the attribute colour in every 3D view of the screen (and for
    Workbench renders of the scene)."""
    context.scene.display.shading.color_type = 'VERTEX'
    screen = getattr(context, "screen", None)
    if screen is None:
        return
    for area in screen.areas:
        if area.type == 'VIEW_3D':
            for space in area.spaces:
                if space.type == 'VIEW_3D':
                    space.shading.type = 'SOLID'
                    space.shading.color_type = 'VERTEX'


def view_frame(context, fallback):
    """(direction the first 3D view looks in, from the eye into the scene; its up direction) of
    the first 3D view, else (fallback, None: an upright camera's)."""
    from mathutils import Vector
    screen = getattr(context, "screen", None)
    for area in (screen.areas if screen is not None else []):
        if area.type == 'VIEW_3D' and area.spaces.active.region_3d is not None:
            rotation = area.spaces.active.region_3d.view_rotation
            return (tuple(rotation @ Vector((0.0, 0.0, -1.0))),
                    tuple(rotation @ Vector((0.0, 1.0, 0.0))))
    return tuple(fallback), None


# ---------------------------------------------------------------- pictures with a legend

ROOM = 0.66               # the objects are framed into this fraction of the picture height ...
RAISE = 0.1               # ... raised by this fraction of it, above the legend


def render_picture(path, scene, objects, scale, direction, engine="workbench",
                   resolution=(960, 540), caption=None, samples=None, zebra=None):
    """Render `objects` (inspection meshes painted on the core.inspection.scales.Scale `scale`)
    seen along -direction with the scale's legend drawn into the picture (bridge.legend, under
    `caption`), Workbench (attribute colour) or Cycles (the colour emitted as it is,
    render.setup_cycles, with `samples` per pixel: default render.CYCLES_SAMPLES; with `zebra`,
    a diagnostics.ZebraLight, the stripes computed per pixel: bridge.zebra_shader); the legend
    objects are removed afterwards. Returns the PNG path; an OSError when Blender wrote no
    whole picture (render.write_png)."""
    from . import legend, render
    frame_picture(scene, objects, direction, resolution)
    overlay = legend.Overlay(scene)
    try:
        legend.draw_scale(overlay, scale, caption)
        if engine == "cycles":
            render.setup_cycles(scene, objects, overlay.objects, COLOR,
                                samples or render.CYCLES_SAMPLES,
                                None if zebra is None else zebra_shader.material(zebra))
        render.write_png(scene, path)
    finally:
        overlay.remove()
    return str(path)


def frame_picture(scene, objects, direction, resolution=(960, 540)):
    """The camera of render_picture's pictures: framing `objects` seen along -direction
    (render.frame_attribute_colours), with room for the legend; returns it."""
    from . import render
    camera = render.frame_attribute_colours(scene, objects, direction, resolution)
    make_room_for_legend(scene, camera, render.world_bounding_corners(objects))
    return camera


def picture_shows(scene, camera, point, tolerance):
    """Whether the picture of `camera` (frame_picture) shows the world point: it projects into
    the picture above the legend (frame y above legend.CAPTION_Y + legend.ROW) in front of the
    camera, and the first surface a ray from the camera towards it meets (scene.ray_cast) lies
    within `tolerance` of it (a ray that slips past the point's own faces, grazing them,
    meets nothing in front of it: shown)."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector
    from . import legend
    point = Vector(point)
    x, y, depth = world_to_camera_view(scene, camera, point)
    above_legend = 0.5 * (1.0 + legend.CAPTION_Y + legend.ROW)
    if not (0.0 <= x <= 1.0 and above_legend <= y <= 1.0 and depth > camera.data.clip_start):
        return False
    origin = camera.matrix_world.translation
    ray = point - origin
    hit, location, *_ = scene.ray_cast(bpy.context.evaluated_depsgraph_get(), origin,
                                       ray.normalized(), distance=ray.length + tolerance)
    return not hit or (location - point).length <= tolerance


def make_room_for_legend(scene, camera, corners):
    """Move the framed camera back along its axis (the objects fill ROOM of the height) and
    shift the frame so that they sit RAISE higher, clear of the legend at the bottom."""
    from mathutils import Vector
    centre = Vector(0.5 * (corners.min(axis=0) + corners.max(axis=0)))
    forward = camera.matrix_world.to_quaternion() @ Vector((0.0, 0.0, -1.0))
    depth = (centre - camera.location).dot(forward)  # along the optical axis: stays centred
    camera.location = camera.location - forward * depth * (1.0 / ROOM - 1.0)
    aspect = scene.render.resolution_y / scene.render.resolution_x
    camera.data.shift_y = -RAISE * min(aspect, 1.0)
    camera.data.clip_end /= ROOM
    bpy.context.view_layer.update()
