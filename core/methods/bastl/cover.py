"""A rational quadratic patch b on the unit sphere covering the Gauss image of a sub-patch:
Case 1 a small triangle around its stereographic image, Case 2 an angle with its pole at the
parabolic normal; the cover's sphere numerators, the (s, t) of given normals, its area.
Paper: Bastl et al., Algorithm 2 (Eqs. 33-35). Notes: docs/methods/bastl.md.
"""
from collections.abc import Callable
from functools import lru_cache
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ...splines.differential import cross
from ...splines.types import Array, Matrix, Points, Values
from .bernstein import (IDENTITY_TRIANGLE, _lattice, bernstein_multiply, divide_by_w,
                        quadratic_form)
from .normals import EDGES, _unit

BOUNDARY_SAMPLES = 96       # samples per patch edge for the Gauss image's outline
DENSE_SAMPLES = 2048        # samples per edge that the cover must contain (with a margin)
COVER_MARGIN = 1e-6         # margin around the samples, relative to the image's size
DIRECTIONS = 72             # support directions for the minimal enclosing triangle
AREA_RESOLUTION = 80        # lattice steps for spherical areas


@dataclass(frozen=True, eq=False)
class Cover:
    """A covering patch b of the unit sphere (Algorithm 2): the rational linear triangle
    xi = xi_h / omega, xi_h = s V0 + t V1 + w V2 (w = 1 - s - t) of the plane z . x = 0 (33) in
    its frame (e1, e2), mapped onto the sphere by the inverse stereographic projection from
    the pole z (34-35). In a piece's meta as cover.to_meta() (JSON: lists)."""
    kind: str           # 'triangle' (Case 1: V the corners) or 'angle' (Case 2: V0, V1 the rays)
    pole: Points        # z (3,)
    frame: Points       # e1, e2 (2, 3), e1 x e2 = -z
    vertices: Points    # V0, V1, V2 (3, 2) in the frame (an angle's V2: its vertex)
    omega: Values       # omega's coefficients (3,): 1, 1, 1 (a triangle), 0, 0, 1 (an angle)
    TRIANGLE_NAME: ClassVar[str] = "covering triangle"   # its (s, t) triangle, in flags

    def __post_init__(self) -> None:
        for field in ("pole", "frame", "vertices", "omega"):
            object.__setattr__(self, field, np.asarray(getattr(self, field), float))

    def to_meta(self) -> dict:
        """The cover as JSON-like meta: {'kind', 'pole', 'frame', 'vertices', 'omega'}."""
        return {"kind": self.kind, "pole": self.pole.tolist(), "frame": self.frame.tolist(),
                "vertices": self.vertices.tolist(), "omega": self.omega.tolist()}

    @classmethod
    def from_meta(cls, meta: dict) -> "Cover":
        """The cover of a piece's meta['cover'] (to_meta's dict)."""
        return cls(meta["kind"], meta["pole"], meta["frame"], meta["vertices"], meta["omega"])

    def swapped(self) -> "Cover":
        """The same cover with s and t exchanged (V0, V1 and their omegas swapped)."""
        return replace(self, vertices=self.vertices[[1, 0, 2]], omega=self.omega[[1, 0, 2]])

    def rotated(self, rotation: Matrix) -> "Cover":
        """The cover turned by a rotation R: pole R z, frame R e1, R e2 (the vertices are in
        the frame: they stay)."""
        return replace(self, pole=rotation @ self.pole, frame=self.frame @ rotation.T)


def _frame(pole):
    """Orthonormal e1, e2 of the plane z . x = 0 (33) with e1 x e2 = -z."""
    helper = np.eye(3)[np.argmin(np.abs(pole))]
    e1 = _unit(cross(pole, helper))
    return e1, cross(-pole, e1)


def stereographic(pole: Points, frame: Points, x: Points) -> Points:
    """sigma_z(x) (Eq. 34) in the plane's frame coordinates: (N, 2). With a = x . e1,
    b = x . e2 (z . e = 0): xi . e = (x . e) / (1 - x . z)."""
    x = np.atleast_2d(x)
    a, b = x @ frame[0], x @ frame[1]
    along = x @ pole
    # near the pole 1 - x . z cancels (|xi| = 2840 on Blender's torus at 16 x 20, triangle
    # 931: xi off by 1e-6, a corner's normal outside its angle); there the same point as
    # (x . e) (|x| + x . z) / |x - (x . z) z|^2, with the tangential part from the frame
    near = along > 0
    with np.errstate(all="ignore"):
        factor = np.where(near, (np.sqrt(np.einsum("ij,ij->i", x, x)) + along)
                          / (a * a + b * b), 1 / (1 - along))
    return np.column_stack([a * factor, b * factor])


