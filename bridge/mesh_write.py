"""Write numpy meshes into Blender fast: positions, faces, exact normals, attributes.

Everything goes through `foreach_set` on whole arrays (no Python loop per vertex or face).
Where Blender exposes geometry as attributes (`position`, `.corner_vert`) those are written
directly: a plain memory copy, several times faster than `vertices.foreach_set('co')` and
`loops.foreach_set('vertex_index')`.

Custom normals: Blender 4.5 and newer keep "free" custom normals as a FLOAT_VECTOR attribute
`custom_normal` (exact, float32); 4.2 only has the encoded corner normals of
`Mesh.normals_split_custom_set_from_vertices`, used there (bridge.compat decides).
"""
from typing import NamedTuple

import bpy
import numpy as np

from .compat import FREE_CUSTOM_NORMALS

CUSTOM_NORMAL = "custom_normal"

# (dtype kind, trailing shape) -> (Blender data type, foreach_set property)
_ATTRIBUTE_TYPES = {
    ("f", ()): ("FLOAT", "value"),
    ("i", ()): ("INT", "value"),
    ("u", ()): ("INT", "value"),
    ("b", ()): ("BOOLEAN", "value"),
    ("f", (3,)): ("FLOAT_VECTOR", "vector"),
    ("f", (4,)): ("FLOAT_COLOR", "color"),
}


def face_arrays(faces, sizes=None):
    """(flat corner -> vertex indices, loop starts, sizes) from (F, k) faces or flat + sizes."""
    faces = np.asarray(faces)
    if sizes is None:
        if faces.ndim != 2 or faces.shape[1] < 3:
            raise ValueError("faces must be an (F, k) array with k >= 3, or flat indices + sizes")
        sizes = np.full(len(faces), faces.shape[1], dtype=np.int32)
    else:
        sizes = np.asarray(sizes, dtype=np.int32)
        if faces.ndim != 1 or sizes.ndim != 1 or int(sizes.sum()) != len(faces):
            raise ValueError("flat faces need sizes whose sum is the number of indices")
        if np.any(sizes < 3):
            raise ValueError("every face needs at least 3 corners")
    corners = np.ascontiguousarray(faces.reshape(-1), dtype=np.int32)
    starts = np.zeros(len(sizes), dtype=np.int32)
    np.cumsum(sizes[:-1], out=starts[1:])
    return corners, starts, sizes


def write_mesh(name, vertices, faces, normals=None, point_attributes=None, face_attributes=None,
               color=None, sizes=None, collection=None):
    """Create a mesh object `name` in `collection` (default: the scene's) and return it.

    vertices (V, 3); faces (F, 3) triangles, (F, 4) quads, or flat indices with `sizes`
    (F,) for mixed polygons; normals (V, 3) exact unit normals, set as custom normals;
    point_attributes {name: (V,) or (V, 3) or (V, 4) array}, face_attributes {name: (F,) array}:
    the Blender type follows the dtype and shape (float -> FLOAT, int -> INT, (..., 3) float ->
    FLOAT_VECTOR, (..., 4) float -> FLOAT_COLOR); color: RGBA object colour (Workbench 'OBJECT').
    Bad input raises ValueError before anything is created.
    """
    geometry = prepare(vertices, faces, normals, point_attributes, face_attributes, sizes)
    mesh = bpy.data.meshes.new(name)
    fill_mesh(mesh, geometry)
    obj = bpy.data.objects.new(name, mesh)
    if color is not None:
        obj.color = _rgba(color)
    (collection or bpy.context.scene.collection).objects.link(obj)
    return obj


