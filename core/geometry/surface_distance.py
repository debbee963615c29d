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
from ..splines.types import ArrayLike, Indices, Parameters, Points, Values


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


def grid_mesh(surfaces: Sequence, lines: Sequence[tuple[Parameters, Parameters]]) -> SurfaceMesh:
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
    (the module's docstring)."""

    def __init__(self, surfaces: Sequence, mesh: SurfaceMesh) -> None:
        self.surfaces = list(surfaces)
        self.mesh = mesh
        self.tree = bvh.TriangleTree(mesh.vertices, mesh.triangles)

    def distances(self, points: ArrayLike, bound: float | None = None) -> Distances:
        """The Distances of the points (m, 3); `bound`: the nearest mesh point is looked for
        within it only (a point with none gets inf)."""
        points = np.asarray(points, float).reshape(-1, 3)
        found = self.tree.nearest(points, bound)
        hit = found.triangle >= 0
        corners = self.mesh.triangles[found.triangle[hit]]           # (k, 3) vertex indices
        start = np.einsum("kc,kcp->kp", found.weights[hit], self.mesh.uv[corners])
        owner = self.mesh.owner[corners[:, 0]]
        distance = np.full(len(points), np.inf)
        surface = np.full(len(points), -1)
        uv = np.full((len(points), 2), np.nan)
        where = np.flatnonzero(hit)
        for index in np.unique(owner):                              # one Newton per surface
            mine = owner == index
            gaps, feet = nearest.distances(self.surfaces[index], points[where[mine]],
                                           start[mine])
            distance[where[mine]], uv[where[mine]] = gaps, feet
            surface[where[mine]] = index
        return Distances(distance, surface, uv)
