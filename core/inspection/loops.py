"""Where an offset is not the true offset (issue 13, "Found"): the loops of S + d N.

The true offset at distance d is the set of points whose distance to the base is exactly |d|
(the boundary of the region a ball of radius |d| sweeps). A point of S + d N closer than
|d| - tol to the BASE (every base surface of the run: the whole selection or file, not only the
result's own source) is on a loop: a local one where the offset folds (d kappa > 1, Elber-Cohen
Sec. 4's local loops of curves) or a global one where another part of the model comes nearer
(a torus's hole closing, the two faces of a thin part). tol is the run's tolerance, the error
an offset result may have: a point of a result within it of S + d N is never flagged.

The distance is core.geometry.surface_distance's: the nearest triangle of the bases'
tessellation (a TriangleTree), refined by Newton on that triangle's exact surface. Per offset
result mesh (an inspection.Inspection): `oi_loop` per vertex (inside the trims only), the loop
area (MEASURE: as the cusp area, each triangle's area times the share of its corners on a loop)
and the count of loops: the connected components of the flagged vertices along the mesh's
edges, its vertices coinciding at seams, poles and the shared boundaries of its patches welded
(shell.weld_map) first, so one loop across two patches counts once.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import diagnostics, shell
from ..geometry.surface_distance import SurfaceDistance, SurfaceMesh
from ..errors import InputError
from ..splines.types import Indices, Mask, Points, Values

MEASURE = ("area of the offset's mesh closer than |d| - tolerance to the base: each triangle's "
           "area times the share of its corners on a loop, inside the trims")
BASE_RESOLUTION = 8   # samples per knot span of the bases' tessellation (the search's mesh)
MAX_BASE_RESOLUTION = 48  # ... at most, where its chord error asks for more
SAG_SHARE = 0.25      # ... its chord error at most this share of the tolerance


@dataclass(frozen=True)
class Loops:
    """The loops of one offset result's mesh: flagged (V,) `oi_loop`, distance (V,) from each
    vertex to the base (inf where it is surely beyond |d| - tolerance: loop_mask), count, area
    (MEASURE)."""
    flagged: Mask
    distance: Values
    count: int
    area: float
    measure: str = MEASURE

    def figures(self) -> dict:
        """The report's `loops`: {count, area, measure}."""
        return {"count": self.count, "area": self.area, "measure": self.measure}


# why a base with trimmed surfaces gets no loops yet: the 277 trimmed faces of pyiges's impeller
# at the tolerance made a tessellation of several GB and minutes of queries
NOT_LOOKED_FOR = ("trimmed surfaces in the base: loops are not looked for yet (the base's "
                  "tessellation at the tolerance is too large)")


def not_looked_for(bases: Sequence[diagnostics.Surface]) -> str | None:
    """Why the loops against these bases are not looked for (NOT_LOOKED_FOR: one of them is
    trimmed), or None: the one rule of the batch's diagnose and Blender's Paint."""
    return NOT_LOOKED_FOR if any(getattr(s, "trims", None) for s in bases) else None


def base_distance(bases: Sequence[diagnostics.Surface], tolerance: float | None = None,
                  resolution: int = BASE_RESOLUTION) -> SurfaceDistance:
    """The distance query to every base surface of a run: their inspection tessellation at
    `resolution` samples per knot span, finer where its chord error (SurfaceDistance.sag)
    exceeds SAG_SHARE of the tolerance (the error falls as the square of the step: once, to
    at most MAX_BASE_RESOLUTION), so that the points of the true offset, |d| from the base,
    are known not to be nearer than |d| - tolerance from the tree alone (loop_mask)."""
    query = _base_query(bases, resolution)
    if tolerance is not None and query.sag > SAG_SHARE * tolerance:
        finer = min(MAX_BASE_RESOLUTION,
                    int(np.ceil(resolution * np.sqrt(query.sag / (SAG_SHARE * tolerance)))))
        if finer > resolution:
            query = _base_query(bases, finer)
    return query


def _base_query(bases, resolution):
    inspection = diagnostics.inspection_mesh(bases, resolution)
    mesh = inspection.mesh
    return SurfaceDistance(inspection.entities, SurfaceMesh(
        mesh.vertices, diagnostics.triangles_of(mesh), mesh.uv, inspection.owner))


def distances_of(inspection: diagnostics.Inspection) -> Values:
    """|d| per vertex of an offset result's inspection mesh: its entity's meta `distance`
    (InputError for a variable distance: its loops are not looked for yet)."""
    for entity in inspection.entities:
        if "distance" not in entity.meta:
            raise InputError(f"{entity.name}: loops are found at a constant distance only "
                             "(a variable distance's are not looked for yet)")
    per_entity = np.array([abs(float(e.meta["distance"])) for e in inspection.entities])
    return per_entity[inspection.owner]


def loop_mask(points: Points, base: SurfaceDistance, distance: float | Values,
              tolerance: float) -> tuple[Mask, Values]:
    """(which points lie closer than |d| - tolerance to the base, their distances to it: inf
    where no mesh point lies within |d| - tolerance + base.sag, so that the exact distance is
    beyond |d| - tolerance: not looked for, neither by the tree nor by Newton; on a loop, an
    upper bound below the threshold where the first surface tried is near enough)."""
    threshold = np.broadcast_to(np.abs(np.asarray(distance, float)) - tolerance,
                                (len(points),))
    found = base.distances(points, bound=np.maximum(threshold + base.sag, 0.0), below=threshold)
    return found.distance < threshold, found.distance


def components(flagged: Mask, triangles: Indices, weld: Indices) -> int:
    """The number of connected components of the flagged vertices: two are connected along a
    mesh edge between them, or when welded (`weld`: each vertex's representative)."""
    if not np.any(flagged):
        return 0
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    edges = edges[flagged[edges[:, 0]] & flagged[edges[:, 1]]]
    every = np.arange(len(flagged))
    label = shell.join(every, np.concatenate([edges[:, 0], every]),
                       np.concatenate([edges[:, 1], weld]))
    return int(len(np.unique(label[flagged])))


def loops(inspection: diagnostics.Inspection, base: SurfaceDistance, tolerance: float) -> Loops:
    """The Loops of an offset result's inspection mesh (its entities' meta `distance`) against
    the base, at the run's tolerance."""
    mesh = inspection.mesh
    flagged, distance = loop_mask(mesh.vertices, base, distances_of(inspection), tolerance)
    flagged &= np.asarray(mesh.inside, bool)
    triangles = diagnostics.triangles_of(mesh)
    area, _ = diagnostics.marked_area(mesh.vertices, triangles, flagged, mesh.inside)
    weld = shell.weld_map(mesh.vertices, triangles) if len(triangles) else np.arange(
        len(flagged))
    return Loops(flagged, distance, components(flagged, triangles, weld), area)
