"""The offset shell of surfaces at thickness d: a watertight solid for an artist's preview.

The solid is bounded by the surface S (its tessellation), the offset surface S + d N at the
same parameters (vertices + d * exact unit normals), and side walls along the parameter
boundary joining the two layers. Welding makes it closed:
- periodic directions (first and last rows of samples coincide, e.g. the bottle and the torus
  closed in v) are welded into one seam, not walled;
- collapsed edges (a row of samples at one point: the bottle's bottom, sphere poles) are welded
  into one vertex, the quads around them become triangles;
- boundaries shared by several surfaces of one shell (the bottle's body and shoulder) are
  welded too. The offset layer is welded where the surface is, with the mean normal of the
  welded vertices (equal at seams, poles and G1 joins; at a crease the spread is kept in
  `Shell.normal_spread_deg`). Vertices are welded along shared edges only: surfaces touching
  at a single point (the teapot's handle ends on its body) keep a vertex each there.
Walls are built on the edges left with one face after welding.

Cusps (Farouki 1986, the offset's principal curvatures k / (1 - d k)): with k the principal
curvatures signed against N (L = S_uu . N, core.splines.differential.curvatures), the offset
S + d N folds where 1 - d k <= 0, i.e. d * kappa >= 1 with d * kappa = max(d k_min, d k_max).

The topology does not depend on d: `Shell.move(d)` only recomputes the offset layer (one
vectorised multiply-add), for live updates while a thickness slider moves. The orientation
(faces outward of the solid) depends on the sign of d: `Shell.polygons(d)` gives the faces
for a thickness of either sign.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from . import tessellate
from ..splines import differential
from ..splines.bspline import BSplineSurface
from ..errors import InputError
from ..splines.triangular import TriangularBezier
from ..splines.types import Derivatives, Indices, Mask, Parameters, Points, Values

RESOLUTION = 8               # samples per knot span (per edge of a triangular patch)
WELD_TOLERANCE = 1e-7        # welding distance, relative to the bounding-box diagonal
COLLAPSED_AREA = 1e-9        # |S_u x S_v| below this fraction of max(|S_u|^2, |S_v|^2): collapsed
CURVATURE_NUDGE = 1e-4       # collapsed points take their curvature this far inside (a fraction
                             # of the domain)
LAYERS = ("surface", "offset", "wall")  # the layer index of each face, by name


@dataclass
class Shell:
    """A shell of n welded surface vertices: shell vertex i < n is surface vertex i, n + i its
    offset. faces_flat / sizes: polygons (quads, triangles at collapsed edges) with the
    orientation of a positive thickness; layer (F,): 0 surface, 1 offset, 2 wall.
    base, normals (n, 3); kmin, kmax (n,) principal curvatures signed against the normals;
    degenerate (n,): the normal is undefined even as a limit (set to (0, 0, 1));
    normal_spread_deg (n,): largest angle between the normals welded into a vertex and their
    mean (0 but at creases between surfaces, where the offset layer takes the mean normal)."""

    base: np.ndarray
    normals: np.ndarray
    kmin: np.ndarray
    kmax: np.ndarray
    degenerate: np.ndarray
    normal_spread_deg: np.ndarray
    faces_flat: np.ndarray
    sizes: np.ndarray
    layer: np.ndarray
    thickness: float

    @property
    def count(self) -> int:
        """Number of surface vertices (the shell has twice as many)."""
        return len(self.base)

    def offset_vertices(self, thickness: float) -> Points:
        """The offset layer S + d N at the surface vertices: (n, 3)."""
        return self.base + float(thickness) * self.normals

    def vertices(self, thickness: float | None = None) -> Points:
        """All shell vertices (2n, 3): the surface, then its offset at `thickness`."""
        thickness = self.thickness if thickness is None else thickness
        return np.concatenate([self.base, self.offset_vertices(thickness)])

    def move(self, thickness: float, out: Points | None = None) -> Points:
        """The shell's vertices at a new thickness, written into `out` ((2n, 3), e.g. the array
        of the previous step) when given: only its offset half changes. Returns the array."""
        if out is None:
            return self.vertices(thickness)
        np.multiply(self.normals, float(thickness), out=out[self.count:])
        out[self.count:] += self.base
        return out

    def cusp_indicator(self, thickness: float | None = None) -> Values:
        """d * kappa on the offset side, per shell vertex (2n,): a vertex and its offset share
        the value; >= 1 where the offset at distance d folds."""
        d = self.thickness if thickness is None else float(thickness)
        value = np.maximum(d * self.kmin, d * self.kmax)
        return np.concatenate([value, value])

    def cusp_mask(self, thickness: float | None = None) -> Mask:
        return self.cusp_indicator(thickness) >= 1.0

    def polygons(self, thickness: float | None = None) -> tuple[Indices, Indices]:
        """(flat corner indices, sizes) outward of the solid for a thickness of this sign."""
        d = self.thickness if thickness is None else float(thickness)
        return (self.faces_flat if d >= 0 else reverse_polygons(self.faces_flat, self.sizes),
                self.sizes)

    def triangles(self, thickness: float | None = None) -> Indices:
        """(T, 3) triangles of the polygons, in polygon order: a fan of size - 2 triangles
        (first corner, j, j + 1) per polygon, so face f's triangles follow face f - 1's."""
        return fan_triangles(*self.polygons(thickness))


def build(surfaces: Iterable[BSplineSurface | TriangularBezier], thickness: float,
          resolution: int = RESOLUTION) -> Shell:
    """The shell of one or more surfaces (BSplineSurface or TriangularBezier) at `thickness`."""
    surfaces = list(surfaces)
    if not surfaces:
        raise InputError("shell: no surface given")
    thickness = _thickness(thickness)
    samples = [sample_surface(surface, resolution) for surface in surfaces]
    mesh = tessellate.merge([mesh for mesh, _, _ in samples])
    kmin = np.concatenate([k for _, (k, _), _ in samples])
    kmax = np.concatenate([k for _, (_, k), _ in samples])
    representative = weld_map(mesh.vertices, mesh.faces)
    keep, index = np.unique(representative, return_inverse=True)
    normals = np.zeros((len(keep), 3))
    np.add.at(normals, index, mesh.normals)
    length = differential.norm(normals)
    degenerate = np.zeros(len(keep), dtype=bool)
    np.logical_or.at(degenerate, index, mesh.degenerate | (length[index] < 1e-12))
    normals[degenerate] = (0.0, 0.0, 1.0)
    normals /= differential.norm(normals)[:, None]
    # the largest angle between a welded vertex's own normal and the mean: 0 at seams, poles
    # and G1 joins, the half crease angle where surfaces meet at a crease
    mean = normals[index]
    angle = np.arctan2(differential.norm(differential.cross(mesh.normals, mean)),
                       np.einsum("ij,ij->i", mesh.normals, mean))  # accurate near 0 too
    spread = np.zeros(len(keep))
    np.maximum.at(spread, index, np.degrees(angle))
    spread[degenerate] = 0.0
    flat, sizes = drop_repeated_corners(index[mesh.faces])
    faces_flat, sizes, layer = close_shell(flat, sizes, len(keep))
    return Shell(base=mesh.vertices[keep], normals=normals, kmin=kmin[keep], kmax=kmax[keep],
                 degenerate=degenerate, normal_spread_deg=spread, faces_flat=faces_flat,
                 sizes=sizes, layer=layer,
                 thickness=thickness)


def _thickness(thickness):
    try:
        value = float(thickness)
    except (TypeError, ValueError):
        raise InputError(f"shell: thickness must be a length, got {thickness!r}") from None
    if not np.isfinite(value):
        raise InputError(f"shell: thickness must be finite, got {thickness!r}")
    return value


def sample_surface(
        surface: BSplineSurface | TriangularBezier, resolution: int
) -> tuple[tessellate.Tessellation, tuple[Values, Values], Parameters]:
    """(tessellation, (kmin, kmax), parameters) of one surface with exact curvatures at every
    vertex; collapsed points take the curvature a nudge inside the domain (their limit)."""
    def evaluate(uv):
        return surface.derivatives(uv[:, 0], uv[:, 1], 2)

    if isinstance(surface, BSplineSurface):
        mesh = tessellate.tessellate_surface(surface, resolution)
        (u0, u1), (v0, v1) = surface.domain
        centre, width = np.array([0.5 * (u0 + u1), 0.5 * (v0 + v1)]), np.array([u1 - u0, v1 - v0])
        # a trimmed mesh is no longer the grid (trimmed_mesh): its vertices are evaluated
        grid = None if getattr(surface, "trims", None) else _grid_derivatives(surface, resolution)
    elif isinstance(surface, TriangularBezier):
        mesh = tessellate.tessellate_triangular(surface, resolution)
        centre, width = np.full(2, 1.0 / 3.0), np.ones(2)
    else:
        raise InputError(f"{getattr(surface, 'name', surface)}: a shell needs a surface "
                         f"(B-spline or triangular Bezier), not {type(surface).__name__}")
    ders = grid if isinstance(surface, BSplineSurface) and grid is not None else evaluate(mesh.uv)
    collapsed = collapsed_points(ders)
    if np.any(collapsed):  # limit curvature: the curvature a step towards the centre
        uv = mesh.uv[collapsed]
        uv = uv + CURVATURE_NUDGE * width * np.sign(centre - uv)
        ders[:, :, collapsed] = evaluate(uv)
    normals = _oriented_normals(ders, mesh.normals)
    _, _, kmin, kmax = differential.curvatures(ders, normals)
    return mesh, (kmin, kmax), mesh.uv


def _grid_derivatives(surface, resolution):
    """Order-2 derivatives at tessellate_surface's vertices, in its order (iu * mv + iv)."""
    ru, rv = (resolution, resolution) if np.isscalar(resolution) else resolution
    us, _, _ = tessellate.sample_parameters(surface.knots[0], surface.degree[0], int(ru))
    vs, _, _ = tessellate.sample_parameters(surface.knots[1], surface.degree[1], int(rv))
    ders = surface.derivatives(us, vs, 2, grid=True)
    return np.ascontiguousarray(ders).reshape(3, 3, len(us) * len(vs), 3)


