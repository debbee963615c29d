"""Tessellation of B-spline surfaces and triangular Bezier patches into meshes.

Every vertex is an exact surface point with its (u, v) and its exact unit normal from the
derivatives (BSplineSurface.normals / TriangularBezier.normals, with second derivatives so
that collapsed edges get their limit normal). B-spline surfaces are sampled with a line on
every distinct knot of the domain, so no face straddles a knot line, and every face carries
the index of the knot-span cell (Bezier piece) it lies in. Faces wind counter-clockwise in
(u, v), i.e. around S_u x S_v. Index arrays are built with numpy, never per vertex.
A surface with `trims` (formats.trims) is cut along its loops (trimmed_mesh): triangles only,
of the trimmed region alone, with vertices on the trim curves; untrimmed surfaces (no `trims`
or an empty list) give the grid of quads (or its triangles) as before.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..splines import basis
from ..splines.bspline import BSplineSurface
from ..splines.triangular import TriangularBezier
from . import trimmed_mesh
from ..geometry.surface_distance import grid_quads  # the one grid's quads (also tests')
from ..splines.types import Indices, Knots, Parameters


@dataclass
class Tessellation:
    """A mesh: vertices (V, 3), faces (F, 4) quads or (F, 3) triangles, unit normals (V, 3),
    uv (V, 2), patch (F,) piece index, degenerate (V,) normal undefined, inside (V,) trim mask
    (all True when untrimmed), patch_count: number of pieces (offset unit for `merge`)."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    patch: np.ndarray
    degenerate: np.ndarray
    inside: np.ndarray = None
    patch_count: int = 1

    def __post_init__(self):
        if self.inside is None:
            self.inside = np.ones(len(self.vertices), dtype=bool)


def _pair(resolution):
    ru, rv = (resolution, resolution) if np.isscalar(resolution) else resolution
    if int(ru) < 1 or int(rv) < 1:
        raise ValueError("resolution must be at least 1")
    return int(ru), int(rv)


def sample_parameters(knots: Knots, degree: int,
                      resolution: int) -> tuple[Parameters, Indices, int]:
    """Sample parameters: every distinct knot of the domain plus `resolution` steps per span.

    Returns (params, cell_span, span_count): cell c between params[c] and params[c + 1] lies
    in knot span number cell_span[c] (0 .. span_count - 1, counting non-empty spans only).
    """
    knots = np.asarray(knots, dtype=float)
    lo, hi = basis.domain(knots, degree)
    breaks = np.unique(knots[(knots >= lo) & (knots <= hi)])
    steps = np.arange(resolution) / resolution
    params = (breaks[:-1, None] + np.diff(breaks)[:, None] * steps).ravel()
    params = np.append(params, breaks[-1])
    cell_span = np.repeat(np.arange(len(breaks) - 1), resolution)
    return params, cell_span, len(breaks) - 1


def quads_to_triangles(faces: Indices, patch: Indices) -> tuple[Indices, Indices]:
    """Each quad (a, b, c, d) -> (a, b, c), (a, c, d); the patch index follows."""
    tris = np.stack([faces[:, [0, 1, 2]], faces[:, [0, 2, 3]]], axis=1).reshape(-1, 3)
    return tris, np.repeat(patch, 2)


def tessellate_surface(surface: BSplineSurface, resolution: int | tuple[int, int] = 4,
                       triangles: bool = False) -> Tessellation:
    """Mesh of a BSplineSurface: (resolution per knot span) cells, vertex index iu * mv + iv.

    resolution: an int or (ru, rv). patch index of a face = span_u * spans_v + span_v.
    A vertex on an interior knot takes the derivatives of the span to its right (basis rule).
    With trims: triangles whatever `triangles` says, the grid's vertices the faces use (in
    grid order, on the grid's lines and those trimmed_mesh adds: through a loop inside one
    cell, halving crowded cells) then the loops' points; no vertex order iu * mv + iv.
    """
    ru, rv = _pair(resolution)
    (p, q), (ku, kv) = surface.degree, surface.knots
    us, cell_u, spans_u = sample_parameters(ku, p, ru)
    vs, cell_v, spans_v = sample_parameters(kv, q, rv)
    if getattr(surface, "trims", None):
        return _trimmed(surface, (us, cell_u, spans_u), (vs, cell_v, spans_v))
    normals, degenerate, ders = surface.normals(us, vs, grid=True)  # order-2 ders: limit normals
    faces = grid_quads(len(us), len(vs))
    patch = (cell_u[:, None] * spans_v + cell_v[None, :]).ravel()
    if triangles:
        faces, patch = quads_to_triangles(faces, patch)
    uv = np.stack(np.meshgrid(us, vs, indexing="ij"), axis=-1).reshape(-1, 2)
    return Tessellation(vertices=ders[0, 0].reshape(-1, 3), faces=faces,
                        normals=normals.reshape(-1, 3), uv=uv, patch=patch,
                        degenerate=degenerate.ravel(), patch_count=spans_u * spans_v)


