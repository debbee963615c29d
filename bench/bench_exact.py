"""Exact rational offsets of quadratic triangular patches (Bastl et al., Algorithms 1-3): time
per patch for the paper's Example 1 (triangular Gauss image, degree 10), Example 2 (biangle,
degree 8) and a random non-developable patch; the pieces, the largest offset error measured
at trimmed sample points, and how much of the covering spherical patch the Gauss image fills.
Best of several runs."""
import time

import numpy as np

from offset_inspector.core import exact_offset as eo
from offset_inspector.core.triangular import TriangularBezier

REPEAT = 3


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


def max_error(patch, pieces, distance, steps=60):
    """Largest |c(s, t) - (a + d N)(u_b, v_b)| over trimmed lattice points, relative to size."""
    i, j = np.indices((steps + 1, steps + 1))
    keep = i + j <= steps
    s, t = i[keep] / steps, j[keep] / steps
    worst = 0.0
    for piece in pieces:
        inside = piece.inside(s, t)
        u, v = eo.base_parameters(piece, s[inside], t[inside])
        normals, _ = patch.normals(u, v)
        exact = patch.evaluate(u, v) + distance * normals
        worst = max(worst, float(np.max(np.linalg.norm(
            piece.evaluate(s[inside], t[inside]) - exact, axis=1), initial=0.0)))
    return worst / np.linalg.norm(np.ptp(patch.points, axis=0))


def box_cover_ratio(piece):
    """The Gauss image's share of a loose cover for comparison: the triangle of area twice the
    bounding box of the projected image (base on the box's lower side, apex above it)."""
    cover = piece.meta["cover"]
    if cover["kind"] != "triangle":
        return None
    bn, _ = eo.sphere_numerators(cover)
    cones = [None if c is None else (c[0], np.array(c[1])) for c in piece.meta["cones"]]
    trims = eo._full_trims(cover, cones)
    ours = eo._cover_ratio(cover, trims)
    # the projected image: the cover's points inside the trim
    s, t = eo._lattice(200)
    inside = np.all([g.values(s, t) >= 0 for g in trims], axis=0)
    v = np.array(cover["vertices"])
    xi = s[inside, None] * v[0] + t[inside, None] * v[1] + (1 - s - t)[inside, None] * v[2]
    (x0, y0), (x1, y1) = xi.min(axis=0), xi.max(axis=0)
    w, h = x1 - x0, y1 - y0
    box = dict(cover, vertices=[[x0 - w / 2, y0], [x1 + w / 2, y0], [(x0 + x1) / 2, y1 + h]])
    return ours, eo._cover_ratio(box, eo._full_trims(box, cones))


def main():
    distance = 0.25
    for patch in (example1(), example2(), random_patch()):
        best = np.inf
        for _ in range(REPEAT):
            start = time.perf_counter()
            pieces = eo.offset_patch(patch, distance)
            best = min(best, time.perf_counter() - start)
        ratios = sorted({round(p.meta["cover_ratio"], 3) for p in pieces})
        flags = sum(bool(p.meta.get("flags")) for p in pieces)
        print(f"{patch.name}: {best * 1e3:.0f} ms per patch, {len(pieces)} piece(s) of degree "
              f"{pieces[0].degree}, gauss image {pieces[0].meta['gauss_image']}, Gauss image / "
              f"covering patch area {ratios}, max relative offset error "
              f"{max_error(patch, pieces, distance):.1e}, flagged pieces {flags}")
        compared = box_cover_ratio(pieces[0])
        if compared:
            print(f"  Gauss image / cover area: minimal triangle {compared[0]:.3f}, "
                  f"triangle around the bounding box {compared[1]:.3f}")


if __name__ == "__main__":
    from run import load_package  # noqa: E402 (bench/run.py's loader)
    load_package()
    main()