def sphere_numerators(cover: Cover) -> tuple[Array, Array]:
    """b = b_n / w_b (Eq. 35 in homogeneous form) of a cover whose stereographic image is the
    rational linear triangle xi = xi_h / omega: b_n = 2 xi_h omega + z (|xi_h|^2 - omega^2),
    w_b = omega^2 + |xi_h|^2 (degree 2)."""
    bn, wb = _numerators(cover.pole, cover.frame, cover.vertices[None], cover.omega)
    return bn[:, 0], wb[:, 0]


def _numerators(z, frame, vertices, omega):
    """sphere_numerators of C covers with one pole z and frame: vertices (C, 3, 2) (the s, t, w
    corners of xi_h), omega (3,); b_n (6, C, 3), w_b (6, C)."""
    e1, e2 = frame
    xi_h = np.moveaxis(vertices[..., :1] * e1 + vertices[..., 1:] * e2, 0, 1)   # (3, C, 3)
    xi2 = quadratic_form(xi_h, 1, np.eye(3))
    om2 = bernstein_multiply(omega, 1, omega, 1)[:, None]
    bn = 2 * bernstein_multiply(xi_h, 1, omega, 1) + (xi2 - om2)[..., None] * z
    return bn, xi2 + om2


def cover_coordinates(cover: Cover, normals: Points) -> tuple[Values, Values]:
    """(s, t) in the cover's triangle of the unit normals (inverse of the cover)."""
    xi = stereographic(cover.pole, cover.frame, normals)
    v = cover.vertices
    if cover.kind == "triangle":
        st = np.linalg.solve(np.column_stack([v[0] - v[2], v[1] - v[2]]), (xi - v[2]).T).T
        return st[:, 0], st[:, 1]
    ab = np.linalg.solve(np.column_stack([v[0], v[1]]), (xi - v[2]).T).T
    total = 1 + ab[:, 0] + ab[:, 1]
    return ab[:, 0] / total, ab[:, 1] / total


def _boundary_normals(patch_normal, cluster_at=None, count=BOUNDARY_SAMPLES):
    """Unit normals along the three edges; with cluster_at (a (u, v) point on a parabolic
    line), samples crowd towards it geometrically and the point itself is left out."""
    uv = _edge_samples(count, cluster_at is not None)
    if cluster_at is not None:
        uv = uv[_away_from(uv, np.atleast_2d(cluster_at), 5e-8)]
    return _unit(patch_normal(uv[:, 0], uv[:, 1])), uv


def _away_from(uv: Points, points: Points, radius: float) -> Array:
    """Whether each sample (N, 2) is farther than `radius` from every point (K, 2): the
    distances taken only to the points within 2 radius of the sample in the coordinate along
    which the points spread most (their window in that coordinate sorted, np.searchsorted),
    the others being farther. (Every point of a window against every sample of it would be
    2048 x 17 distances on an edge lying on a parabolic line: Example 2.)"""
    axis = int(np.argmax(np.ptp(points, axis=0)))
    ordered = points[np.argsort(points[:, axis], kind="stable")]
    coordinate = ordered[:, axis]
    first = np.searchsorted(coordinate, uv[:, axis] - 2 * radius, "left")
    count = np.maximum(np.searchsorted(coordinate, uv[:, axis] + 2 * radius, "right") - first, 0)
    sample = np.repeat(np.arange(len(uv)), count)        # each (sample, point of its window)
    starts = np.cumsum(count) - count
    point = first[sample] + np.arange(len(sample)) - starts[sample]
    away = np.ones(len(uv), bool)
    away[sample[np.linalg.norm(uv[sample] - ordered[point], axis=1) <= radius]] = False
    return away


@lru_cache(maxsize=None)
def _edge_samples(count, clustered):
    """The (u, v) samples of _boundary_normals: `count` per edge (EDGES' order), with
    clustered BOUNDARY_SAMPLES more from each corner towards each other corner geometrically
    (1e-7 to 1); computed once (read-only)."""
    p = np.linspace(0.0, 1.0, count)
    parts = [np.column_stack(edge(p)) for edge in EDGES]
    if clustered:
        geometric = np.geomspace(1e-7, 1.0, BOUNDARY_SAMPLES)
        parts += [corner + geometric[:, None] * (other - corner) for corner in IDENTITY_TRIANGLE
                  for other in IDENTITY_TRIANGLE if not np.array_equal(corner, other)]
    uv = np.concatenate(parts)
    uv.flags.writeable = False
    return uv


