"""Bastl et al. Example 3 end to end: the graph of f = 1/2 cos(4/5 u pi) cos(3/5 v pi) on
[-1.5, 1.5]^2, its C1 quadratic spline approximation on the 3 x 3 criss-cross grid (Eq. 41: 36
triangles, 24 unknowns), the max distance error (paper: 2.1 % of the bounding box), and the 36
exact offsets once core/exact_offset.py is there. Best of several runs."""
import importlib
import time

import numpy as np

from offset_inspector.core import quadratic_spline as qs

PAPER_ERROR = 0.021
DISTANCE = 0.1  # offset distance for the end-to-end run (bounding-box diameter 4.36)


def best_seconds(fn, repeat):
    best, result = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def exact_offset_module():
    try:
        return importlib.import_module("offset_inspector.core.exact_offset")
    except ModuleNotFoundError:
        return None


def main():
    surface = qs.example3_surface()
    seconds, patches = best_seconds(lambda: qs.approximate(surface, (3, 3)), 5)
    space = qs.CrissCrossSpline((3, 3), surface.domain)

    def least_squares():
        u, v = space.quadrature_points()
        return space.fit(u, v, surface.evaluate(u, v))

    fit_seconds, _ = best_seconds(least_squares, 5)
    relative = max(p.meta["max_error"] for p in patches) / qs.bounding_box_diameter(surface)
    print(f"Example 3 approximation (3x3 grid, {len(patches)} triangles, dimension "
          f"{space.dimension}): {seconds * 1e3:.1f} ms "
          f"(least squares alone {fit_seconds * 1e3:.1f} ms, the rest is the error measurement)")
    print(f"max distance error: {100 * relative:.2f} % of the bounding-box diameter "
          f"(paper {100 * PAPER_ERROR:.1f} %, ratio {relative / PAPER_ERROR:.2f})")
    exact = exact_offset_module()
    if exact is None:
        print("exact offsets: core/exact_offset.py not there yet")
        return
    offset_seconds, offsets = best_seconds(
        lambda: [piece for p in patches for piece in exact.offset_patch(p, DISTANCE)], 2)
    print(f"36 exact offsets at d = {DISTANCE}: {offset_seconds:.2f} s "
          f"({offset_seconds / len(patches) * 1e3:.1f} ms per triangle, {len(offsets)} pieces)")
    print(f"Example 3 end to end: {seconds + offset_seconds:.2f} s")
