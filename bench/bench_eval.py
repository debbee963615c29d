"""Evaluation speed of the engine: points + first derivatives + unit normals of a bicubic
12x12 surface, on a 200x200 grid (target 10M points/s) and at 1M scattered (u, v) (target
1M points/s). Best of several runs, so a busy machine does not hide what the code can do."""
import time

import numpy as np

from offset_inspector.core.splines import differential
from offset_inspector.core.splines.bspline import BSplineSurface

GRID_TARGET = 10e6
SCATTER_TARGET = 1e6


def bumpy_sheet(n=12, seed=0):
    rng = np.random.default_rng(seed)
    inner = np.linspace(0, 1, n - 2)[1:-1]
    knots = np.r_[np.zeros(4), inner, np.ones(4)]
    x, y = np.meshgrid(np.linspace(0, 100, n), np.linspace(0, 100, n), indexing="ij")
    z = 8 * rng.standard_normal((n, n))
    return BSplineSurface((3, 3), (knots, knots), np.stack([x, y, z], axis=-1), name="sheet")


def best_seconds(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def points_derivatives_normals(surface, u, v, grid):
    ders = surface.derivatives(u, v, 1, grid)
    normals, _ = differential.unit_normals(ders)
    return ders[0, 0], ders[1, 0], ders[0, 1], normals


def main():
    sheet = bumpy_sheet()
    g = np.linspace(0, 1, 200)
    grid_s = best_seconds(lambda: points_derivatives_normals(sheet, g, g, True), 30)
    rate = g.size ** 2 / grid_s
    print(f"grid 200x200, bicubic 12x12, points+S_u+S_v+normals: {grid_s * 1e3:.2f} ms, "
          f"{rate / 1e6:.1f} M points/s ({rate / GRID_TARGET:.2f}x the 10 M/s target)")
    rng = np.random.default_rng(1)
    u, v = rng.uniform(0, 1, (2, 1_000_000))
    scat_s = best_seconds(lambda: points_derivatives_normals(sheet, u, v, False), 3)
    rate = u.size / scat_s
    print(f"1M scattered (u, v), same surface and outputs: {scat_s:.3f} s, "
          f"{rate / 1e6:.2f} M points/s ({rate / SCATTER_TARGET:.2f}x the 1 M/s target)")