def _support_triangle(points, normals_angles):
    """Vertices of the triangle bounded by the supporting lines with the given outward normal
    angles (or None if they do not bound a triangle), and its area."""
    (x, y), area = _support_triangles(points, np.asarray(normals_angles, float)[None])
    return (None, np.inf) if not np.isfinite(area[0]) else (np.column_stack([x[0], y[0]]),
                                                             area[0])


_PAIRS = (np.array([1, 2, 0]), np.array([2, 0, 1]))  # the lines meeting at vertex 0, 1, 2


def _support_triangles(points, normals_angles):
    """_support_triangle for B angle triples at once ((B, 3) -> vertices (B, 3, 2), areas (B,),
    inf where the lines do not bound a triangle). The supporting line with outward normal
    n = (cos a, sin a) is n . x = h, h = max_p n . p; the vertex where lines a and b meet is
    v_ab = (h_a n_b,y - h_b n_a,y, n_a,x h_b - n_b,x h_a) / D_ab, D_ab = det(n_a, n_b). The
    lines bound a triangle iff their normals positively span the plane (every angular gap
    < pi): D_12, D_20, D_01 all of one sign, none below 1e-12 (parallel lines)."""
    c, s = np.cos(normals_angles), np.sin(normals_angles)
    lines = np.stack([c, s, _support_values(points, c, s)])     # (3, B, 3): c, s, h
    (ca, sa, ha), (cb, sb, hb) = lines[:, :, _PAIRS[0]], lines[:, :, _PAIRS[1]]
    det = ca * sb - sa * cb
    bad = ~((det.min(axis=1) >= 1e-12) | (det.max(axis=1) <= -1e-12))
    if np.any(bad):
        det[bad] = 1.0                      # (their area is inf anyway)
    x, y = (ha * sb - hb * sa) / det, (ca * hb - cb * ha) / det
    area = 0.5 * np.abs((x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0])
                        - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0]))
    area[bad] = np.inf
    return (x, y), area


def _area(v):
    return 0.5 * abs((v[1, 0] - v[0, 0]) * (v[2, 1] - v[0, 1])
                     - (v[2, 0] - v[0, 0]) * (v[1, 1] - v[0, 1]))


def _support_values(points, c, s):
    """h = max over the points of (c, s) . p for each direction (c, s) (any equal shapes)."""
    # directions by points, each row's max a contiguous reduction (points by directions
    # reduced along its columns took twice as long)
    return (np.array([c.ravel(), s.ravel()]).T @ points.T).max(axis=1).reshape(c.shape)


_TRIPLES = []


def _triples():
    """The i < j < k of range(DIRECTIONS) whose normal angles positively span the plane (every
    angular gap < pi), with the determinants D_ij, D_jk, D_ki of their normals and
    2 |D_ij D_jk D_ki|: computed once."""
    if not _TRIPLES:
        i, j, k = np.meshgrid(*(np.arange(DIRECTIONS),) * 3, indexing="ij")
        keep = (i < j) & (j < k)
        i, j, k = i[keep], j[keep], k[keep]
        angles = _grid_angles()
        gaps = np.column_stack([angles[j] - angles[i], angles[k] - angles[j],
                                2 * np.pi - angles[k] + angles[i]])
        ok = np.all(gaps < np.pi - 1e-9, axis=1)
        i, j, k = i[ok], j[ok], k[ok]
        n = np.column_stack([np.cos(angles), np.sin(angles)])

        def det(a, b):
            return n[a, 0] * n[b, 1] - n[a, 1] * n[b, 0]
        d12, d23, d31 = det(i, j), det(j, k), det(k, i)
        _TRIPLES.extend([i, j, k, d12, d23, d31, 2 * np.abs(d12 * d23 * d31)])
    return _TRIPLES


def _grid_angles():
    return np.arange(DIRECTIONS) * 2 * np.pi / DIRECTIONS


