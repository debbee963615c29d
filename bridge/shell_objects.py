"""Shell objects: the offset shell of core.inspection.shell written as a mesh object, its sources
recorded on it, its cusps painted, moved live to a new thickness.

A shell object holds its sources' names as a JSON list in the custom property
`oi_shell_source` (an older shell holding one plain name is read as that one source), its
thickness, cusp count and resolution in `oi_shell_thickness`, `oi_cusp_vertices`,
`oi_shell_resolution`; it is named "<source> shell" for one source, "<first source> +<N> shell"
for several (the first in name order, N the number of the others). Cusp regions (d * kappa
>= 1: the offset folds there) are red through the colour attribute `oi_color`; `oi_cusp` holds
d * kappa per vertex, `oi_shell_layer` (face) 0 surface, 1 offset, 2 wall.

Live update: the scene setting's update callback calls `update_shells(scene, thickness)`, which
only moves the offset half of each shell's vertices (same topology: bridge.mesh_write's fast
path) and repaints the cusps. The engine shells are cached per shell object; a shell missing
from the cache (after reloading a file), or stale (its sources' states, kept in
`oi_source_state`, changed: edited or moved), is rebuilt once from all its sources' exact data
(left as it is when one of them is gone). Used by the Shell Preview operator, the panel and the
batch's demo.
"""
import json

import bpy

import numpy as np

from ..core.inspection import shell as core_shell
from ..core.errors import InputError
from ..core.offset import check_length_for_size
from . import mesh_write, nurbs_read

SOURCE_KEY = "oi_shell_source"      # custom property of a shell object: its sources' names (JSON)
STATE_KEY = "oi_source_state"  # its sources' nurbs_read.source_state when built (JSON list)
THICKNESS_KEY = "oi_shell_thickness"
CUSP_COUNT_KEY = "oi_cusp_vertices"  # surface vertices whose offset folds at that thickness
RESOLUTION_KEY = "oi_shell_resolution"
SUFFIX = " shell"
# linear RGBA per vertex: the surface layer, its offset, and cusp regions
SURFACE_COLOR = np.array([0.62, 0.60, 0.55, 1.0])
OFFSET_COLOR = np.array([0.08, 0.30, 0.62, 1.0])
CUSP_COLOR = np.array([0.90, 0.04, 0.02, 1.0])
SURFACE_KINDS = ("bspline_surface", "triangular_bezier")

# shell object name -> (engine shell, vertex buffer of the last step)
_cache = {}
def shell_name(source_names):
    """"<source> shell" for one source, "<first> +<N> shell" for N more (in name order)."""
    names = sorted(source_names)
    more = f" +{len(names) - 1}" if len(names) > 1 else ""
    return f"{names[0]}{more}{SUFFIX}"


def is_shell(obj):
    return SOURCE_KEY in obj.keys()


def shell_sources(obj):
    """The names of the shell object's sources: its JSON list, or the one plain name an older
    shell holds."""
    value = obj.get(SOURCE_KEY)
    if not isinstance(value, str):
        return []
    try:
        names = json.loads(value)
    except ValueError:
        return [value]
    if isinstance(names, list) and all(isinstance(name, str) for name in names):
        return names
    return [value]


def set_shell_sources(obj, source_names):
    obj[SOURCE_KEY] = json.dumps(sorted(source_names))


def source_surfaces(obj):
    """The exact surfaces of `obj` (nurbs_read.exact_entities: stored, or a NURBS object's own
    splines read as they are; curves are left out), or [] when it has none."""
    entities = nurbs_read.exact_entities(obj) or []
    return [entity for entity in entities if entity.kind in SURFACE_KINDS]


def scene_shells(scene):
    return [obj for obj in scene.objects if obj.type == 'MESH' and is_shell(obj)]


def point_attributes(shell, thickness):
    """oi_cusp (d * kappa) and oi_color (layer colour, red where the offset folds)."""
    indicator = shell.cusp_indicator(thickness)
    colors = np.empty((2 * shell.count, 4), dtype=np.float32)  # Blender's own precision
    colors[:shell.count] = SURFACE_COLOR
    colors[shell.count:] = OFFSET_COLOR
    colors[indicator >= 1.0] = CUSP_COLOR
    return {"oi_cusp": indicator, "oi_color": colors}


def face_attributes(shell):
    walls = shell.layer == 2
    return {"oi_shell_layer": shell.layer, "sharp_face": walls}  # walls shaded flat


def write_shell(name, shell, thickness, existing=None):
    """Create (or rebuild in place) the shell object `name`; return it."""
    vertices = shell.vertices(thickness)
    flat, sizes = shell.polygons(thickness)
    points, faces = point_attributes(shell, thickness), face_attributes(shell)
    if existing is None:
        obj = mesh_write.write_mesh(name, vertices, flat, point_attributes=points,
                                    face_attributes=faces, sizes=sizes)
    else:
        obj = mesh_write.replace_geometry(existing, vertices, flat, point_attributes=points,
                                          face_attributes=faces, sizes=sizes)
    mesh_write.set_active_color(obj.data, "oi_color")
    record(obj, shell, thickness)
    _cache[obj.name] = (shell, vertices)
    return obj


