"""Exact rational offsets of quadratic triangular patches (Bastl et al., Algorithms 1-3): time
per patch for the paper's Example 1 (triangular Gauss image, degree 10), Example 2 (biangle,
degree 8) and a random non-developable patch; the pieces, the largest offset error measured
at trimmed sample points, and how much of the covering spherical patch the Gauss image fills.
Best of several runs. Then whole surfaces through their C1 quadratic splines (Section 5,
quadratic_spline.approximate, default grid) at d = 0.1: Blender's NURBS sphere and torus (the
control nets of Blender 5.0's "Nurbs Sphere" scaled to radius 2 and "Nurbs Torus", built here
without Blender's float32 rounding) and the engine's primitives.sphere() and torus(), which
are other parameterisations of those shapes (clamped knots, 9 points around: their splines
have other triangles). Printed beside the figures before issue 15's work ("before")."""
import time

import numpy as np

from offset_inspector.core.methods.bastl import exact_offset as eo
from offset_inspector.core.methods.bastl.bernstein import _lattice
from offset_inspector.core.methods.bastl.cover import Cover
from offset_inspector.core.methods.bastl.pieces import _cover_ratio, _full_trims, base_parameters
from offset_inspector.core.methods.bastl import quadratic_spline
from offset_inspector.core.models import primitives
from offset_inspector.core.splines.bspline import BSplineSurface
from offset_inspector.core.splines.triangular import TriangularBezier

REPEAT = 3
SURFACE_DISTANCE = 0.1
# measured before issue 15 (one run, ms per patch / seconds and triangles for a whole surface;
# the surfaces as exported from Blender, float32 coordinates)
BEFORE = {"example1": "114 ms", "example2": "145 ms", "random": "77 ms",
          "Blender sphere": "27-30 s (48 triangles, 242 pieces)",
          "Blender torus": "90-98 s (64 triangles, 398 pieces, 6 triangles flagged)"}

# Blender's NURBS circle: the square's 8 points with weights 1, sqrt(1/2), cyclic (the first two
# repeated), and its knot vector for order 3, endpoint + bezier, 10 points
_H = np.sqrt(0.5)
# issue 15's targets ("Fast") and the figures measured before this work at the tolerance's
# grid (CPU seconds; 1e-3 of the diagonal; Blender's surfaces as exported, float32)
TARGETS = {"example1": "5 ms", "example2": "5 ms", "Blender sphere": "5 s",
           "Blender torus": "5 s"}
BEFORE_TOLERANCE = {
    "Blender sphere": "52-62 s CPU (10 x 24, 960 triangles, 1152 pieces, 0 flagged, max_error "
                      "0.0062) at this session's start; ~200 s before that",
    "Blender torus": "86-92 s CPU (16 x 20, 1280 triangles, 1640 pieces, 0 flagged, max_error "
                     "0.00186) at this session's start; did not finish in an hour before that"}
TOLERANCE_DISTANCE = {"Blender sphere": 0.5, "Blender torus": 0.1}

BLENDER_SQUARE = np.array([[-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0], [1, 1], [0, 1],
                           [-1, 1], [-1, 0], [-1, -1]], float)
BLENDER_SQUARE_WEIGHTS = np.array([1, _H, 1, _H, 1, _H, 1, _H, 1, _H])
BLENDER_CYCLIC_KNOTS = [0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6]


def example1():
    return TriangularBezier.canonical(2, [[1, 0, 0], [1 / 2, 2 / 5, 1 / 5], [0, 1, 0],
                                          [9 / 10, 1 / 5, 7 / 10], [5 / 6, 1, -7 / 15],
                                          [1, 1, -1 / 5]], name="example1")


def example2():
    return TriangularBezier.canonical(2, [[1, 1, 0], [0.5, 0.5, 0], [0, 1, 1], [0.5, 0, 0],
                                          [0, 0.5, 0], [0, 0, 0]], name="example2")


def random_patch(seed=7):
    rng = np.random.default_rng(seed)
    points = np.array([[1, 0, 0], [0.5, 0.5, 0], [0, 1, 0], [0.5, 0, 0], [0, 0.5, 0],
                       [0, 0, 0]], float)
    points[:, 2] += rng.normal(scale=0.3, size=6)
    return TriangularBezier.canonical(2, points, name="random")