def minimal_enclosing_triangle(points: Points) -> tuple[Points, Array]:
    """A small triangle around a planar point set (the projected Gauss image): the triple of
    supporting lines at DIRECTIONS outward normal angles bounding the least area (the normals
    must positively span the plane: every angular gap < pi), then a pattern search on the
    three angles (_pattern_search). Returns the vertices (3, 2) counter-clockwise."""
    angles = _grid_angles()
    h = _support_values(points, np.cos(angles), np.sin(angles))
    # area of the triangle of lines n_a . x = h_a: with D_ab = det(n_a, n_b),
    # area = (h1 D23 + h2 D31 + h3 D12)^2 / (2 |D12 D23 D31|)
    i, j, k, d12, d23, d31, denominator = _triples()
    area = (h[i] * d23 + h[j] * d31 + h[k] * d12) ** 2 / denominator
    best = np.argmin(area)
    current = np.array([angles[i[best]], angles[j[best]], angles[k[best]]])
    # the first trial grid reaching half way to the neighbouring grid angles (measured: as
    # small areas as reaching all the way, in 30 % fewer rounds)
    current, _ = _pattern_search(points, current, np.pi / DIRECTIONS / PATTERN_REACH)
    vertices, _ = _support_triangle(points, current)
    return vertices, current


PATTERN_REACH = 3            # _pattern_search's offsets: -REACH..REACH steps on each angle
PATTERN_SHRINK = 5.0         # its step divided by this when no trial triple is better
PATTERN_ROUNDS = 60          # at most this many rounds
# its smallest step: the least area is then within 1e-4 of the limit of the search (measured
# 1e-5 to 8e-5 relative on random point sets against a smallest step of 1e-6, for half the
# rounds), and the triangle is widened around the samples anyway (_widen_triangle)
PATTERN_SMALLEST = 1e-4
_OFFSETS = np.arange(-PATTERN_REACH, PATTERN_REACH + 1, dtype=float)
_GRID = np.stack(np.meshgrid(*(np.arange(len(_OFFSETS)),) * 3, indexing="ij"),
                 axis=-1).reshape(-1, 3)      # (7^3, 3): the offset index of each angle
_CENTRE = len(_GRID) // 2                      # the row of offsets (0, 0, 0)


def _pattern_search(points: Points, current: Array, step: float,
                    smallest: float = PATTERN_SMALLEST) -> tuple[Array, float]:
    """The local refinement of minimal_enclosing_triangle: a pattern (grid) search on the
    three normal angles. Each round evaluates every triple current + step (i, j, k), i, j, k
    in -REACH..REACH, at once: the support values h of its 3 (2 REACH + 1) distinct angles,
    then each triple's area by the closed form (h_a D_bc + h_b D_ca + h_c D_ab)^2 /
    (2 D_ab D_bc D_ca), D_ab = sin(angle_b - angle_a) (counter-clockwise: all > 0, else the
    lines bound no triangle). It moves to the least area; when that is the current triple
    itself the step shrinks PATTERN_SHRINK times, down to `smallest` (a pattern search:
    Hooke and Jeeves, J. ACM 8, 1961, with a full grid of trial moves; ties keep the current
    triple). Returns the angles and the last step at which they were the best of their grid."""
    settled = step
    for _ in range(PATTERN_ROUNDS):
        if step <= smallest:
            break
        trial = current[:, None] + step * _OFFSETS[None]                     # (3, 7)
        h = _support_values(points, np.cos(trial), np.sin(trial))           # (3, 7)
        # the triples as a (7, 7, 7) grid by broadcasting: angle a along axis 0, b 1, c 2
        a, b, c = trial[0][:, None, None], trial[1][None, :, None], trial[2][None, None, :]
        dab, dbc, dca = np.sin(b - a), np.sin(c - b), np.sin(a - c)
        valid = (dab > 1e-12) & (dbc > 1e-12) & (dca > 1e-12)
        numerator = (h[0][:, None, None] * dbc + h[1][None, :, None] * dca
                     + h[2][None, None, :] * dab) ** 2
        area = np.where(valid, numerator / np.where(valid, 2 * dab * dbc * dca, 1.0),
                        np.inf).ravel()
        best = int(np.argmin(area))
        if not area[best] < area[_CENTRE]:
            best = _CENTRE
        at = _GRID[best]
        current = trial[np.arange(3), at]
        if np.all(_OFFSETS[at] == 0):
            settled, step = step, step / PATTERN_SHRINK
    return current, settled


