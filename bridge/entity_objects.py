"""Blender objects for engine entities: planned first (everything computed and checked), then
created, so an operator never leaves half its objects behind.

A B-spline surface becomes a NURBS SURFACE object when Blender's knot modes hold it exactly,
otherwise a mesh (exact points and normals, `oi_patch` per face); a trimmed surface (`trims`)
becomes a mesh of its trimmed region alone (tessellate_surface cut along the loops, the
resolution by diagnostics.span_resolution's rule: TRIMMED_RESOLUTION), since Blender's NURBS
has no trims, unless the caller asks for an editable NURBS shown untrimmed (trimmed_as NURBS);
a curve becomes a NURBS CURVE object, otherwise a poly curve through its samples; a triangular
patch becomes a mesh; several triangular patches (the exact method's pieces of one surface)
become one mesh, `oi_patch` telling them apart. Every object keeps its entities' exact data
(nurbs_read.store).
"""
from ..core.inspection import diagnostics, tessellate
from ..core.errors import InputError
from . import mesh_write, nurbs_read, nurbs_write

SURFACE_RESOLUTION = 8      # mesh samples per knot span of a surface Blender cannot hold
TRIANGLE_RESOLUTION = 16    # mesh samples per edge of a triangular patch
CURVE_SAMPLES = 32          # poly curve samples per knot span of a curve Blender cannot hold
# A trimmed face's mesh (diagnostics.span_resolution's rule, as Paint Diagnostic's meshes):
TRIMMED_RESOLUTION = 16     # samples per knot span, lowered on faces with many spans so that
TRIMMED_VERTEX_BUDGET = 2000  # a face has about this many vertices at most. Measured on the
# impeller: every face's mesh area within 0.7 % of its exact trimmed area, 537k triangles in
# all (Paint Diagnostic's 8 per span: 442k, but 8 narrow, curved faces of few spans 1-3 % off)


def _mesh_builder(entity, mesh, name=None):
    name = name or entity.name
    try:
        mesh_write.prepare(mesh.vertices, mesh.faces, mesh.normals,
                           face_attributes={"oi_patch": mesh.patch})
    except ValueError as err:
        raise InputError(f"{name}: cannot make a mesh: {err}") from None
    return lambda: mesh_write.write_mesh(name, mesh.vertices, mesh.faces, mesh.normals,
                                         face_attributes={"oi_patch": mesh.patch})


def _curve_builder(entity):
    if nurbs_write.blender_modes(entity) is not None:
        return lambda: nurbs_write.curve_object(entity)
    params, _, _ = tessellate.sample_parameters(entity.knots, entity.degree, CURVE_SAMPLES)
    points = entity.evaluate(params)
    return lambda: nurbs_write.polyline_object(entity.name, points)


def is_trimmed(entity):
    """Whether the entity is a surface with trimming loops (formats.trims)."""
    return entity.kind == "bspline_surface" and bool(getattr(entity, "trims", None))


def builder(entity, exact_nurbs=True, trimmed_as="MESH"):
    """A function creating the entity's object, or None for a kind that has no geometry.

    exact_nurbs=False makes a mesh even when Blender could hold the surface (results of offset
    methods are shown as meshes, ready for diagnostics). trimmed_as (TRIMMED_AS_ITEMS of
    bridge.operator_options): "MESH" shows a trimmed surface as the mesh of its trimmed region
    (what Paint Diagnostic tessellates), "NURBS" makes it a NURBS object where Blender can hold
    it, editable but shown untrimmed (its trims in the stored data only)."""
    if entity.kind == "bspline_surface":
        trimmed = is_trimmed(entity)
        if exact_nurbs and not (trimmed and trimmed_as == "MESH") \
                and nurbs_write.blender_modes(entity) is not None:
            return lambda: nurbs_write.surface_object(entity)
        resolution = (diagnostics.span_resolution(entity, TRIMMED_RESOLUTION,
                                                  TRIMMED_VERTEX_BUDGET)
                      if trimmed else SURFACE_RESOLUTION)
        return _mesh_builder(entity, tessellate.tessellate_surface(entity, resolution))
    if entity.kind == "triangular_bezier":
        return _mesh_builder(entity, tessellate.tessellate_triangular(entity, TRIANGLE_RESOLUTION))
    if entity.kind == "bspline_curve":
        return _curve_builder(entity)
    return None


def pieces_builder(name, pieces, resolution=TRIANGLE_RESOLUTION):
    """A function creating ONE mesh object `name` of several triangular patches (the exact
    method's offset pieces of one surface, or a quadratic spline's triangles): oi_patch of a
    face = the index of its patch in `pieces`."""
    mesh = tessellate.merge([tessellate.tessellate_triangular(p, resolution) for p in pieces])
    return _mesh_builder(pieces[0], mesh, name)


def create(plans):
    """Create the planned objects [(entity or [entities], build)], store the entities on
    their object."""
    created = []
    for entities, build in plans:
        obj = build()
        nurbs_read.store(obj, entities if isinstance(entities, list) else [entities])
        created.append(obj)
    return created


def select_only(context, objects):
    for obj in context.view_layer.objects:
        obj.select_set(False)
    for obj in objects:
        obj.select_set(True)
    if objects:
        context.view_layer.objects.active = objects[0]
