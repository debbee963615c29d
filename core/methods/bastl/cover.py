"""A rational quadratic patch b on the unit sphere covering the Gauss image of a sub-patch:
Case 1 a small triangle around its stereographic image, Case 2 an angle with its pole at the
parabolic normal; the cover's sphere numerators, the (s, t) of given normals, its area.
Paper: Bastl et al., Algorithm 2 (Eqs. 33-35). Notes: docs/methods/bastl.md.
"""
import math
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
    """sigma_z(x) (Eq. 34) in the plane's frame coordinates: (N, 2)."""
    x = np.atleast_2d(x)
    xi = pole + (x - pole) / (1 - x @ pole)[:, None]
    plane = np.column_stack([xi @ frame[0], xi @ frame[1]])
    # near the pole 1 - x . z cancels (|xi| = 2840 on Blender's torus at 16 x 20, triangle
    # 931: xi off by 1e-6, a corner's normal outside its angle); there the same point as
    # (x . e) (|x| + x . z) / |x - (x . z) z|^2, with the tangential part from the frame
    a, b = x @ frame[0], x @ frame[1]
    along = x @ pole
    near = along > 0
    if np.any(near):
        tangential = a[near] ** 2 + b[near] ** 2
        with np.errstate(all="ignore"):
            factor = (np.linalg.norm(x[near], axis=1) + along[near]) / tangential
        plane[near] = np.column_stack([a[near] * factor, b[near] * factor])
    return plane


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


def _away_from(uv, points, radius):
    """Whether each sample (N, 2) is farther than `radius` from every point (K, 2): the
    distances taken only for the samples within 2 radius of a point in the coordinate along
    which the points spread most (sorted, np.searchsorted), the others being farther."""
    axis = int(np.argmax(np.ptp(points, axis=0)))
    coordinate = np.sort(points[:, axis])
    near = np.flatnonzero(np.searchsorted(coordinate, uv[:, axis] + 2 * radius, "right")
                          > np.searchsorted(coordinate, uv[:, axis] - 2 * radius, "left"))
    away = np.ones(len(uv), bool)
    away[near] = np.all(np.linalg.norm(uv[near, None] - points[None], axis=2) > radius, axis=1)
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
    must positively span the plane: every angular gap < pi), then a local search on the three
    angles with halving steps. Returns the vertices (3, 2) counter-clockwise."""
    angles = _grid_angles()
    h = _support_values(points, np.cos(angles), np.sin(angles))
    # area of the triangle of lines n_a . x = h_a: with D_ab = det(n_a, n_b),
    # area = (h1 D23 + h2 D31 + h3 D12)^2 / (2 |D12 D23 D31|)
    i, j, k, d12, d23, d31, denominator = _triples()
    area = (h[i] * d23 + h[j] * d31 + h[k] * d12) ** 2 / denominator
    best = np.argmin(area)
    current = np.array([angles[i[best]], angles[j[best]], angles[k[best]]])
    _, best_area = _support_triangle(points, current)
    current, _ = _angle_search(points, current, best_area, np.pi / DIRECTIONS)
    vertices, _ = _support_triangle(points, current)
    return vertices, current


_MOVES = [(axis, sign) for axis in range(3) for sign in (1, -1)]
_MOVE_AXES = np.array([axis for axis, _ in _MOVES])
_MOVE_SIGNS = np.array([float(sign) for _, sign in _MOVES])
_MOVE_POSITIONS = np.arange(len(_MOVES))
SEARCH_BATCH = 24           # trial triples of _angle_search evaluated together


def _angle_search(points, current, best_area, step, smallest=1e-6):
    """The local search of minimal_enclosing_triangle: rounds over the moves 'angle `axis`
    by `sign` step' taken in turn, each taken when it lessens the area (later moves of the
    round start from it); a round with none halves the step, down to `smallest`. The moves
    are those of that sequential search exactly; they are evaluated SEARCH_BATCH at a time
    (_support_triangles): the batch follows the sequence as if no move succeeded (the rest
    of the round, then whole rounds at halving steps), and goes on from its first success."""
    position, improved = 0, False          # the next move of the round at `step`
    while step > smallest:
        # the rest of this round at `step`, again at `step` if it had a success, then rounds at
        # halving steps (exact: halving a double is exact), as long as the step > smallest
        rounds = [step] + ([step] if improved else [])
        while rounds[-1] / 2 > smallest and 6 * len(rounds) - position < SEARCH_BATCH:
            rounds.append(rounds[-1] / 2)
        pos = np.concatenate([_MOVE_POSITIONS[position:]] + [_MOVE_POSITIONS] * (len(rounds) - 1))
        at = np.repeat(rounds, 6)[position:]
        trials = np.repeat(current[None], len(pos), axis=0)
        trials[np.arange(len(pos)), _MOVE_AXES[pos]] += _MOVE_SIGNS[pos] * at
        _, areas = _support_triangles(points, trials)
        hits = np.flatnonzero(areas < best_area)
        if not len(hits):
            step, position, improved = rounds[-1] / 2, 0, False
            continue
        first = hits[0]
        step, current, best_area, improved = float(at[first]), trials[first], areas[first], True
        position = int(pos[first]) + 1
        if position == len(_MOVES):
            position, improved = 0, False   # a round with a success: again at this step
    return current, best_area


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


def _cap_centre(normals, start):
    """A direction c with a large min(normals . c): the best of the start, the mean and a
    Badoiu-Clarkson iteration towards the farthest normal (smallest enclosing cap)."""
    options = [start, _unit(normals.mean(axis=0))]
    rows = normals.tolist()
    cx, cy, cz = options[-1].tolist()
    # c <- unit(c + (far - c) / (step + 1)) in plain floats (the same operations as on arrays)
    for step in range(1, 200):
        fx, fy, fz = rows[int(np.argmin(normals @ np.array([cx, cy, cz])))]
        cx, cy, cz = cx + (fx - cx) / (step + 1), cy + (fy - cy) / (step + 1), \
            cz + (fz - cz) / (step + 1)
        length = math.sqrt(cx * cx + cy * cy + cz * cz)
        cx, cy, cz = cx / length, cy / length, cz / length
    options.append(np.array([cx, cy, cz]))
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
    finite = np.linalg.norm(xi, axis=1) < 1e3
    size = max(np.ptp(xi[finite], axis=0).max(), 1e-9) if np.any(finite) else 1.0
    # the antipodes -Gamma (at -xi / |xi|^2) must stay outside
    anti = -xi / np.sum(xi * xi, axis=1)[:, None]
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
    ok[tested] &= ~np.any(np.all(_oblique(anti, inverse[tested]) - vertex[tested] > 0, axis=2),
                          axis=0)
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