def _oriented_normals(ders, normals):
    """Unit normals of the (possibly nudged) derivatives, turned to agree with the mesh's."""
    own, _ = differential.unit_normals(ders[:2, :2])
    flip = np.einsum("ij,ij->i", own, normals) < 0
    own[flip] *= -1.0
    return own


def collapsed_points(ders: Derivatives) -> Mask:
    """Points where |S_u x S_v| (nearly) vanishes: collapsed edges and poles."""
    su, sv = ders[1, 0], ders[0, 1]
    scale2 = max(float(np.max(np.einsum("ij,ij->i", su, su), initial=0.0)),
                 float(np.max(np.einsum("ij,ij->i", sv, sv), initial=0.0)), 1e-300)
    return differential.norm(differential.cross(su, sv)) <= COLLAPSED_AREA * scale2


# ---------------------------------------------------------------- welding


def weld_map(vertices: Points, faces: Indices,
             relative_tolerance: float = WELD_TOLERANCE) -> Indices:
    """Representative (smallest index) of each vertex after welding coincident vertices.

    Only vertices on boundary edges of the unwelded mesh can coincide with others (seams,
    collapsed edges, shared boundaries); they are compared along a projection sorted once:
    pairs at sorted distance k are checked for k = 1, 2, ... until no pair is close along it.
    Coincident vertices are then welded along boundary edges only (`through_welded_edges`):
    edges joined to another boundary edge or collapsed (seams, shared boundaries, poles); a
    corner merely touching another surface (the teapot's handle ends on its body) stays apart.
    """
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0))) if len(vertices) else 0.0
    tolerance = relative_tolerance * max(diagonal, 1e-300)
    flat, sizes = np.ascontiguousarray(faces).reshape(-1), np.full(len(faces), faces.shape[1])
    edges = boundary_edges(flat, sizes)
    candidates = np.unique(edges)
    label = np.arange(len(vertices))
    if len(candidates) < 2:
        return label
    direction = np.array([0.5377, 0.8319, 0.1367])  # generic: few exact ties
    projection = vertices[candidates] @ direction
    order = np.argsort(projection, kind="stable")
    sorted_ids, sorted_proj = candidates[order], projection[order]
    pairs = []
    for gap in range(1, len(sorted_ids)):
        near = sorted_proj[gap:] - sorted_proj[:-gap] <= tolerance
        if not near.any():
            break
        a, b = sorted_ids[:-gap][near], sorted_ids[gap:][near]
        close = differential.norm(vertices[a] - vertices[b]) <= tolerance
        pairs.append((a[close], b[close]))
    if not pairs:
        return label
    a = np.concatenate([p[0] for p in pairs])
    b = np.concatenate([p[1] for p in pairs])
    return through_welded_edges(join(label, a, b), edges)


