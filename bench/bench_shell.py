"""Live shell preview: the time of one thickness slider step for a shell of about 100k vertices
(the engine moving the offset vertices and repainting the cusps, then the Blender mesh update
through the operator's own update path); the issue asks for under 50 ms.

The welded teapot: its 32 patches as 32 objects, one shell_preview run (the registered
operator: stored data read, one welded engine shell built and written) at the default
resolution and at one giving about 100k vertices, then slider steps through the scene
setting's own update callback."""
import time

import numpy as np

from shared_data import teapot_file

TARGET_SECONDS = 0.050
STEPS = 20


def bumpy_sheet():
    """A bicubic 12 x 12 sheet with bumps (cusps appear on its concave side for larger d)."""
    from offset_inspector.core.splines.bspline import BSplineSurface
    from offset_inspector.core.models.models import uniform_clamped_knots
    s, t = np.meshgrid(np.linspace(0, 10, 12), np.linspace(0, 10, 12), indexing="ij")
    z = 0.8 * np.sin(1.3 * s) * np.cos(0.9 * t)
    knots = uniform_clamped_knots(12)
    return BSplineSurface((3, 3), (knots, knots), np.stack([s, t, z], axis=-1))


def step_times(scene, shell_objects, thicknesses):
    times = []
    for thickness in thicknesses:
        start = time.perf_counter()
        shell_objects.update_shells(scene, thickness)
        times.append(time.perf_counter() - start)
    return np.array(times)


def engine_times(shell, thicknesses, shell_objects):
    buffer = shell.vertices()
    times = []
    for thickness in thicknesses:
        start = time.perf_counter()
        shell.move(thickness, out=buffer)
        shell_objects.point_attributes(shell, thickness)
        times.append(time.perf_counter() - start)
    return np.array(times)


def run_size(bpy, resolution):
    from offset_inspector.core.inspection import shell as core_shell
    from offset_inspector.bridge import shell_objects
    surface = bumpy_sheet()
    start = time.perf_counter()
    shell = core_shell.build([surface], 0.2, resolution)
    build = time.perf_counter() - start
    obj = shell_objects.write_shell("bench shell", shell, 0.2)
    obj[shell_objects.SOURCE_KEY] = "bench source"
    thicknesses = np.linspace(0.2, 1.5, STEPS)  # one slider drag, cusps growing
    engine = engine_times(shell, thicknesses, shell_objects)
    steps = step_times(bpy.context.scene, shell_objects, thicknesses)
    vertices = len(obj.data.vertices)
    mesh = obj.data
    bpy.data.objects.remove(obj)
    bpy.data.meshes.remove(mesh)
    return vertices, build, float(np.median(engine)), float(np.median(steps)), float(steps.max())


def cusp_map_steps(bpy, copies):
    """(vertices, median and worst seconds) of distance slider steps repainting a cusp map
    (bridge.inspection.follow_distance) on one inspection mesh of `copies` bumpy sheets (each
    sampled up to diagnostics.VERTEX_BUDGET)."""
    from offset_inspector.bridge import inspection
    from offset_inspector.core.inspection import diagnostics, scales
    from offset_inspector.core.splines.bspline import BSplineSurface
    sheet = bumpy_sheet()
    sheets = [BSplineSurface(sheet.degree, sheet.knots, sheet.points + (11.0 * i, 0.0, 0.0),
                             name=f"sheet {i}") for i in range(copies)]
    mesh = diagnostics.inspection_mesh(sheets, 64)
    values = diagnostics.inspect("CUSP", mesh, distance=0.2)
    rgba, scale = scales.colour("oi_cusp", values["oi_cusp"])
    obj = inspection.write_named("bench cusp map", mesh, dict(values, oi_color=rgba), scale)
    times = []
    for distance in np.linspace(0.2, 1.5, STEPS):
        start = time.perf_counter()
        inspection.follow_distance(bpy.context.scene, distance)
        times.append(time.perf_counter() - start)
    vertices = len(obj.data.vertices)
    data = obj.data
    bpy.data.objects.remove(obj)
    bpy.data.meshes.remove(data)
    return vertices, float(np.median(times)), float(np.max(times))


def welded_teapot(bpy, patches, resolution):
    """(vertices, walled edges, operator seconds, slider step median and worst) of the teapot's
    32 patch objects previewed as one shell."""
    from offset_inspector.bridge import entity_objects, shell_objects
    from offset_inspector.bridge.render import clear_scene
    clear_scene()
    objects = entity_objects.create([(p, entity_objects.builder(p)) for p in patches])
    entity_objects.select_only(bpy.context, objects)
    settings = bpy.context.scene.offset_inspector
    settings.shell_follows_distance = False
    settings.shell_thickness = 0.02
    start = time.perf_counter()
    bpy.ops.offset_inspector.shell_preview(resolution=resolution)
    run = time.perf_counter() - start
    (shell,) = shell_objects.scene_shells(bpy.context.scene)
    walls = int(np.count_nonzero(shell_objects._cache[shell.name][0].layer == 2))
    times = []
    for thickness in np.linspace(0.02, 0.3, STEPS):  # cusps grow at the spout and handle
        start = time.perf_counter()
        settings.shell_thickness = thickness
        times.append(time.perf_counter() - start)
    vertices = len(shell.data.vertices)
    clear_scene()
    return vertices, walls, run, float(np.median(times)), float(np.max(times))


def teapot_main(bpy):
    from offset_inspector import registration
    from offset_inspector.core.formats import bpt
    from offset_inspector.core.inspection import shell as core_shell
    path = teapot_file()
    if path is None:
        print("welded teapot: skipped (teapot.bpt not found)")
        return
    patches = bpt.read(path)
    separate = sum(2 * core_shell.build([p], 0.02).count for p in patches)
    registration.register()
    try:
        for resolution in (core_shell.RESOLUTION, 40):
            vertices, walls, run, step, worst = welded_teapot(bpy, patches, resolution)
            start = time.perf_counter()
            core_shell.build(patches, 0.02, resolution)
            engine = time.perf_counter() - start
            line = (f"welded teapot (32 objects -> 1 shell, resolution {resolution}): "
                    f"{vertices:,} vertices, {walls} boundary edges walled; operator "
                    f"{run:.2f} s (engine build {engine:.2f} s); slider step "
                    f"{1000 * step:.1f} ms median, {1000 * worst:.1f} ms worst of {STEPS}")
            if resolution == core_shell.RESOLUTION:
                line += f"; 32 separate shells would have {separate:,} vertices"
            print(line)
    finally:
        registration.unregister()


def main():
    import bpy
    for resolution, label in ((25, "main"), (78, "1M")):
        vertices, build, engine, step, worst = run_size(bpy, resolution)
        line = (f"shell of {vertices:,} vertices: slider step {1000 * step:.1f} ms median, "
                f"{1000 * worst:.1f} ms worst of {STEPS} (engine move + cusps "
                f"{1000 * engine:.1f} ms, Blender update the rest); build {build:.2f} s")
        if label == "main":
            line += f"; target {1000 * TARGET_SECONDS:.0f} ms, ratio {step / TARGET_SECONDS:.2f}"
        print(line)
    vertices, step, worst = cusp_map_steps(bpy, 3)
    print(f"cusp map of {vertices:,} vertices following the distance slider: step "
          f"{1000 * step:.1f} ms median, {1000 * worst:.1f} ms worst of {STEPS}; target "
          f"{1000 * TARGET_SECONDS:.0f} ms, ratio {step / TARGET_SECONDS:.2f}")
    teapot_main(bpy)


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import run
    run.load_package()
    main()
