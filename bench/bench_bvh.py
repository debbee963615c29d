"""The triangle tree's nearest-point query (core.geometry.bvh, issue 13's distance to the base)
against brute force: 100k points to a 20k-triangle mesh (a bumpy sphere of radius 1 on a
101 x 101 grid), the points within 0.1 of it (offset-like: S + d N of a small d) and farther
out (0.3 to 2 from the centre). Brute force (every triangle's closest point, chunked) is timed
on BRUTE_POINTS points and scaled to all of them; both give the same distances."""
import time

import numpy as np

POINTS = 100_000
BRUTE_POINTS = 400
SIDE = 101  # 2 (SIDE - 1)^2 = 20,000 triangles


def bumpy_sphere(side):
    """Vertices and triangles of r = 1 + 0.05 sin(5 theta) cos(4 phi) on a side x side grid."""
    theta, phi = np.meshgrid(np.linspace(0, np.pi, side), np.linspace(0, 2 * np.pi, side),
                             indexing="ij")
    radius = 1 + 0.05 * np.sin(5 * theta) * np.cos(4 * phi)
    vertices = (radius[..., None] * np.stack([np.sin(theta) * np.cos(phi),
                                              np.sin(theta) * np.sin(phi), np.cos(theta)],
                                             axis=-1)).reshape(-1, 3)
    index = np.arange(side * side).reshape(side, side)
    quads = np.stack([index[:-1, :-1], index[1:, :-1], index[1:, 1:], index[:-1, 1:]],
                     axis=-1).reshape(-1, 4)
    return vertices, np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])


def brute_force(vertices, triangles, points):
    from offset_inspector.core.geometry import bvh
    corners = vertices[triangles]
    out = np.empty(len(points))
    for i, point in enumerate(points):
        here = np.broadcast_to(point, (len(triangles), 3))
        closest, _ = bvh.closest_points(here, corners[:, 0], corners[:, 1], corners[:, 2])
        out[i] = np.sqrt(np.min(np.sum((closest - here) ** 2, axis=1)))
    return out


def main():
    from offset_inspector.core.geometry import bvh
    rng = np.random.default_rng(7)
    vertices, triangles = bumpy_sphere(SIDE)
    start = time.perf_counter()
    tree = bvh.TriangleTree(vertices, triangles)
    build = time.perf_counter() - start
    print(f"TriangleTree of {len(triangles):,} triangles: built in {build:.3f} s "
          f"(depth {tree.depth})")
    directions = rng.normal(size=(POINTS, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    for label, radii in (("within 0.1 of the mesh", 1 + rng.uniform(-0.1, 0.1, POINTS)),
                         ("0.3 to 2 from the centre", rng.uniform(0.3, 2.0, POINTS))):
        points = directions * radii[:, None]
        start = time.perf_counter()
        found = tree.nearest(points)
        seconds = time.perf_counter() - start
        start = time.perf_counter()
        brute = brute_force(vertices, triangles, points[:BRUTE_POINTS])
        brute_seconds = (time.perf_counter() - start) * POINTS / BRUTE_POINTS
        agree = float(np.max(np.abs(brute - found.distance[:BRUTE_POINTS])))
        print(f"nearest of {POINTS:,} points {label}: tree {seconds:.2f} s, brute force "
              f"{brute_seconds:.0f} s (scaled from {BRUTE_POINTS}), {brute_seconds / seconds:.0f}x;"
              f" largest difference {agree:.1e}")


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import run
    run.load_package()
    main()