def replace_geometry(obj, vertices, faces=None, normals=None, point_attributes=None,
                     face_attributes=None, sizes=None):
    """Replace the geometry of the mesh object `obj` in place (for live previews).

    With faces=None the topology is kept: only positions, normals and the given attributes
    change (vertex count must match), the fast path for dragging a parameter. Otherwise the
    mesh is cleared and rebuilt; the object, its materials and colour stay. Bad input raises
    ValueError and leaves the mesh as it was.
    """
    mesh = obj.data
    if faces is None:
        if len(vertices) != len(mesh.vertices):
            raise ValueError(f"{obj.name}: {len(vertices)} vertices given, the mesh has "
                             f"{len(mesh.vertices)}; pass faces to change the topology")
        geometry = prepare(vertices, None, normals, point_attributes, face_attributes,
                           face_count=len(mesh.polygons))
        _set_positions(mesh, geometry.positions)
        _set_attributes(mesh, geometry.attributes)
        if geometry.normals is not None and FREE_CUSTOM_NORMALS:
            _set_normals(mesh, geometry.normals)
        mesh.update()
        if geometry.normals is not None and not FREE_CUSTOM_NORMALS:
            # encoded normals are stored relative to the faces' own: set them on the new positions
            _set_normals(mesh, geometry.normals)
    else:
        geometry = prepare(vertices, faces, normals, point_attributes, face_attributes, sizes)
        mesh.clear_geometry()
        fill_mesh(mesh, geometry)
    return obj


