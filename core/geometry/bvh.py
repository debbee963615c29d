"""A bounding-volume hierarchy over a triangle mesh: the nearest point of the mesh to many points
at once (the distance query of the true offset, issue 13: which points of S + d N lie closer
than |d| to the base).

TriangleTree(vertices, triangles) builds an implicit balanced binary tree of axis-aligned boxes
by median splits, level by level: at every level each node's triangles (a contiguous range of
the tree order, node k of level l covering positions [k T / 2^l, (k + 1) T / 2^l)) are sorted
along the longest extent of their centroids, all nodes in one lexsort, so every split is at the
median. tree.nearest(points, bound) walks the tree level by level with arrays of (point, node)
pairs: a pair is kept while the squared distance from its point to the node's box is no more
than the best upper bound known for that point (the distance to a vertex of a triangle in a
node met so far, or the caller's bound); the pairs left at the leaves are measured exactly
(closest_points: Ericson's regions). Python loops run per level and per chunk of points only.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..splines.types import ArrayLike, Indices, Points, Values

LEAF_SIZE = 8            # triangles per leaf (at most 2 LEAF_SIZE, at least LEAF_SIZE / 2)
CHUNK = 8192             # points per chunk of a query (bounds the pair arrays' memory)
SLACK = 1.0 + 1e-12      # rounding: a box holding the best corner is never pruned


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def _ratio(numerator, denominator):
    """numerator / denominator, 0 where the denominator is 0 (a collapsed edge or triangle)."""
    safe = np.where(denominator == 0.0, 1.0, denominator)
    return np.where(denominator == 0.0, 0.0, numerator / safe)


def _segment_weights(points, a, b):
    """The parameter t in [0, 1] of the closest point a + t (b - a) of each segment."""
    ab = b - a
    return np.clip(_ratio(_dot(points - a, ab), _dot(ab, ab)), 0.0, 1.0)


def closest_points(points: Points, a: Points, b: Points, c: Points) -> tuple[Points, Points]:
    """(closest points (m, 3) of the triangles (a, b, c) to the points, their barycentric
    weights (m, 3) on a, b, c): pairwise, all at once. Ericson, Real-Time Collision Detection,
    Sec. 5.1.5: the Voronoi region of the point (vertex A, B, C, edge AB, AC, BC or the face)
    from the dot products d1..d6 and the signed areas va, vb, vc; the first region that holds
    wins, as in the book's sequence of tests. A collapsed triangle (a pole's: |ab x ac| no
    more than 1e-12 of |ab| |ac|, or an edge of length 0) has no face region: the nearest of
    its three edges' closest points instead."""
    ab, ac = b - a, c - a
    ap, bp, cp = points - a, points - b, points - c
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4
    on_ab = _ratio(d1, d1 - d3)
    on_ac = _ratio(d2, d2 - d6)
    on_bc = _ratio(d4 - d3, (d4 - d3) + (d5 - d6))
    total = va + vb + vc
    face_v, face_w = _ratio(vb, total), _ratio(vc, total)
    zero, one = np.zeros_like(d1), np.ones_like(d1)
    conditions = [(d1 <= 0) & (d2 <= 0),                          # vertex region A
                  (d3 >= 0) & (d4 <= d3),                         # vertex region B
                  (vc <= 0) & (d1 >= 0) & (d3 <= 0),              # edge region AB
                  (d6 >= 0) & (d5 <= d6),                         # vertex region C
                  (vb <= 0) & (d2 >= 0) & (d6 <= 0),              # edge region AC
                  (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)]    # edge region BC
    weight_b = np.select(conditions, [zero, one, on_ab, zero, zero, 1 - on_bc], face_v)
    weight_c = np.select(conditions, [zero, zero, zero, one, on_ac, on_bc], face_w)
    cross = np.cross(ab, ac)
    collapsed = _dot(cross, cross) <= 1e-24 * _dot(ab, ab) * _dot(ac, ac)
    if np.any(collapsed):
        where = np.flatnonzero(collapsed)
        p, pa, pb, pc = points[where], a[where], b[where], c[where]
        t_ab, t_ac, t_bc = (_segment_weights(p, x, y) for x, y in ((pa, pb), (pa, pc), (pb, pc)))
        candidates = np.stack([np.column_stack([t_ab, 0 * t_ab]), np.column_stack([0 * t_ac, t_ac]),
                               np.column_stack([1 - t_bc, t_bc])])       # (3 edges, k, [wb, wc])
        spots = pa + candidates[..., :1] * (pb - pa) + candidates[..., 1:] * (pc - pa)
        pick = np.argmin(_dot(spots - p, spots - p), axis=0)
        chosen = candidates[pick, np.arange(len(where))]
        weight_b[where], weight_c[where] = chosen[:, 0], chosen[:, 1]
    weights = np.stack([1.0 - weight_b - weight_c, weight_b, weight_c], axis=-1)
    return a + weight_b[..., None] * ab + weight_c[..., None] * ac, weights