def record(obj, shell, thickness):
    """Keep the shell's thickness and cusp count on its object (for the panel)."""
    obj[THICKNESS_KEY] = float(thickness)
    obj[CUSP_COUNT_KEY] = cusp_count(shell, thickness)


def cusp_count(shell, thickness):
    return int(np.count_nonzero(shell.cusp_mask(thickness)[:shell.count]))


def remove_shell(obj):
    """Delete a shell object (and its mesh when nothing else uses it)."""
    _cache.pop(obj.name, None)
    mesh = obj.data
    bpy.data.objects.remove(obj)
    if mesh.users == 0:
        bpy.data.meshes.remove(mesh)


def source_states(obj, scene):
    """[nurbs_read.source_state] of a shell's sources as they are now (None for one gone)."""
    found = [scene.objects.get(name) for name in shell_sources(obj)]
    return [None if source is None else nurbs_read.source_state(source) for source in found]


def record_source_states(obj, scene):
    """Keep the states of the shell's sources it is built from (is_stale compares them)."""
    obj[STATE_KEY] = json.dumps(source_states(obj, scene))


def changed_sources(obj, scene):
    """The names of a shell's sources (all still there) that changed since it was built, in
    its order (all of them for a shell built before the states were kept)."""
    names, now = shell_sources(obj), source_states(obj, scene)
    if not names or None in now:
        return []
    try:
        then = json.loads(obj.get(STATE_KEY, "[]"))
    except (TypeError, ValueError):
        then = []
    then = then if isinstance(then, list) and len(then) == len(names) else [None] * len(names)
    return [name for name, a, b in zip(names, then, now) if a != b]


def is_stale(obj, scene):
    """A shell whose sources changed since it was built (changed_sources)."""
    return bool(changed_sources(obj, scene))


def stale_shells(scene):
    """The scene's shells whose sources changed since they were built, by name."""
    return sorted((obj for obj in scene_shells(scene) if is_stale(obj, scene)),
                  key=lambda o: o.name)


def build_from_sources(obj, scene):
    """The engine shell of `obj` built again from all its sources as they are now, at its
    thickness and resolution (None when one of them is gone or none holds surfaces): nothing
    is written."""
    sources = [scene.objects.get(name) for name in shell_sources(obj)]
    if not sources or any(source is None for source in sources):
        return None
    surfaces = [surface for source in sources for surface in source_surfaces(source)]
    if not surfaces:
        return None
    resolution = int(obj.get(RESOLUTION_KEY, core_shell.RESOLUTION))
    return core_shell.build(surfaces, float(obj.get(THICKNESS_KEY, 1.0)), resolution)


def write_rebuilt(obj, shell, scene):
    """Write a shell built again (build_from_sources) over its object, with its sources'
    states."""
    write_shell(obj.name, shell, float(obj.get(THICKNESS_KEY, 1.0)), existing=obj)
    record_source_states(obj, scene)


def cached_shell(obj, scene):
    """The engine shell of the shell object `obj`: cached, or rebuilt from all its sources
    when missing or stale, their data or placement changed since it was built (None when one
    of them is gone or none holds surfaces)."""
    entry = _cache.get(obj.name)
    if (entry is not None and 2 * entry[0].count == len(obj.data.vertices)
            and not is_stale(obj, scene)):
        return entry
    shell = build_from_sources(obj, scene)
    if shell is None:
        return None
    write_rebuilt(obj, shell, scene)
    return _cache[obj.name]


def welded_diagonal(shell):
    """The bounding-box diagonal of a shell's surface vertices (its model's size)."""
    return float(np.linalg.norm(np.ptp(shell.base, axis=0))) if shell.count else 0.0


def update_shells(scene, thickness):
    """Move every shell of the scene to `thickness`: the offset vertices only, and the cusp
    colours; a change of sign rebuilds the faces (the solid's orientation flips). A thickness
    Shell Preview refuses (core.offset's rule: not finite, absurd for the shell's size; 0
    passes, the panel's slider crosses it) moves nothing."""
    moved = []
    for obj in scene_shells(scene):
        try:
            entry = cached_shell(obj, scene)
            if entry is not None:
                check_length_for_size(thickness, welded_diagonal(entry[0]), "shell thickness")
        except InputError:
            continue  # a source's data went bad, or the thickness: leave this shell as it is
        if entry is None:
            continue
        shell, buffer = entry
        if (float(thickness) < 0) != (float(obj.get(THICKNESS_KEY, 1.0)) < 0):
            write_shell(obj.name, shell, thickness, existing=obj)
        else:
            vertices = shell.move(thickness, out=buffer)
            mesh_write.replace_geometry(obj, vertices,
                                        point_attributes=point_attributes(shell, thickness))
            record(obj, shell, thickness)
        moved.append(obj)
    return moved
