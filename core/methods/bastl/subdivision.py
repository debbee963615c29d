"""The (u, v) triangle cut along the parabolic lines that cross it into sub-triangles on which
the Gauss curvature keeps its sign (polygons split by lines, then triangulated).
Paper: Bastl et al., Algorithm 1. Notes: docs/methods/bastl.md.
"""
from collections.abc import Sequence

import numpy as np

from ...splines.types import ArrayLike, Points
from .bernstein import IDENTITY_TRIANGLE
from .power_form import Line

LINE_TOLERANCE = 1e-7       # |line(u, v)| below this (unit normal form) counts as on the line
SLIVER_AREA = 1e-12         # sub-triangles of Algorithm 1 below this share of the area: left out


def _line_values(line, points):
    return np.asarray(points) @ line[:2] + line[2]


def _split_polygon(polygon, line):
    """Split a convex polygon (CCW vertex list) by a line into the parts on each side."""
    values = _line_values(line, polygon)
    sign = np.where(np.abs(values) < LINE_TOLERANCE, 0, np.sign(values))
    if not (np.any(sign > 0) and np.any(sign < 0)):
        return [polygon]
    parts = {1: [], -1: []}
    count = len(polygon)
    for n in range(count):
        p, q, sp, sq = polygon[n], polygon[(n + 1) % count], sign[n], sign[(n + 1) % count]
        for side in (1, -1):
            if sp == side or sp == 0:
                parts[side].append(p)
        if sp * sq < 0:
            cut = p + (q - p) * values[n] / (values[n] - values[(n + 1) % count])
            parts[1].append(cut)
            parts[-1].append(cut)
    return [np.array(parts[1]), np.array(parts[-1])]


def lines_in_triangle(lines: Sequence[Line], triangle: ArrayLike) -> list[Line]:
    """The parabolic lines of a patch in the coordinates (s, t) of its sub-patch over
    `triangle` (rows T0, T1, T2 in the patch's (u, v)): a line's value is affine, so
    L(s, t) = s L(T0) + t L(T1) + (1 - s - t) L(T2), normalised to a unit (alpha, beta).

    Algorithm 1 cuts the domain along the lines; its sub-triangles have their edges ON the
    lines by construction. Carrying the lines into each sub-patch keeps that knowledge exact,
    where recomputing them from the sub-patch's own parabolic polynomial (8) would not: near a
    developable patch the polynomial is tiny and its recomputed root lines move by more than
    LINE_TOLERANCE, so a sub-triangle with an edge on a parabolic line (a biangular Gauss image,
    Section 4.2 Case 2) was taken for one without (Case 1), and no triangle cover fitted it."""
    out = []
    for line in lines:
        values = _line_values(line, np.asarray(triangle, float))
        new = np.array([values[0] - values[2], values[1] - values[2], values[2]])
        length = np.linalg.norm(new[:2])
        if length > 0:
            out.append(new / length)
    return out


def _touched(point, lines):
    return {n for n, line in enumerate(lines) if abs(_line_values(line, point)) < LINE_TOLERANCE}


def _triangulate(polygon, lines):
    """Triangles (CCW) of a convex polygon such that none touches two parabolic lines: a fan
    from the first apex that allows it, else a fan from the centroid with edge midpoints
    inserted between vertices on different lines."""
    count = len(polygon)
    touches = [_touched(p, lines) for p in polygon]
    for apex in range(count):
        order = [(apex + n) % count for n in range(count)]
        fan = [(order[0], order[n], order[n + 1]) for n in range(1, count - 1)]
        if all(len(touches[a] | touches[b] | touches[c]) <= 1 for a, b, c in fan):
            return [np.array([polygon[a], polygon[b], polygon[c]]) for a, b, c in fan]
    centre = polygon.mean(axis=0)
    triangles = []
    for n in range(count):
        p, q = polygon[n], polygon[(n + 1) % count]
        if touches[n] and touches[(n + 1) % count] and touches[n] != touches[(n + 1) % count]:
            mid = 0.5 * (p + q)
            triangles += [np.array([centre, p, mid]), np.array([centre, mid, q])]
        else:
            triangles.append(np.array([centre, p, q]))
    return triangles


def subdivide_along_parabolic_lines(lines: Sequence[Line]) -> list[Points]:
    """Algorithm 1: the domain triangle cut along the lines crossing its interior, as CCW
    sub-triangles ((u, v) vertices) none of which holds parabolic points inside or touches
    two parabolic lines. One triangle (the domain) when no line crosses it."""
    polygons = [IDENTITY_TRIANGLE.copy()]
    crossing = [line for line in lines
                if _line_values(line, IDENTITY_TRIANGLE).max() > LINE_TOLERANCE
                and _line_values(line, IDENTITY_TRIANGLE).min() < -LINE_TOLERANCE]
    if not crossing:
        return [IDENTITY_TRIANGLE.copy()]
    for line in crossing:
        polygons = [part for poly in polygons for part in _split_polygon(poly, line)]
    return [tri for poly in polygons for tri in _triangulate(poly, lines)]
