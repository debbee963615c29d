"""`demo --out DIR`: the embedded default scene, built in code and rendered with Workbench.

The bottle of core.models (body and shoulder joining G1 along a common boundary) and Blender's
own NURBS torus next to it, converted to engine surfaces (bridge.nurbs_read), tessellated with
exact normals (core.tessellate), written as meshes (bridge.mesh_write) and rendered to
DIR/demo.png (bridge.render). Later issues grow the demo (offsets, diagnostics).
"""
import math
import pathlib
import time

import numpy as np

from .core import blender_knots, differential, models, tessellate

PICTURE = "demo.png"
RESOLUTION = {"Body": 8, "Shoulder": 8}   # samples per knot span of each bottle surface
TORUS_RESOLUTION = 10
COLOURS = {"Body": (0.10, 0.30, 0.55, 1.0), "Shoulder": (0.30, 0.52, 0.78, 1.0),
           "Torus": (0.85, 0.38, 0.10, 1.0)}  # linear RGBA: two blues for the bottle's two surfaces
# Blender's torus primitive has outer radius 1 and tube radius 0.25: scaled by 20 it is half as
# high as the bottle; it stands upright on the bottle's ground plane, to its right.
TORUS_SCALE = 20.0
TORUS_LOCATION = (44.0, 0.0, 20.0)
TORUS_ROTATION_DEG = (90.0, 0.0, 24.0)


def run(out_dir):
    """Build, convert, tessellate, write and render the demo scene; return what it wrote."""
    import bpy
    from .bridge import mesh_write, nurbs_read, render

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    clock = Stopwatch()
    clear_scene(bpy)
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

    png = render.render_png(out / PICTURE, objects=[obj for obj, _ in meshes])
    clock.lap("render")
    return {
        "png": png,
        "objects": [obj.name for obj, _ in meshes],
        "vertices": sum(len(t.vertices) for _, t in meshes),
        "faces": sum(len(t.faces) for _, t in meshes),
        "degenerate_vertices": int(sum(t.degenerate.sum() for _, t in meshes)),
        "bottle_join": bottle_join(bottle),
        "torus_conversion_error": conversion_error,
        "seconds": clock.laps,
    }


class Stopwatch:
    def __init__(self):
        self.laps, self._last = {}, time.perf_counter()

    def lap(self, name):
        now = time.perf_counter()
        self.laps[name] = round(now - self._last, 3)
        self._last = now


def clear_scene(bpy):
    """Empty the current scene (the factory cube, light and camera) and purge orphan data.

    Not read_factory_settings: inside Blender that would disable the extension running this.
    """
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    bpy.data.orphans_purge(do_local_ids=True, do_linked_ids=True, do_recursive=True)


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
    """Tessellate one engine surface into a mesh object (exact normals, oi_patch per face),
    keeping the exact spline data on the object. Returns (object, tessellation)."""
    mesh = tessellate.tessellate_surface(surface, resolution)
    obj = mesh_write.write_mesh(name or surface.name, mesh.vertices, mesh.faces, mesh.normals,
                                face_attributes={"oi_patch": mesh.patch}, color=colour)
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