def _trimmed(surface, u_lines, v_lines):
    """The grid clipped to surface.trims (trimmed_mesh.clip): triangles only, the grid
    vertices the kept faces use first (in grid order), then the trim vertices in loop order."""
    (us, cell_u, spans_u), (vs, cell_v, spans_v) = u_lines, v_lines
    points, _, faces, (fi, fj), (us_cut, vs_cut) = trimmed_mesh.clip(surface, us, vs)
    # lines added (a loop inside one cell, crowded cells): each new cell keeps its knot span
    cell_u = cell_u[np.searchsorted(us, 0.5 * (us_cut[:-1] + us_cut[1:]), "right") - 1]
    cell_v = cell_v[np.searchsorted(vs, 0.5 * (vs_cut[:-1] + vs_cut[1:]), "right") - 1]
    grid_uv = np.stack(np.meshgrid(us_cut, vs_cut, indexing="ij"), axis=-1).reshape(-1, 2)
    uv = np.concatenate([grid_uv, points])
    used = np.unique(faces)
    remap = np.full(len(uv), -1)
    remap[used] = np.arange(len(used))
    uv = uv[used]
    normals, degenerate, ders = surface.normals(uv[:, 0], uv[:, 1])
    return Tessellation(vertices=ders[0, 0], faces=remap[faces], normals=normals, uv=uv,
                        patch=cell_u[fi] * spans_v + cell_v[fj], degenerate=degenerate,
                        patch_count=spans_u * spans_v)


def barycentric_grid(resolution: int) -> tuple[Indices, Indices, Indices]:
    """Vertices (i, j) with i + j <= r of the regular grid u = i/r, v = j/r, and its triangles:
    (i, j), (i+1, j), (i, j+1) for i + j < r and (i+1, j), (i+1, j+1), (i, j+1) for i + j < r - 1,
    all counter-clockwise in (u, v). Returns (i, j, triangles)."""
    r = int(resolution)
    if r < 1:
        raise ValueError("resolution must be at least 1")
    i, j = np.nonzero(np.add.outer(np.arange(r + 1), np.arange(r + 1)) <= r)
    index = np.full((r + 2, r + 2), -1)
    index[i, j] = np.arange(len(i))
    up = i + j < r
    down = i + j < r - 1
    up_tris = np.column_stack([index[i[up], j[up]], index[i[up] + 1, j[up]],
                               index[i[up], j[up] + 1]])
    down_tris = np.column_stack([index[i[down] + 1, j[down]], index[i[down] + 1, j[down] + 1],
                                 index[i[down], j[down] + 1]])
    return i, j, np.concatenate([up_tris, down_tris])


def tessellate_triangular(patch: TriangularBezier, resolution: int = 8) -> Tessellation:
    """Triangle mesh of a TriangularBezier on the barycentric grid with `resolution` steps per
    edge. With a trim, triangles with no vertex inside are dropped (and vertices nobody uses);
    `inside` marks the vertices inside the trim region."""
    i, j, faces = barycentric_grid(resolution)
    u, v = i / int(resolution), j / int(resolution)
    points = patch.evaluate(u, v)
    normals, degenerate = patch.normals(u, v)
    inside = patch.inside(u, v)
    keep = np.arange(len(u))
    if patch.trim:
        faces = faces[np.any(inside[faces], axis=1)]
        keep = np.unique(faces)
        remap = np.full(len(u), -1)
        remap[keep] = np.arange(len(keep))
        faces = remap[faces]
    return Tessellation(vertices=points[keep], faces=faces, normals=normals[keep],
                        uv=np.column_stack([u, v])[keep], patch=np.zeros(len(faces), dtype=int),
                        degenerate=degenerate[keep], inside=inside[keep], patch_count=1)


def merge(tessellations: Iterable[Tessellation]) -> Tessellation:
    """One mesh from several: vertex indices and patch indices offset (the patch indices of the
    n-th part start after the patch_count of the parts before). Quads become triangles when
    the parts mix quads and triangles."""
    parts = list(tessellations)
    if not parts:
        raise ValueError("nothing to merge")
    arities = {part.faces.shape[1] for part in parts}
    faces, patches = [], []
    vertex_offset, patch_offset = 0, 0
    for part in parts:
        part_faces, part_patch = part.faces, part.patch
        if len(arities) > 1 and part_faces.shape[1] == 4:
            part_faces, part_patch = quads_to_triangles(part_faces, part_patch)
        faces.append(part_faces + vertex_offset)
        patches.append(part_patch + patch_offset)
        vertex_offset += len(part.vertices)
        patch_offset += part.patch_count
    return Tessellation(
        vertices=np.concatenate([p.vertices for p in parts]), faces=np.concatenate(faces),
        normals=np.concatenate([p.normals for p in parts]),
        uv=np.concatenate([p.uv for p in parts]), patch=np.concatenate(patches),
        degenerate=np.concatenate([p.degenerate for p in parts]),
        inside=np.concatenate([p.inside for p in parts]), patch_count=patch_offset)