def blender_revolved(radial, height, weights, knots, name):
    """Blender's surfaces of revolution: P_ij = (r_i C_j, z_i), C_j the cyclic square circle,
    weights w_i w_j."""
    radial, height = np.asarray(radial, float), np.asarray(height, float)
    points = np.empty((len(radial), len(BLENDER_SQUARE), 3))
    points[..., :2] = radial[:, None, None] * BLENDER_SQUARE[None]
    points[..., 2] = height[:, None]
    return BSplineSurface((2, 2), (knots, BLENDER_CYCLIC_KNOTS), points,
                          np.outer(weights, BLENDER_SQUARE_WEIGHTS), name=name)


def blender_sphere(radius=2.0):
    """Blender's "Nurbs Sphere" (scaled to `radius`): the half circle (5 points, knots
    0 0 0 1 1 2 2 2) from the south pole revolved by the cyclic square circle (8 x 13 knots)."""
    return blender_revolved(radius * np.array([0, 1, 1, 1, 0]),
                            radius * np.array([-1, -1, 0, 1, 1]), [1, _H, 1, _H, 1],
                            [0, 0, 0, 1, 1, 2, 2, 2], "Blender sphere")


def blender_torus(major=0.75, minor=0.25):
    """Blender's "Nurbs Torus": the cyclic square circle as the tube's profile about the
    radius `major`, revolved by the cyclic square circle (13 x 13 knots)."""
    tube = BLENDER_SQUARE[[2, 3, 4, 5, 6, 7, 8, 1, 2, 3]]   # from (0, -1) on, cyclic
    return blender_revolved(major + minor * tube[:, 0], minor * tube[:, 1],
                            BLENDER_SQUARE_WEIGHTS, BLENDER_CYCLIC_KNOTS, "Blender torus")


def whole_surface(surface):
    """Seconds, triangles, pieces and flagged triangles of the exact offset of a surface's
    quadratic spline (offset_patch on each triangle; the spline's own fit not counted)."""
    triangles = quadratic_spline.approximate(surface)
    start = time.perf_counter()
    results = [eo.offset_patch(triangle, SURFACE_DISTANCE) for triangle in triangles]
    seconds = time.perf_counter() - start
    flagged = sum(any(p.meta.get("flags") for p in pieces) for pieces in results)
    return seconds, len(triangles), sum(len(pieces) for pieces in results), flagged


def tolerance_grid(surface, distance):
    """The `exact` method end to end at the default tolerance (1e-3 of the bounding-box
    diagonal) given as the tolerance, so that it chooses the grid (adaptive_grid): CPU
    seconds, grid, triangles, pieces, flagged pieces, max_error (measured against the
    surface's own offset, measure_pieces)."""
    from offset_inspector.core.splines.bspline import default_tolerance
    tolerance = default_tolerance(surface)
    start, wall = time.process_time(), time.perf_counter()
    results = eo.offset_entities([surface], distance, tolerance=tolerance)
    seconds, wall = time.process_time() - start, time.perf_counter() - wall
    triangles = [r for r in results if r.meta.get("role") == "approximation"]
    pieces = [r for r in results if r.meta.get("role") == "offset"]
    moved = {p.meta["source_patch"] for p in pieces if p.meta.get("congruent_to")}
    return {"seconds": seconds, "wall": wall, "grid": triangles[0].meta["grid"],
            "triangles": len(triangles), "moved": len(moved),
            "pieces": len(pieces), "flagged": sum(bool(p.meta.get("flags")) for p in pieces),
            "max_error": max(p.meta["max_error"] for p in pieces), "tolerance": tolerance}


def max_error(patch, pieces, distance, steps=60):
    """Largest |c(s, t) - (a + d N)(u_b, v_b)| over trimmed lattice points, relative to size."""
    i, j = np.indices((steps + 1, steps + 1))
    keep = i + j <= steps
    s, t = i[keep] / steps, j[keep] / steps
    worst = 0.0
    for piece in pieces:
        inside = piece.inside(s, t)
        u, v = base_parameters(piece, s[inside], t[inside])
        normals, _ = patch.normals(u, v)
        exact = patch.evaluate(u, v) + distance * normals
        worst = max(worst, float(np.max(np.linalg.norm(
            piece.evaluate(s[inside], t[inside]) - exact, axis=1), initial=0.0)))
    return worst / np.linalg.norm(np.ptp(patch.points, axis=0))