def _turn(vertices):
    """(v1 - v0) x (v2 - v0) of a 2-D triangle: > 0 counter-clockwise (np.cross of 2-D vectors
    is deprecated since numpy 2)."""
    a, b = vertices[1] - vertices[0], vertices[2] - vertices[0]
    return a[0] * b[1] - a[1] * b[0]


def _widen_triangle(vertices, angles, points, margin):
    """Push each side of the triangle out to contain `points` with `margin` to spare."""
    n = np.column_stack([np.cos(angles), np.sin(angles)])
    h = _support_values(points, n[:, 0], n[:, 1]) + margin
    out = []
    for a, b in ((1, 2), (2, 0), (0, 1)):
        out.append(np.linalg.solve(np.array([n[a], n[b]]), [h[a], h[b]]))
    return np.array(out)


CAP_SET = 12                # points added per round of _cap_centre's search
CAP_ROUNDS = 30             # at most this many rounds


@lru_cache(maxsize=None)
def _cap_subsets(count: int) -> tuple[Array, Array]:
    """The index pairs and triples of range(count) (_cap_centre's candidate rims)."""
    index = np.arange(count)
    i, j, k = np.meshgrid(index, index, index, indexing="ij")
    triples = np.column_stack([i[(i < j) & (j < k)], j[(i < j) & (j < k)], k[(i < j) & (j < k)]])
    i, j = np.meshgrid(index, index, indexing="ij")
    return triples, np.column_stack([i[i < j], j[i < j]])


def _smallest_cap(points: Points, towards: Points) -> tuple[Points, Array]:
    """The smallest spherical cap around a few unit points (K, 3): it is fixed by two points
    on its rim (centre unit(p + q)) or three (centre the unit normal of their plane, on the
    side of `towards`), so every such cap is formed at once and the one whose least value
    min(points . c) is largest is it. Returns its centre and the points on its rim."""
    triples, pairs = _cap_subsets(len(points))
    p, q, r = (points[triples[:, axis]] for axis in range(3))
    normal = cross(q - p, r - p)
    normal *= np.where(normal @ towards < 0, -1.0, 1.0)[:, None]
    candidates = np.vstack([normal, points[pairs[:, 0]] + points[pairs[:, 1]], points])
    length = np.linalg.norm(candidates, axis=1)
    keep = length > 1e-12
    candidates = candidates[keep] / length[keep, None]
    values = candidates @ points.T
    best = int(np.argmax(values.min(axis=1)))
    rim = np.flatnonzero(values[best] <= values[best].min() + 1e-12)
    return candidates[best], rim


def _cap_centre(normals: Points, start: Points) -> Points:
    """A direction c with a large min(normals . c): the best of the start, the mean and the
    centre of the smallest spherical cap containing the normals. That cap is an LP-type
    problem (fixed by 2 or 3 points on its rim, like Welzl's smallest enclosing circle),
    solved by Clarkson-style rounds: the smallest cap of a few points (_smallest_cap: the
    last round's rim and the CAP_SET normals least along the last centre), until no normal
    lies outside it. Each round's cap is larger than the last (a violator joins its points),
    so the rounds end."""
    mean = _unit(normals.mean(axis=0))
    centre, rim_points = mean, normals[:0]
    for _ in range(CAP_ROUNDS):
        along = normals @ centre
        lowest = normals[np.argsort(along)[:CAP_SET]]
        if len(rim_points) and along.min() >= np.min(rim_points @ centre) - 1e-12:
            break
        chosen = np.vstack([rim_points, lowest])
        centre, rim = _smallest_cap(chosen, mean)
        rim_points = chosen[rim[:3]]
    options = [start, mean, centre]
    return max(options, key=lambda x: np.min(normals @ x))


def _triangle_cover(sub_normal, centre_normal, boundary=None):
    """Case 1 of Algorithm 2: the pole z opposite the Gauss image (-N(1/3, 1/3), or the
    centre of a smaller cap around the boundary normals), circumscribed triangle of Omega.
    None when the Gauss image is not well inside one hemisphere (the patch must be split).
    boundary: count -> unit normals of the image's outline (default: the three edges')."""
    normals = _boundary_normals(sub_normal)[0] if boundary is None else boundary(
        BOUNDARY_SAMPLES)
    centre = _cap_centre(normals, centre_normal)
    if np.min(normals @ centre) <= 0.05:
        return None
    pole = -centre
    frame = _frame(pole)
    xi = stereographic(pole, frame, normals)
    vertices, angles = minimal_enclosing_triangle(xi)
    dense = (_boundary_normals(sub_normal, count=DENSE_SAMPLES)[0] if boundary is None
             else boundary(DENSE_SAMPLES))
    size = np.ptp(xi, axis=0).max()
    vertices = _widen_triangle(vertices, angles, np.concatenate([xi, stereographic(
        pole, frame, dense)]), COVER_MARGIN * size + 1e-12)
    # B must not reach the antipodes -Gamma: they lie beyond radius 1 / max|xi|
    if np.max(np.linalg.norm(vertices, axis=1)) * np.max(np.linalg.norm(xi, axis=1)) >= 0.98:
        return None
    if _turn(vertices) < 0:
        vertices = vertices[[1, 0, 2]]
    return Cover("triangle", pole, np.array(frame), vertices, [1.0, 1.0, 1.0])


