"""Mesh writing speed: 1M vertices (a 1000 x 1000 grid of quads) with exact normals and one
float attribute into a Blender mesh; the issue asks for under 1.5 s."""
import time

import numpy as np

TARGET_SECONDS = 1.5
SIDE = 1000
REPEATS = 3


def bumpy_grid(side):
    """Vertices, quads and exact unit normals of z = 0.1 sin(6x) cos(5y) on [0, 1]^2."""
    x, y = np.meshgrid(np.linspace(0, 1, side), np.linspace(0, 1, side), indexing="ij")
    z = 0.1 * np.sin(6 * x) * np.cos(5 * y)
    normals = np.stack([-0.6 * np.cos(6 * x) * np.cos(5 * y), 0.5 * np.sin(6 * x) * np.sin(5 * y),
                        np.ones_like(z)], axis=-1).reshape(-1, 3)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    index = np.arange(side * side).reshape(side, side)
    quads = np.stack([index[:-1, :-1], index[1:, :-1], index[1:, 1:], index[:-1, 1:]],
                     axis=-1).reshape(-1, 4)
    return np.stack([x, y, z], axis=-1).reshape(-1, 3), quads, normals


def main():
    import bpy
    from offset_inspector.bridge import mesh_write

    vertices, quads, normals = bumpy_grid(SIDE)
    attributes = {"oi_gauss": vertices[:, 2]}
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        obj = mesh_write.write_mesh("bench_grid", vertices, quads, normals, attributes)
        times.append(time.perf_counter() - start)
        mesh = obj.data
        bpy.data.objects.remove(obj)
        bpy.data.meshes.remove(mesh)
    best = min(times)
    print(f"write_mesh {len(vertices):,} vertices, {len(quads):,} quads, normals + 1 float "
          f"attribute: {best:.3f} s (best of {REPEATS}; target {TARGET_SECONDS} s, "
          f"ratio {best / TARGET_SECONDS:.2f})")
    start = time.perf_counter()
    obj = mesh_write.write_mesh("bench_grid", vertices, quads, normals, attributes)
    build = time.perf_counter() - start
    start = time.perf_counter()
    mesh_write.replace_geometry(obj, vertices + 0.01 * normals, normals=normals,
                                point_attributes=attributes)
    print(f"replace_geometry, same topology (live preview): {time.perf_counter() - start:.3f} s"
          f" (first build {build:.3f} s)")


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import run
    run.load_package()
    main()
