"""The distance from many points to a set of exact surfaces (the base of an offset run: every
surface of the selection or file), issue 13's query for the true offset.

SurfaceDistance(surfaces, mesh) holds a tessellation of the surfaces (vertices, triangles, each
vertex's (u, v) on its surface and the index of that surface) and its TriangleTree (bvh);
distances(points, bound) finds each point's nearest triangle, interpolates the (u, v) of the
nearest mesh point from its triangle's corners (the barycentric weights) and refines it by
Newton on that triangle's exact surface (nearest.distances: never farther than the start's
surface point, exact at the local minimum it converges to). `grid_mesh` makes such a mesh of
B-spline surfaces from parameter lines (the methods' own samples); the inspection passes its
tessellation's.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import bvh, nearest
from ..splines.types import ArrayLike, Indices, Mask, Parameters, Points, Values

NUDGE = 1e-3  # share of the way from the nearest mesh point to its triangle's centroid (u, v)


def grid_quads(rows: int, cols: int) -> Indices:
    """Quads of a rows x cols vertex grid (vertex index r * cols + c), counter-clockwise in
    (row, col): (r, c), (r+1, c), (r+1, c+1), (r, c+1). Cell order r * (cols - 1) + c."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(cols - 1), indexing="ij")
    a = (r * cols + c).ravel()
    return np.column_stack([a, a + cols, a + cols + 1, a + 1])


@dataclass(frozen=True)
class SurfaceMesh:
    """A tessellation of several surfaces: vertices (V, 3) exact surface points, triangles
    (T, 3), uv (V, 2) each vertex's parameters, owner (V,) the index of its surface."""
    vertices: Points
    triangles: Indices
    uv: Parameters
    owner: Indices


def grid_mesh(surfaces: Sequence[nearest.Surface],
              lines: Sequence[tuple[Parameters, Parameters]]) -> SurfaceMesh:
    """The SurfaceMesh of B-spline surfaces sampled on the grids lines[i] = (us, vs): two
    triangles per grid cell."""
    parts, offset = [], 0
    for index, (surface, (us, vs)) in enumerate(zip(surfaces, lines)):
        quads = grid_quads(len(us), len(vs)) + offset
        uv = np.stack(np.meshgrid(us, vs, indexing="ij"), axis=-1).reshape(-1, 2)
        parts.append((surface.evaluate(us, vs, grid=True).reshape(-1, 3),
                      np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]), uv,
                      np.full(len(uv), index)))
        offset += len(uv)
    return SurfaceMesh(*(np.concatenate(field) for field in zip(*parts)))


CRITICAL = 1e-6  # |cos| of the angle between the residual and a tangent: normal to the surface


def critical(surface: nearest.Surface, points: Points, feet: Parameters) -> Mask:
    """Whether each foot is a critical point of the distance from its point: the residual
    S - P normal to S_u and S_v (|cos| <= CRITICAL) in each direction where the foot is inside
    the domain (or the direction is closed); on a domain edge, the residual pointing so that
    moving inwards gets no nearer. Where a tangent vanishes (a pole: every direction leads
    inwards) the residual must lie along the limit normal; a vanishing residual asks nothing."""
    ders = surface.derivatives(feet[:, 0], feet[:, 1], 1)
    residual = ders[0, 0] - points
    lo, hi = nearest.parameter_box(surface)
    closed = nearest.closed_directions(surface)
    length = np.linalg.norm(residual, axis=-1)
    tangents = (ders[1, 0], ders[0, 1])
    speeds = [np.linalg.norm(t, axis=-1) for t in tangents]
    scale = max(float(np.max(speeds[0], initial=0.0)), float(np.max(speeds[1], initial=0.0)))
    pole = (speeds[0] <= 1e-9 * scale) | (speeds[1] <= 1e-9 * scale)
    ok = np.ones(len(points), dtype=bool)
    for direction, (tangent, speed) in enumerate(zip(tangents, speeds)):
        size = length * speed
        with np.errstate(invalid="ignore", divide="ignore"):
            cosine = np.where(size > 0, np.einsum("mi,mi->m", residual, tangent) / size, 0.0)
        t = feet[:, direction]
        at_lo = (t <= lo[direction]) & ~closed[direction]
        at_hi = (t >= hi[direction]) & ~closed[direction]
        ok &= np.where(at_lo, cosine >= -CRITICAL, np.where(at_hi, cosine <= CRITICAL,
                                                             np.abs(cosine) <= CRITICAL))
    if np.any(pole):
        normals = surface.normals(feet[pole, 0], feet[pole, 1])[0]
        across = np.linalg.norm(np.cross(residual[pole], normals), axis=-1)
        ok[pole] = across <= CRITICAL * length[pole]
    return ok


@dataclass(frozen=True)
class Distances:
    """distance (m,) from each point to the surfaces (inf where none lies within the bound),
    surface (m,) the index of the surface of the foot (-1: none), uv (m, 2) the foot's
    parameters on it."""
    distance: Values
    surface: Indices
    uv: Parameters