def _asymptotic_directions(a, contact_points, inward):
    """Directions (in the plane of the pole) in which the stereographic image runs to
    infinity near the parabolic contact: dN along `inward` at each contact point."""
    u, v = contact_points[:, 0], contact_points[:, 1]
    au = 2 * a["20"] * u[:, None] + a["11"] * v[:, None] + a["10"]
    av = a["11"] * u[:, None] + 2 * a["02"] * v[:, None] + a["01"]
    dau = 2 * a["20"] * inward[0] + a["11"] * inward[1]   # derivative of a_u along inward
    dav = a["11"] * inward[0] + 2 * a["02"] * inward[1]
    n = cross(au, av)
    dn = cross(dau, av) + cross(au, dav)
    unit = _unit(n)
    return dn - np.sum(dn * unit, axis=1)[:, None] * unit  # d(n/|n|) up to a positive factor


def _angle_cover(sub_normal, a, contact, d_matrix, singular=None, extra=None):
    """Case 2 of Algorithm 2: the pole at the parabolic normal z (the singular vertex of the
    Gauss image), Omega covered by an angle. Candidates: the paper's angle (vertex shared with
    Omega, rays at Omega's extreme directions seen from it) and the asymptotic directions
    widened by 25 pairs of margins with the vertex that just contains the samples. Admissible:
    opening < pi, both rays on the side of the parabolic conic's tangent where Omega runs off
    (so b^T D b / (1 - s - t) has no zero on s + t = 1), no antipode of the image inside.
    Chosen: one on which b^T D b keeps its sign (positive weights), then the least spherical
    area. None when no angle is admissible (the patch must be split).
    singular: a corner ((u, v)) where a_u x a_v = 0, its samples left out and the paper's
    angle (its vertex that corner's image) not tried; extra: unit normals added to the
    outline's samples (that corner's arc of limit normals, exact_poles.corner_arc)."""
    points = contact["points"]
    pole = _unit(sub_normal(points[:1, 0], points[:1, 1]))[0]
    frame = _frame(pole)
    left_out = points if singular is None else np.vstack([points, np.atleast_2d(singular)])
    normals, _ = _boundary_normals(sub_normal, cluster_at=left_out, count=DENSE_SAMPLES)
    if extra is not None:
        normals = np.concatenate([normals, extra])
    xi = stereographic(pole, frame, normals[normals @ pole < 1 - 1e-15])
    inward = np.array([1 / 3, 1 / 3]) - points.mean(axis=0)
    w = _asymptotic_directions(a, points, inward)
    w2 = np.column_stack([w @ frame[0], w @ frame[1]])
    ref = _unit(w2.mean(axis=0))
    rel = np.arctan2(ref[0] * w2[:, 1] - ref[1] * w2[:, 0], w2 @ ref)
    base = np.arctan2(ref[1], ref[0])
    grad = np.array([frame[0] @ (d_matrix + d_matrix.T) @ pole,
                     frame[1] @ (d_matrix + d_matrix.T) @ pole])
    sign = np.sign(grad @ ref)
    margins = np.radians([0.5, 4, 12, 25, 45])
    candidates = [(base + rel.min() - lo, base + rel.max() + hi, None)
                  for lo in margins for hi in margins]
    if contact["edge"] and singular is None:
        # the paper's angle: the vertex shared with Omega (the image of the non-parabolic
        # vertex), rays at the extreme directions of Omega seen from it
        corner = [c for c in IDENTITY_TRIANGLE
                  if np.min(np.linalg.norm(points - c, axis=1)) > 1e-9][0]
        apex = stereographic(pole, frame, _unit(sub_normal(corner[:1], corner[1:])))[0]
        seen = xi - apex
        seen = seen[np.linalg.norm(seen, axis=1) > 1e-9 * (1 + np.linalg.norm(apex))]
        rel_seen = np.arctan2(ref[0] * seen[:, 1] - ref[1] * seen[:, 0], seen @ ref)
        lo = min(rel_seen.min(), rel.min()) - 1e-6
        hi = max(rel_seen.max(), rel.max()) + 1e-6
        candidates.insert(0, (base + lo, base + hi, apex))
    # (the image's coordinates as contiguous columns: reductions along the rows of an (N, 2)
    # array are several times slower)
    x, y = xi[:, 0].copy(), xi[:, 1].copy()
    squared = x * x + y * y
    finite = squared < 1e6                                  # |xi| < 1e3
    size = max(float(np.ptp(x[finite])), float(np.ptp(y[finite])), 1e-9) if np.any(
        finite) else 1.0
    # the antipodes -Gamma (at -xi / |xi|^2) must stay outside
    anti = -xi / squared[:, None]
    vertices = _admissible_angles(candidates, xi, anti, size, grad, sign)
    if vertices is None:
        return None
    # prefer covers on which b^T D b keeps one sign (positive weights, one piece)
    bn, wb = _numerators(pole, frame, vertices, np.array([0.0, 0.0, 1.0]))
    q, _ = divide_by_w(quadratic_form(bn, 2, d_matrix), 4)
    definite = np.all(q > 0, axis=0) | np.all(q < 0, axis=0)
    # the spherical area decides among the definite ones (among all when none is): only
    # theirs is measured, in candidate order (the first of equal areas kept)
    group = np.flatnonzero(definite) if np.any(definite) else np.arange(len(vertices))
    areas = np.sum(_sphere_jacobian(vertices[group], np.array([0.0, 0.0, 1.0]), *_lattice(30)),
                   axis=0)
    best = group[int(np.argmin(areas))]
    return Cover("angle", pole, np.array(frame), vertices[best], [0.0, 0.0, 1.0])


