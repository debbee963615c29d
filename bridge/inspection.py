"""Inspection meshes: a diagnostic of core.diagnostics painted as oi_* attributes on a mesh.

Every inspected object gets a mesh object "<object name> inspection" (created if missing,
rebuilt otherwise) made from its exact entities (core.diagnostics.inspection_mesh), holding the
float attributes of the diagnostic, `oi_degenerate` (BOOLEAN, POINT), `oi_patch` (INT, FACE)
and `oi_color` (FLOAT_COLOR, POINT: the shown attribute through its colour map), with the
colour range and the shown attribute as custom properties of the mesh. Everything is computed
for every object before the first object is touched (`plan` then `apply`), so an error changes
nothing.
"""
import bpy
import numpy as np

from ..core import diagnostics
from ..core.errors import InputError
from . import mesh_write, nurbs_read

SUFFIX = " inspection"
SOURCE_PROPERTY = "oi_inspection_source"   # on the inspection object: its source object's name
COLOR = "oi_color"
RANGE_MIN, RANGE_MAX, ACTIVE = "oi_range_min", "oi_range_max", "oi_diagnostic"


def inspection_name(source):
    return f"{source.name}{SUFFIX}"


def source_of(obj):
    """The object an inspection mesh shows (the object itself if it is not one)."""
    name = obj.get(SOURCE_PROPERTY)
    return bpy.data.objects.get(name, obj) if isinstance(name, str) else obj


def entities_of(obj):
    """The exact entities of an object: its stored data, else its NURBS splines converted."""
    entities = nurbs_read.load(obj)
    if entities:
        return entities
    if obj.type in nurbs_read.CONVERTIBLE_TYPES:
        return nurbs_read.entities_from_object(obj)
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


def plan(groups, diagnostic, progress=None, **options):
    """[(source, inspection, values)]: the diagnostic of each group [(source, entities)].

    CREASE and GAP look at the common boundaries of all the groups' surfaces together (two
    selected objects joining along an edge); the others at each group on its own."""
    diagnostic = diagnostics.diagnostic_name(diagnostic)
    if diagnostic in ("CREASE", "GAP") and len(groups) > 1:
        everything = [e for _, entities in groups for e in entities]
        inspection = diagnostics.inspection_mesh(everything)
        values = diagnostics.inspect(diagnostic, inspection, **options)
        return _split(groups, inspection, values)
    planned = []
    for index, (source, entities) in enumerate(groups):
        if progress is not None:
            progress(index / len(groups), source.name)
        inspection = diagnostics.inspection_mesh(entities)
        planned.append((source, inspection, diagnostics.inspect(diagnostic, inspection,
                                                                **options)))
    return planned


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


def apply(planned, diagnostic):
    """Write each planned inspection onto its inspection object; returns the objects."""
    shown = shown_attribute(diagnostic)
    objects = []
    for source, inspection, values in planned:
        rgba, lo, hi = diagnostics.colour(shown, values[shown])
        objects.append(write(source, inspection, dict(values, **{COLOR: rgba}), shown, lo, hi))
    return objects


def write(source, inspection, point_attributes, shown, lo, hi):
    """Create or rebuild the inspection object of `source` with these attributes."""
    mesh = inspection.mesh
    point_attributes = {k: np.asarray(v) for k, v in point_attributes.items()}
    face_attributes = {"oi_patch": mesh.patch.astype(np.int32)}
    obj = bpy.data.objects.get(inspection_name(source))
    if obj is not None and obj.type == 'MESH' and obj.get(SOURCE_PROPERTY) == source.name:
        same_topology = (len(obj.data.vertices) == len(mesh.vertices)
                         and len(obj.data.polygons) == len(mesh.faces))
        mesh_write.replace_geometry(obj, mesh.vertices, None if same_topology else mesh.faces,
                                    mesh.normals, point_attributes, face_attributes)
    else:
        collection = source.users_collection[0] if source.users_collection else None
        obj = mesh_write.write_mesh(inspection_name(source), mesh.vertices, mesh.faces,
                                    mesh.normals, point_attributes, face_attributes,
                                    collection=collection)
        obj[SOURCE_PROPERTY] = source.name
    mesh_write.set_active_color(obj.data, COLOR)
    obj.data[RANGE_MIN], obj.data[RANGE_MAX], obj.data[ACTIVE] = float(lo), float(hi), shown
    return obj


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


def view_direction(context, fallback):
    """The direction the first 3D view looks in (from the eye into the scene), else fallback."""
    from mathutils import Vector
    screen = getattr(context, "screen", None)
    for area in (screen.areas if screen is not None else []):
        if area.type == 'VIEW_3D' and area.spaces.active.region_3d is not None:
            return tuple(area.spaces.active.region_3d.view_rotation @ Vector((0.0, 0.0, -1.0)))
    return tuple(fallback)
