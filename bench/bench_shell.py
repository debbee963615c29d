"""Live shell preview: the time of one thickness slider step for a shell of about 100k vertices
(the engine moving the offset vertices and repainting the cusps, then the Blender mesh update
through the operator's own update path); the issue asks for under 50 ms."""
import time

import numpy as np

TARGET_SECONDS = 0.050
STEPS = 20


def bumpy_sheet():
    """A bicubic 12 x 12 sheet with bumps (cusps appear on its concave side for larger d)."""
    from offset_inspector.core.bspline import BSplineSurface
    from offset_inspector.core.models import uniform_clamped_knots
    s, t = np.meshgrid(np.linspace(0, 10, 12), np.linspace(0, 10, 12), indexing="ij")
    z = 0.8 * np.sin(1.3 * s) * np.cos(0.9 * t)
    knots = uniform_clamped_knots(12)
    return BSplineSurface((3, 3), (knots, knots), np.stack([s, t, z], axis=-1))


def step_times(scene, shell_preview, thicknesses):
    times = []
    for thickness in thicknesses:
        start = time.perf_counter()
        shell_preview.update_shells(scene, thickness)
        times.append(time.perf_counter() - start)
    return np.array(times)


def engine_times(shell, thicknesses, shell_preview):
    buffer = shell.vertices()
    times = []
    for thickness in thicknesses:
        start = time.perf_counter()
        shell.move(thickness, out=buffer)
        shell_preview.point_attributes(shell, thickness)
        times.append(time.perf_counter() - start)
    return np.array(times)


def run_size(bpy, resolution):
    from offset_inspector.core import shell as core_shell
    from offset_inspector.operators import shell_preview
    surface = bumpy_sheet()
    start = time.perf_counter()
    shell = core_shell.build([surface], 0.2, resolution)
    build = time.perf_counter() - start
    obj = shell_preview.write_shell("bench shell", shell, 0.2)
    obj[shell_preview.SOURCE_KEY] = "bench source"
    thicknesses = np.linspace(0.2, 1.5, STEPS)  # one slider drag, cusps growing
    engine = engine_times(shell, thicknesses, shell_preview)
    steps = step_times(bpy.context.scene, shell_preview, thicknesses)
    vertices = len(obj.data.vertices)
    mesh = obj.data
    bpy.data.objects.remove(obj)
    bpy.data.meshes.remove(mesh)
    return vertices, build, float(np.median(engine)), float(np.median(steps)), float(steps.max())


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


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import run
    run.load_package()
    main()