def _admissible_angles(candidates, xi, anti, size, grad, sign):
    """The admissible angle covers among the candidates (lo, hi, apex), in their order, as
    vertices (C, 3, 2): e1, e2 (the rays at angles lo, hi) and the vertex; None if none is.
    All candidates are tested at once."""
    lo = np.array([c[0] for c in candidates])
    hi = np.array([c[1] for c in candidates])
    e1 = np.column_stack([np.cos(lo), np.sin(lo)])
    e2 = np.column_stack([np.cos(hi), np.sin(hi)])
    # opening < pi; the edge s + t = 1 must stay off the parabolic conic: z^T D (s e1 + t e2)
    # one sign
    keep = (hi - lo < np.pi - 1e-3) & (sign != 0) & (np.sign(e1 @ grad) == sign) & \
        (np.sign(e2 @ grad) == sign)
    if not np.any(keep):
        return None
    index = np.flatnonzero(keep)
    e1, e2, lo, hi = e1[index], e2[index], lo[index], hi[index]
    basis = np.stack([e1, e2], axis=-1)                       # (C, 2, 2): columns e1, e2
    # oblique coordinates x = (a, b) of points x = a e1 + b e2: the inverse of the basis
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    inverse = np.stack([np.column_stack([e2[:, 1], -e2[:, 0]]),
                        np.column_stack([-e1[:, 1], e1[:, 0]])], axis=1) / det[:, None, None]
    lowest = _oblique(xi, inverse).min(axis=0)     # the image's least oblique coordinates
    corner = lowest.copy()
    for row, k in enumerate(index):
        if candidates[k][2] is not None:        # the paper's angle: its vertex given
            corner[row] = inverse[row] @ candidates[k][2]
    # the margin also covers the rounding of xi near the vertex: d xi / d N ~ |xi|^2 / 2,
    # a normal rounded at 5e-16 moves xi by 5e-16 |xi|^2, an oblique coordinate by that
    # over the sine of the opening (Blender's torus at 16 x 20, triangle 1056: |xi| 5090,
    # an opening of 3e-4, its corner's normal 1.7e-9 outside in t)
    spans = (basis @ corner[..., None])[..., 0]
    margin = COVER_MARGIN * size + 1e-15 * (1 + np.sum(spans ** 2, axis=1)) / np.sin(hi - lo)
    vertex = corner - margin[:, None]               # the vertex in oblique coordinates
    # the image inside the angle (its coordinates from the vertex >= 0: the least ones are
    # lowest - vertex), the antipodes not
    low = lowest - vertex
    ok = np.all(low >= -1e-9 * size, axis=1)
    # samples within that tolerance outside: the vertex moved back past them (Blender's
    # torus at 16 x 20, triangles 931, 1056: a corner's normal 1e-10 outside its angle)
    vertex = vertex + 2 * np.minimum(low, 0.0)
    # no antipode inside: all lie within `reach` of the origin, so only an angle coming that
    # close can hold one (the distance to the angle: 0 with the origin inside, else to the
    # nearer ray) and only those are tested point by point
    reach = np.sqrt(np.max(np.sum(anti * anti, axis=1), initial=0.0))
    tested = np.flatnonzero(ok & (_origin_distance(basis, vertex, e1, e2) <= 2 * reach + 1e-12))
    from_vertex = _oblique(anti, inverse[tested]) - vertex[tested]       # (N, tested, 2)
    ok[tested] &= ~np.any((from_vertex[..., 0] > 0) & (from_vertex[..., 1] > 0), axis=0)
    if not np.any(ok):
        return None
    vertex = (basis @ vertex[..., None])[..., 0]
    return np.stack([e1[ok], e2[ok], vertex[ok]], axis=1)


