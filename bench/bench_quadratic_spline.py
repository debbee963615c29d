"""Bastl et al. Example 3 end to end: the graph of f = 1/2 cos(4/5 u pi) cos(3/5 v pi) on
[-1.5, 1.5]^2, its C1 quadratic spline approximation on the 3 x 3 criss-cross grid (Eq. 41: 36
triangles, 24 unknowns), the max distance error (paper: 2.1 % of the bounding box), and the 36
exact offsets. Then the grid a tolerance asks for (quadratic_spline.adaptive_grid: the spline's
exact offset within the tolerance of the surface's) on the sphere and torus at the default
tolerance, 1e-3 of the diagonal. Best of several runs."""
import time

import numpy as np

from offset_inspector.core.methods.bastl import exact_offset, quadratic_spline as qs
from offset_inspector.core.models import primitives
from offset_inspector.core.splines import bspline

PAPER_ERROR = 0.021
DISTANCE = 0.1  # offset distance for the end-to-end run (bounding-box diameter 4.36)


def best_seconds(fn, repeat):
    best, result = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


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
    offset_seconds, offsets = best_seconds(
        lambda: [piece for p in patches for piece in exact_offset.offset_patch(p, DISTANCE)], 2)
    print(f"36 exact offsets at d = {DISTANCE}: {offset_seconds:.2f} s "
          f"({offset_seconds / len(patches) * 1e3:.1f} ms per triangle, {len(offsets)} pieces)")
    print(f"Example 3 end to end: {seconds + offset_seconds:.2f} s")
    measuring = []   # the pieces' sampled measure (exact_offset.measure_pieces), timed apart
    measure = exact_offset.measure_pieces

    def timed_measure(*args, **kwargs):
        start = time.process_time()
        try:
            return measure(*args, **kwargs)
        finally:
            measuring.append(time.process_time() - start)
    exact_offset.measure_pieces = timed_measure
    try:
        cpu = time.process_time()
        results = exact_offset.offset_entities([surface], DISTANCE, grid=(3, 3))
        cpu = time.process_time() - cpu
    finally:
        exact_offset.measure_pieces = measure
    pieces = [r for r in results if r.meta.get("role") == "offset"]
    moved = {p.meta["source_patch"] for p in pieces if p.meta.get("congruent_to")}
    print(f"Example 3 as the exact method runs it (offset_entities, grid 3 x 3: the fit, the "
          f"offsets, {len(moved)} of 36 triangles moved copies of congruent ones (the half "
          f"turn about the z axis), the sampled distance of {len(pieces)} pieces from the "
          f"surface's offset): {cpu:.2f} s CPU, of which the fit and the offsets "
          f"{cpu - sum(measuring):.2f} s (target 0.5 s) and the measure {sum(measuring):.2f} s")

    adaptive_grids()


# Before the adaptive grid (issue 15): the default grid only, 0.164 from the torus unflagged.
SHAPES = (("sphere r 2, d 0.5", lambda: primitives.sphere(2.0), 0.5),
          ("torus 2 / 0.5, d 0.1", lambda: primitives.torus(), 0.1))


def adaptive_grids():
    for label, make, distance in SHAPES:
        surface = make()
        tolerance = bspline.default_tolerance(surface)
        default = qs.approximate(surface, distance=distance)
        seconds, triangles = best_seconds(
            lambda: qs.approximate(surface, tolerance=tolerance, distance=distance), 1)
        print(f"{label}, tolerance {tolerance:.4f} (1e-3 of the diagonal): default grid "
              f"{default[0].meta['grid']} offset deviation "
              f"{max(t.meta['offset_deviation'] for t in default):.4f}; the tolerance's grid "
              f"{triangles[0].meta['grid']} ({len(triangles)} triangles) offset deviation "
              f"{max(t.meta['offset_deviation'] for t in triangles):.4f} (sampled, nearest "
              f"points both ways), found in {seconds:.2f} s")