def box_cover_ratio(piece):
    """The Gauss image's share of a loose cover for comparison: the triangle of area twice the
    bounding box of the projected image (base on the box's lower side, apex above it)."""
    cover = Cover.from_meta(piece.meta["cover"])
    if cover.kind != "triangle":
        return None
    cones = [None if c is None else (c[0], np.array(c[1])) for c in piece.meta["cones"]]
    trims = _full_trims(cover, cones)
    ours = _cover_ratio(cover, trims)
    # the projected image: the cover's points inside the trim
    s, t = _lattice(200)
    inside = np.all([g.values(s, t) >= 0 for g in trims], axis=0)
    v = np.asarray(cover.vertices, float)
    xi = s[inside, None] * v[0] + t[inside, None] * v[1] + (1 - s - t)[inside, None] * v[2]
    (x0, y0), (x1, y1) = xi.min(axis=0), xi.max(axis=0)
    w, h = x1 - x0, y1 - y0
    box = Cover.from_meta(dict(cover.to_meta(), vertices=[[x0 - w / 2, y0], [x1 + w / 2, y0],
                                                          [(x0 + x1) / 2, y1 + h]]))
    return ours, _cover_ratio(box, _full_trims(box, cones))


def main():
    distance = 0.25
    for patch in (example1(), example2(), random_patch()):
        best = cpu = np.inf
        for _ in range(REPEAT):
            start, started = time.perf_counter(), time.process_time()
            pieces = eo.offset_patch(patch, distance)
            best = min(best, time.perf_counter() - start)
            cpu = min(cpu, time.process_time() - started)
        ratios = sorted({round(p.meta["cover_ratio"], 3) for p in pieces})
        flags = sum(bool(p.meta.get("flags")) for p in pieces)
        print(f"{patch.name}: {best * 1e3:.1f} ms per patch ({cpu * 1e3:.1f} ms CPU; target "
              f"{TARGETS.get(patch.name, '-')}, before {BEFORE[patch.name]}), "
              f"{len(pieces)} piece(s) of degree "
              f"{pieces[0].degree}, gauss image {pieces[0].meta['gauss_image']}, Gauss image / "
              f"covering patch area {ratios}, max relative offset error "
              f"{max_error(patch, pieces, distance):.1e}, flagged pieces {flags}")
        compared = box_cover_ratio(pieces[0])
        if compared:
            print(f"  Gauss image / cover area: minimal triangle {compared[0]:.3f}, "
                  f"triangle around the bounding box {compared[1]:.3f}")
    for surface in (blender_sphere(), blender_torus(), primitives.sphere(2.0),
                    primitives.torus(0.75, 0.25)):
        seconds, triangles, pieces, flagged = whole_surface(surface)
        before = BEFORE.get(surface.name)
        print(f"{surface.name} (d = {SURFACE_DISTANCE}): {seconds:.1f} s for {triangles} "
              f"triangles ({seconds / triangles * 1e3:.0f} ms each), {pieces} pieces, "
              f"{flagged} triangle(s) flagged" + (f" (before {before})" if before else
                                                  " (engine primitive)"))
    for surface in (blender_sphere(), blender_torus()):
        distance = TOLERANCE_DISTANCE[surface.name]
        r = tolerance_grid(surface, distance)
        print(f"{surface.name} (d = {distance}) at the tolerance {r['tolerance']:.4f}'s grid "
              f"{r['grid'][0]} x {r['grid'][1]}: {r['seconds']:.1f} s CPU end to end "
              f"({r['wall']:.1f} s wall; target {TARGETS[surface.name]}), {r['triangles']} "
              f"triangles ({r['moved']} offset as moved copies of congruent ones), "
              f"{r['pieces']} pieces, "
              f"{r['flagged']} flagged, max_error {r['max_error']:.4f} "
              f"(before {BEFORE_TOLERANCE[surface.name]})")


if __name__ == "__main__":
    from run import load_package  # noqa: E402 (bench/run.py's loader)
    load_package()
    main()
