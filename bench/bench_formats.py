"""CAD file import speed (issue 12): pyiges's impeller (examples/impeller.igs, 4 MB, 277
trimmed surfaces: 247 B-spline ones, 30 of revolution) read into engine entities by
core.formats.iges (target: under 2 s), with pyiges's own parse of the file shown apart, and
into Blender objects by File > Import (the registered offset_inspector.import_cad operator in
bpy: the read, the scaling to the scene's units and the objects; beside the engine's figure);
and the teapot through a .3dm written by rhino3dm, read by core.formats.rhino. Best of several
runs, so a busy machine does not hide what the code can do."""
import tempfile
import time

import numpy as np

from offset_inspector.core.formats import bpt
from offset_inspector.core.formats import iges, rhino

from shared_data import teapot_file

IMPELLER_TARGET = 2.0  # seconds, file -> engine entities


def best_seconds(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def teapot_3dm(folder):
    import rhino3dm as r
    model = r.File3dm()
    for patch in bpt.read(teapot_file()):
        (nu, nv), (p, q) = patch.shape, patch.degree
        s = r.NurbsSurface.Create(3, False, p + 1, q + 1, nu, nv)
        for axis, knots in enumerate(patch.knots):
            target = s.KnotsU if axis == 0 else s.KnotsV
            for i, value in enumerate(knots[1:-1]):
                target[i] = float(value)
        for i in range(nu):
            for j in range(nv):
                s.Points[i, j] = r.Point4d(*patch.points[i, j], 1.0)
        model.Objects.AddSurface(s)
    path = f"{folder}/teapot.3dm"
    model.Write(path, 8)
    return path


def clear_scene(bpy):
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for collection in (bpy.data.meshes, bpy.data.curves):
        for data in list(collection):
            collection.remove(data)


def blender_import_seconds(path, repeat):
    """(best seconds, objects made) of File > Import of the file in bpy, on an empty scene each
    time; None without bpy."""
    try:
        import bpy
    except ImportError:
        return None
    from offset_inspector import registration
    registration.register()
    try:
        def run():
            clear_scene(bpy)
            assert bpy.ops.offset_inspector.import_cad(filepath=str(path)) == {'FINISHED'}
            return len(bpy.context.selected_objects)
        return best_seconds(run, repeat)
    finally:
        clear_scene(bpy)
        registration.unregister()


def main():
    import pyiges
    from pyiges import examples
    parse_s, _ = best_seconds(lambda: pyiges.read(examples.impeller), 3)
    read_s, (entities, report) = best_seconds(lambda: iges.read(examples.impeller), 5)
    loops = sum(len(e.trims) for e in entities)
    print(f"impeller.igs -> {len(entities)} surfaces, {loops} trimming loops: {read_s:.2f} s "
          f"({read_s / IMPELLER_TARGET:.2f}x the {IMPELLER_TARGET:g} s target; pyiges's parse "
          f"alone {parse_s:.2f} s); {len(report)} report lines")
    blender = blender_import_seconds(examples.impeller, 3)
    if blender is None:
        print("impeller.igs -> Blender objects: skipped (no bpy)")
    else:
        blender_s, objects = blender
        print(f"impeller.igs -> {objects} Blender objects by File > Import: {blender_s:.2f} s "
              f"(the engine's read above {read_s:.2f} s of it)")
    with tempfile.TemporaryDirectory() as folder:
        path = teapot_3dm(folder)
        teapot_s, (patches, _) = best_seconds(lambda: rhino.read(path), 5)
    print(f"teapot.3dm (written by rhino3dm) -> {len(patches)} surfaces: {teapot_s * 1e3:.1f} ms")