def _oblique(points, inverse):
    """Oblique coordinates (N, C, 2) of points (N, 2) in C bases given by their inverses
    (C, 2, 2): one matrix product for all (a stack of C small ones is slower)."""
    product = points @ np.swapaxes(inverse, 1, 2).transpose(1, 0, 2).reshape(2, -1)
    return product.reshape(len(points), len(inverse), 2)


def _origin_distance(basis, oblique, e1, e2):
    """Distance from the origin to each angle {V + a e1 + b e2: a, b >= 0} (C angles: basis
    (C, 2, 2) of columns e1, e2 (unit), V by its oblique coordinates (C, 2)): 0 where the
    origin's oblique coordinates from V are >= 0 (inside), else the distance to the nearer
    ray V + t e, t = max(0, -V . e)."""
    apex = (basis @ oblique[..., None])[..., 0]
    inside = np.all(oblique <= 0, axis=1)
    ray = [np.linalg.norm(apex + np.maximum(0.0, -np.sum(apex * e, axis=1))[:, None] * e, axis=1)
           for e in (e1, e2)]
    return np.where(inside, 0.0, np.minimum(*ray))


def _sphere_jacobian(vertices, omega, s, t):
    """|b_s x b_t| at (s, t) of covers b with these vertices (C, 3, 2) and omega (3,): the
    inverse stereographic projection (34-35) is conformal with factor 2 / (1 + |xi|^2), and
    xi = xi_h / omega is a projective map of the (s, t) triangle with Jacobian
    det[P0, P1, P2] / omega^3 (P_i = (V_i, omega_i)), so |b_s x b_t| =
    4 |det P| |omega| / (omega^2 + |xi_h|^2)^2. Values (len(s), C)."""
    bary = np.column_stack([s, t, 1.0 - s - t])
    xi_h = (bary @ vertices.transpose(1, 0, 2).reshape(3, -1)).reshape(len(s), -1, 2)
    om = bary @ omega
    homogeneous = np.concatenate([vertices, np.broadcast_to(
        omega[None, :, None], vertices.shape[:2] + (1,))], axis=2)         # (C, 3, 3)
    det = np.abs(np.linalg.det(homogeneous))
    return 4 * det * np.abs(om)[:, None] / (om[:, None] ** 2 + np.sum(xi_h ** 2, axis=2)) ** 2


def sphere_area(cover: Cover, inside: Callable[[Values, Values], Values] | None = None,
                resolution: int = AREA_RESOLUTION) -> float:
    """Spherical area of the covering patch b (midpoint rule on a lattice of equal
    sub-triangles), or of its part where inside(s, t) holds."""
    s, t = _lattice(resolution)
    jac = _area_elements(cover, resolution)
    if inside is not None:
        jac = jac * inside(s, t)
    return float(np.sum(jac) * 0.5 / resolution ** 2)


def _area_elements(cover, resolution):
    """|b_s x b_t| of the covering patch at the centroids _lattice(resolution)."""
    return _sphere_jacobian(cover.vertices[None], cover.omega, *_lattice(resolution))[:, 0]