def has_geometry(mesh, vertices, faces, sizes=None):
    """Whether the mesh datablock already holds these faces (same corners, in order) on these
    vertex positions (to float32 precision): then rewriting it would change nothing but its
    attributes."""
    vertices = np.asarray(vertices, dtype=np.float32).reshape(-1, 3)
    corners, starts, _ = face_arrays(faces, sizes)
    if (len(mesh.vertices), len(mesh.polygons), len(mesh.loops)) != (
            len(vertices), len(starts), len(corners)):
        return False
    held = np.empty(len(starts), dtype=np.int32)
    mesh.polygons.foreach_get("loop_start", held)
    if not np.array_equal(held, starts):
        return False
    held = np.empty(len(corners), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", held)
    if not np.array_equal(held, corners):
        return False
    held = np.empty(vertices.size, dtype=np.float32)
    mesh.vertices.foreach_get("co", held)
    return np.array_equal(held, vertices.reshape(-1))


class Geometry(NamedTuple):
    """Checked arrays ready for foreach_set: float32 / int32, flat."""
    positions: np.ndarray
    corners: np.ndarray
    starts: np.ndarray
    sizes: np.ndarray
    normals: np.ndarray
    attributes: list  # (name, domain, data type, foreach property, flat values)


def prepare(vertices, faces, normals=None, point_attributes=None, face_attributes=None,
            sizes=None, face_count=None):
    """Check the input and convert it (faces=None: keep the topology, face_count faces)."""
    vertices = np.asarray(vertices, dtype=float)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError("vertices must be a (V, 3) array")
    corners = starts = None
    if faces is not None:
        corners, starts, sizes = face_arrays(faces, sizes)
        if len(corners) and (corners.min() < 0 or corners.max() >= len(vertices)):
            raise ValueError("face indices out of range of the vertices")
        face_count = len(starts)
    if normals is not None:
        normals = np.asarray(normals, dtype=np.float32)
        if normals.shape != vertices.shape:
            raise ValueError(f"normals must be {vertices.shape}, got {normals.shape}")
        normals = np.ascontiguousarray(normals).reshape(-1)
    attributes = (_prepare_attributes(point_attributes, "POINT", len(vertices))
                  + _prepare_attributes(face_attributes, "FACE", face_count))
    positions = np.ascontiguousarray(vertices, dtype=np.float32).reshape(-1)
    return Geometry(positions, corners, starts, sizes, normals, attributes)


def fill_mesh(mesh, geometry):
    """Fill an empty mesh datablock with prepared geometry (see write_mesh)."""
    mesh.vertices.add(len(geometry.positions) // 3)
    mesh.loops.add(len(geometry.corners))
    mesh.polygons.add(len(geometry.starts))
    _set_positions(mesh, geometry.positions)
    _set_corner_vertices(mesh, geometry.corners)
    mesh.polygons.foreach_set("loop_start", geometry.starts)
    mesh.update(calc_edges=True)
    _set_attributes(mesh, geometry.attributes)
    if geometry.normals is not None:
        _set_normals(mesh, geometry.normals)
    return mesh


def _set_positions(mesh, positions):
    _set_through_attribute(mesh, ("position", "FLOAT_VECTOR", "vector"), positions,
                           mesh.vertices, "co")


def _set_corner_vertices(mesh, corners):
    _set_through_attribute(mesh, (".corner_vert", "INT", "value"), corners,
                           mesh.loops, "vertex_index")


def _set_through_attribute(mesh, attribute, values, legacy, legacy_key):
    """foreach_set through the generic attribute (name, data type, key) where this Blender
    has it, else through the legacy collection's property."""
    name, data_type, key = attribute
    found = mesh.attributes.get(name)
    if found is not None and found.data_type == data_type:
        found.data.foreach_set(key, values)
    else:
        legacy.foreach_set(legacy_key, values)


def _set_normals(mesh, normals):
    """Custom normals per vertex: the free `custom_normal` attribute (4.5 and newer), else the
    encoded corner normals, set anew on every write (has_custom_normals is already true after
    the first one, so it cannot tell the two kinds apart)."""
    if FREE_CUSTOM_NORMALS:
        _set_attributes(mesh, [(CUSTOM_NORMAL, "POINT", "FLOAT_VECTOR", "vector", normals)])
    else:
        mesh.normals_split_custom_set_from_vertices(normals.reshape(-1, 3))


def _prepare_attributes(attributes, domain, count):
    prepared = []
    for name, values in (attributes or {}).items():
        values = np.asarray(values)
        if len(values) != count:
            raise ValueError(f"attribute {name!r}: {len(values)} values for {count} "
                             f"{domain.lower()} elements")
        key = (values.dtype.kind, values.shape[1:])
        if key not in _ATTRIBUTE_TYPES:
            raise ValueError(f"attribute {name!r}: cannot store dtype {values.dtype} with shape "
                             f"{values.shape} (use (n,) float/int, (n, 3) or (n, 4) float)")
        data_type, prop = _ATTRIBUTE_TYPES[key]
        dtype = {"FLOAT": np.float32, "INT": np.int32, "BOOLEAN": bool}.get(data_type, np.float32)
        flat = np.ascontiguousarray(values, dtype=dtype).reshape(-1)
        prepared.append((name, domain, data_type, prop, flat))
    return prepared


def _set_attributes(mesh, prepared):
    """Write prepared attributes, replacing any of the same name with another type/domain."""
    for name, domain, data_type, prop, flat in prepared:
        attribute = mesh.attributes.get(name)
        if attribute is not None and (attribute.data_type, attribute.domain) != (data_type, domain):
            mesh.attributes.remove(attribute)
            attribute = None
        if attribute is None:
            attribute = mesh.attributes.new(name, data_type, domain)
        attribute.data.foreach_set(prop, flat)


def write_point_attributes(mesh, attributes):
    """Write {name: (V,) or (V, k) values} as point attributes of the mesh datablock."""
    _set_attributes(mesh, _prepare_attributes(attributes, "POINT", len(mesh.vertices)))


def read_float_attribute(mesh, name):
    """The (V,) values of the FLOAT point attribute `name`, or None when the mesh has none."""
    values = _read_point_attribute(mesh, name, "FLOAT", np.float32)  # Blender's own type
    return None if values is None else values.astype(float)


def read_bool_attribute(mesh, name):
    """The (V,) values of the BOOLEAN point attribute `name`, or None when the mesh has none."""
    return _read_point_attribute(mesh, name, "BOOLEAN", bool)


def _read_point_attribute(mesh, name, data_type, dtype):
    attribute = mesh.attributes.get(name)
    if attribute is None or (attribute.data_type, attribute.domain) != (data_type, "POINT"):
        return None
    values = np.empty(len(attribute.data), dtype=dtype)
    attribute.data.foreach_get("value", values)
    return values


def set_active_color(mesh, name):
    """Make the colour attribute `name` the active and rendered one (Workbench 'VERTEX')."""
    mesh.color_attributes.active_color = mesh.color_attributes[name]
    mesh.attributes.active_color = mesh.attributes[name]
    mesh.color_attributes.render_color_index = mesh.color_attributes.active_color_index


def _rgba(color):
    rgba = tuple(float(c) for c in color)
    return rgba if len(rgba) == 4 else rgba[:3] + (1.0,)