def join(label: Indices, a: Indices, b: Indices) -> Indices:
    """Labels after joining the pairs (a[i], b[i]): each vertex labelled with the smallest
    index of its group (minimum label propagation with pointer jumping)."""
    label = label.copy()
    while True:
        low = np.minimum(label[a], label[b])
        before = label.copy()
        np.minimum.at(label, a, low)
        np.minimum.at(label, b, low)
        label = label[label]  # pointer jumping
        if np.array_equal(label, before):
            return label


def through_welded_edges(coincident: Indices, edges: Indices) -> Indices:
    """Weld labels from coincidence labels: vertices are welded only along welded boundary
    edges, i.e. edges whose image (coincident[a], coincident[b]) is collapsed (a and b are
    joined) or shared with another boundary edge (each endpoint joined to the first endpoint of
    its key with the same image). A vertex that merely touches another surface's vertex, as
    the teapot's handle ends touch its body, keeps its own label."""
    first, second = coincident[edges[:, 0]], coincident[edges[:, 1]]
    low, high = np.minimum(first, second).astype(np.int64), np.maximum(first, second)
    _, key, counts = np.unique(low * len(coincident) + high, return_inverse=True,
                               return_counts=True)
    collapsed = low == high
    shared = (counts[key] > 1) & ~collapsed
    # shared edges: endpoint v of an edge of key k joins the anchor of (k, coincident[v])
    ends = edges[shared].reshape(-1)
    slot = np.repeat(key[shared], 2) * 2 + (coincident[ends] != np.repeat(low[shared], 2))
    anchor = np.full(2 * len(counts), len(coincident))
    np.minimum.at(anchor, slot, ends)
    a = np.concatenate([ends, edges[collapsed, 0]])
    b = np.concatenate([anchor[slot], edges[collapsed, 1]])
    return join(np.arange(len(coincident)), a, b)