@dataclass(frozen=True)
class Nearest:
    """What TriangleTree.nearest found per point: distance (m,) to the mesh (inf where nothing
    lies within the bound), triangle (m,) index into the tree's triangles (-1 where nothing),
    point (m, 3) the closest mesh point, weights (m, 3) its barycentric weights on the
    triangle's corners."""
    distance: Values
    triangle: Indices
    point: Points
    weights: Points


class TriangleTree:
    """The bounding-volume hierarchy of a triangle mesh (vertices (V, 3), triangles (T, 3)
    vertex indices; the module's docstring says how it is built and walked)."""

    def __init__(self, vertices: ArrayLike, triangles: ArrayLike,
                 leaf_size: int = LEAF_SIZE) -> None:
        vertices = np.asarray(vertices, float)
        triangles = np.asarray(triangles, int).reshape(-1, 3)
        if len(triangles) == 0:
            raise ValueError("a triangle tree needs at least one triangle")
        count = len(triangles)
        self.triangles = triangles
        self.depth = int(max(0, np.ceil(np.log2(count / leaf_size)))) if count > leaf_size else 0
        corners = vertices[triangles]                      # (T, 3 corners, 3)
        centroids = corners.mean(axis=1)
        order = np.arange(count)
        for level in range(self.depth):                    # median splits, all nodes at once
            bounds = self.bounds(level, count)
            segment = np.repeat(np.arange(len(bounds) - 1), np.diff(bounds))
            placed = centroids[order]
            extent = (np.maximum.reduceat(placed, bounds[:-1])
                      - np.minimum.reduceat(placed, bounds[:-1]))
            axis = np.argmax(extent, axis=1)[segment]
            order = order[np.lexsort((placed[np.arange(count), axis], segment))]
        self.order = order                                 # tree position -> triangle
        self.corners = corners[order]
        self.low, self.high = low, high = self.corners.min(axis=1), self.corners.max(axis=1)
        self.boxes = []                                    # per level: (lo, hi) of its nodes
        for level in range(self.depth + 1):
            starts = self.bounds(level, count)[:-1]
            self.boxes.append((np.minimum.reduceat(low, starts),
                               np.maximum.reduceat(high, starts)))

    @staticmethod
    def bounds(level: int, count: int) -> Indices:
        """The tree positions where the nodes of a level start, and the end: k count // 2^l."""
        return (np.arange(2 ** level + 1) * count) // 2 ** level

    def nearest(self, points: ArrayLike, bound: float | ArrayLike | None = None,
                descend: bool = True) -> Nearest:
        """The nearest mesh point to each point (m, 3), looked for within `bound` (one length
        or one per point; None: any distance; a point with nothing as near gets distance inf
        and triangle -1). descend=False skips the first descent's upper bound (_descent_bound):
        for a bound already about the nearest distance (a second query near a first's)."""
        points = np.asarray(points, float).reshape(-1, 3)
        bounds = np.full(len(points), np.inf) if bound is None else np.broadcast_to(
            np.asarray(bound, float), (len(points),))
        parts = [self._nearest_chunk(points[i:i + CHUNK], bounds[i:i + CHUNK], descend)
                 for i in range(0, len(points), CHUNK)]
        if not parts:
            return Nearest(np.zeros(0), np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 3)))
        return Nearest(*(np.concatenate(field) for field in zip(*parts)))

    def _box_gaps(self, level, nodes, points):
        """Squared distances from the points to the boxes of the nodes (pairwise): 0 inside."""
        lo, hi = self.boxes[level]
        outside = np.maximum(np.maximum(lo[nodes] - points, points - hi[nodes]), 0.0)
        return _dot(outside, outside)

    def _leaf_pairs(self, pair_point, pair_node, points, best=None):
        """(point of each pair, tree position, closest point, weights, squared distance) of
        every (point, triangle of its leaf) pair; with `best` (squared upper bounds per point),
        only of the triangles whose own box is no farther."""
        bounds = self.bounds(self.depth, len(self.corners))
        sizes = np.diff(bounds)[pair_node]
        position = np.repeat(bounds[pair_node], sizes) + (
            np.arange(sizes.sum()) - np.repeat(np.cumsum(sizes) - sizes, sizes))
        pair_point = np.repeat(pair_point, sizes)
        if best is not None:
            here = points[pair_point]
            outside = np.maximum(np.maximum(self.low[position] - here,
                                            here - self.high[position]), 0.0)
            keep = _dot(outside, outside) <= best[pair_point] * SLACK
            pair_point, position = pair_point[keep], position[keep]
        corners = self.corners[position]
        closest, weights = closest_points(points[pair_point], corners[:, 0], corners[:, 1],
                                          corners[:, 2])
        gap = _dot(closest - points[pair_point], closest - points[pair_point])
        return pair_point, position, closest, weights, gap

    def _descent_bound(self, points):
        """Squared distances to the triangles of one leaf per point, reached by descending
        into the child whose box is nearer (its centre nearer where both hold the point): an
        upper bound of the nearest distance, usually close to it, before the search prunes."""
        node = np.zeros(len(points), dtype=int)
        for level in range(1, self.depth + 1):
            children = (2 * node[:, None] + np.arange(2))
            gaps = np.stack([self._box_gaps(level, children[:, k], points) for k in range(2)], 1)
            lo, hi = self.boxes[level]
            centres = 0.5 * (lo[children] + hi[children]) - points[:, None]
            node = children[np.arange(len(points)),
                            np.lexsort((_dot(centres, centres).T, gaps.T), axis=0)[0]]
        pair_point, _, _, _, gap = self._leaf_pairs(np.arange(len(points)), node, points)
        best = np.full(len(points), np.inf)
        np.minimum.at(best, pair_point, gap)
        return best

    def _nearest_chunk(self, points, bound, descend):
        m = len(points)
        best = np.minimum(self._descent_bound(points), bound ** 2) if descend else bound ** 2
        pair_point, pair_node = np.arange(m), np.zeros(m, dtype=int)
        for level in range(self.depth + 1):
            keep = self._box_gaps(level, pair_node, points[pair_point]) <= best[pair_point] * SLACK
            pair_point, pair_node = pair_point[keep], pair_node[keep]
            if level < self.depth:                          # both children of every kept node
                pair_point = np.repeat(pair_point, 2)
                pair_node = (2 * pair_node[:, None] + np.arange(2)).ravel()
        pair_point, position, closest, weights, gap = self._leaf_pairs(pair_point, pair_node,
                                                                       points, best)
        ranked = np.lexsort((gap, pair_point))               # each point's nearest pair first
        first = ranked[np.r_[True, pair_point[ranked][1:] != pair_point[ranked][:-1]]] \
            if len(ranked) else ranked
        distance = np.full(m, np.inf)
        triangle = np.full(m, -1)
        point = np.full((m, 3), np.nan)
        weight = np.full((m, 3), np.nan)
        owner = pair_point[first]
        within = gap[first] <= best[owner] * SLACK
        owner, first = owner[within], first[within]
        distance[owner] = np.sqrt(gap[first])
        triangle[owner] = self.order[position[first]]
        point[owner], weight[owner] = closest[first], weights[first]
        return distance, triangle, point, weight