class SurfaceDistance:
    """Distances from points to the exact surfaces `surfaces` through their SurfaceMesh `mesh`
    (the module's docstring). The mesh lies within `sag` of its surfaces (the largest distance
    between a triangle's centroid and the surface point at its centroid's (u, v), twice: the
    chord error of a smooth surface is largest inside its triangles, about there), so the
    surface nearest to a point is among those whose mesh comes within twice that of the
    nearest mesh point: each of them is refined (one tree per surface besides the whole's)."""

    def __init__(self, surfaces: Sequence[nearest.Surface], mesh: SurfaceMesh) -> None:
        self.surfaces = list(surfaces)
        self.mesh = mesh
        self.tree = bvh.TriangleTree(mesh.vertices, mesh.triangles) if len(mesh.triangles) \
            else None  # (surfaces trimmed away whole: nothing is near)
        owner = mesh.owner[mesh.triangles[:, 0]]
        self.triangles_of = [np.flatnonzero(owner == index) for index in range(len(surfaces))]
        self.trees = [bvh.TriangleTree(mesh.vertices, mesh.triangles[mine]) if len(mine)
                      else None for mine in self.triangles_of]
        self.sag = 2.0 * max((self._chord_error(index) for index in range(len(surfaces))),
                             default=0.0)
        # each surface's mesh box (its tree's root): which points can come near it at all
        self.boxes = [(tree.low.min(axis=0), tree.high.max(axis=0)) if tree is not None
                      else None for tree in self.trees]

    def _chord_error(self, index):
        """The largest centroid-to-surface distance of the triangles of surface `index`."""
        corners = self.mesh.triangles[self.triangles_of[index]]
        if not len(corners):
            return 0.0
        uv = self.mesh.uv[corners].mean(axis=1)
        exact = self.surfaces[index].derivatives(uv[:, 0], uv[:, 1], 0)[0, 0]
        return float(np.max(np.linalg.norm(exact - self.mesh.vertices[corners].mean(axis=1),
                                           axis=-1)))

    @staticmethod
    def _refined(surface, points, start):
        """nearest.distances from the starts; where the foot found is no critical point of
        the distance (a start in the wrong fan of a pole's triangles: the mesh's nearest
        point is the pole, whose (u, v) says nothing of v), again from nearest's own seed grid,
        the nearer foot kept."""
        gaps, feet = nearest.distances(surface, points, start)
        again = np.flatnonzero(~critical(surface, points, feet))
        if len(again):
            second, second_feet = nearest.distances(surface, points[again], None)
            better = second < gaps[again]
            gaps[again[better]], feet[again[better]] = second[better], second_feet[better]
        return gaps, feet

    def distances(self, points: ArrayLike, bound: float | ArrayLike | None = None,
                  below: float | ArrayLike | None = None, others: bool = True) -> Distances:
        """The Distances of the points (m, 3); `bound` (one or one per point): the nearest mesh
        point is looked for within it only (a point with none gets inf, as every point of a
        mesh without triangles). First on the surface of the nearest triangle of the whole
        mesh, then on every other surface whose mesh comes within `sag` of that triangle,
        except for the points found nearer than `below` already (one or one per point: then
        the distance is an upper bound below it, all a caller asking "nearer than?" needs).
        others=False: the nearest triangle's surface only (a surface nearer than that one by
        less than `sag` may be missed: for a sampled search, at a fraction of the work where
        many surfaces' meshes come within `sag` of one another)."""
        points = np.asarray(points, float).reshape(-1, 3)
        distance = np.full(len(points), np.inf)
        surface = np.full(len(points), -1)
        uv = np.full((len(points), 2), np.nan)
        if self.tree is None:
            return Distances(distance, surface, uv)
        found = self.tree.nearest(points, bound)
        hit = np.flatnonzero(found.triangle >= 0)
        corners = self.mesh.triangles[found.triangle[hit]]
        first = self.mesh.owner[corners[:, 0]]
        for index in np.unique(first):                 # one Newton per surface
            mine = first == index
            self._refine(index, hit[mine], corners[mine], found.weights[hit[mine]], points,
                         distance, surface, uv)
        if not others:
            return Distances(distance, surface, uv)
        reach = found.distance + self.sag
        rest = hit if below is None else hit[distance[hit] >= np.broadcast_to(
            np.asarray(below, float), (len(points),))[hit]]
        # the other surfaces: only the points within reach of a surface's mesh box are asked
        # of its tree (found by the points sorted along x, then the box's gap: a superset of
        # those its tree finds), so that many surfaces cost their neighbourhoods, not all
        order = rest[np.argsort(points[rest, 0], kind="stable")]
        xs, widest = points[order, 0], float(reach[rest].max()) if len(rest) else 0.0
        for index, tree in enumerate(self.trees):
            if tree is None or not len(order):
                continue
            low, high = self.boxes[index]
            start, stop = np.searchsorted(xs, [low[0] - widest, high[0] + widest])
            near = order[start:stop]
            gap = np.maximum(np.maximum(low - points[near], points[near] - high), 0.0)
            near = near[(np.linalg.norm(gap, axis=1) <= reach[near]) & (surface[near] != index)]
            if not len(near):
                continue
            other = tree.nearest(points[near], reach[near], descend=False)
            inside = other.triangle >= 0
            self._refine(index, near[inside],
                         self.mesh.triangles[self.triangles_of[index][other.triangle[inside]]],
                         other.weights[inside], points, distance, surface, uv)
        return Distances(distance, surface, uv)

    def _refine(self, index, where, corners, weights, points, distance, surface, uv):
        """Newton on surface `index` for the points `where` from the (u, v) at the weights on
        their triangles' corners; kept where nearer than found so far."""
        if not len(where):
            return
        # (a start nudged off the triangle's corners and edges: at a pole, S_v = 0 on the
        # domain's edge stops Newton, as nearest's seed grid knows)
        weights = (1.0 - NUDGE) * weights + NUDGE / 3.0
        start = np.einsum("kc,kcp->kp", weights, self.mesh.uv[corners])
        gaps, feet = self._refined(self.surfaces[index], points[where], start)
        better = gaps < distance[where]
        distance[where[better]], uv[where[better]] = gaps[better], feet[better]
        surface[where[better]] = index