def drop_repeated_corners(faces: Indices) -> tuple[Indices, Indices]:
    """Polygons of (F, k) faces with cyclically repeated corners removed (a quad at a welded
    collapsed edge becomes a triangle); polygons left with fewer than 3 corners are dropped.
    Returns (flat corner indices, sizes)."""
    keep = faces != np.roll(faces, -1, axis=1)
    sizes = keep.sum(axis=1)
    valid = sizes >= 3
    return faces[valid][keep[valid]], sizes[valid]


# ---------------------------------------------------------------- polygons


def polygon_starts(sizes: Indices) -> Indices:
    starts = np.zeros(len(sizes), dtype=np.int64)
    np.cumsum(sizes[:-1], out=starts[1:])
    return starts


def directed_edges(flat: Indices, sizes: Indices) -> Indices:
    """(E, 2) corner i -> corner i + 1 of every polygon (the last back to the first)."""
    starts = polygon_starts(sizes)
    following = np.arange(1, len(flat) + 1)
    following[starts + sizes - 1] = starts
    return np.column_stack([flat, flat[following]])


def boundary_edges(flat: Indices, sizes: Indices) -> Indices:
    """Directed edges used by one polygon only (the open boundary), in their polygon's
    direction."""
    edges = directed_edges(flat, sizes)
    if len(edges) == 0:
        return edges
    low, high = np.minimum(edges[:, 0], edges[:, 1]), np.maximum(edges[:, 0], edges[:, 1])
    keys = low.astype(np.int64) * (int(high.max()) + 1) + high  # one integer per undirected edge
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    first = np.r_[True, sorted_keys[1:] != sorted_keys[:-1]]
    last = np.r_[sorted_keys[1:] != sorted_keys[:-1], True]
    single = np.zeros(len(edges), dtype=bool)
    single[order] = first & last  # the only edge with its key
    return edges[single]


def fan_triangles(flat: Indices, sizes: Indices) -> Indices:
    """(T, 3) fan triangles of polygons (convex ones, as quads of a smooth surface are)."""
    starts = polygon_starts(sizes)
    owner = np.repeat(np.arange(len(sizes)), sizes - 2)
    step = np.arange(len(owner)) - np.repeat(polygon_starts(sizes - 2), sizes - 2) + 1
    first = starts[owner]
    return np.column_stack([flat[first], flat[first + step], flat[first + step + 1]])


def reverse_polygons(flat: Indices, sizes: Indices) -> Indices:
    """The same polygons with their corners in reverse order."""
    starts = np.repeat(polygon_starts(sizes), sizes)
    ends = np.repeat(polygon_starts(sizes) + sizes - 1, sizes)
    position = np.arange(len(flat))
    return flat[starts + ends - position]


def close_shell(flat: Indices, sizes: Indices, count: int) -> tuple[Indices, Indices, Indices]:
    """Faces of the solid for a positive thickness: the surface reversed (outward is -N), its
    offset (vertex + count) as it is (outward +N), and a wall quad (b', a', a, b) on each open
    boundary edge a -> b of the surface. Returns (flat, sizes, layer)."""
    edges = boundary_edges(flat, sizes)
    a, b = edges[:, 0], edges[:, 1]
    walls = np.column_stack([b + count, a + count, a, b]).reshape(-1)
    out_flat = np.concatenate([reverse_polygons(flat, sizes), flat + count, walls])
    out_sizes = np.concatenate([sizes, sizes, np.full(len(edges), 4)])
    layer = np.repeat(np.arange(3), [len(sizes), len(sizes), len(edges)])
    return out_flat, out_sizes, layer
