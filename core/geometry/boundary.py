"""The common boundary of two surfaces: which edges coincide, how their parameters match, whether
they join G1, and how large the gap and the crease between two (offset) surfaces are there.

Satoh et al., Sec. 3.1 / 3.3.1: the pair method works on two surfaces adjoining along a common
boundary, one edge of each; Sec. 2: the baselines open gaps or creases there, which
`measure_join` measures for the results and the inspection painting.

An edge is (direction, side): `direction` is the parameter held FIXED on it (0: u, 1: v) and
`side` 0 / 1 its value at the start / end of the domain, so (0, 1) is the edge u = u1 (running
along v) and (1, 0) the edge v = v0 (running along u). The running parameter is called t.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..splines import basis
from ..splines.bspline import BSplineCurve, BSplineSurface, bounding_box_diagonal
from ..splines.differential import cross, norm
from ..errors import InputError
from ..splines.types import ArrayLike, Derivatives, Interval, Parameters, Points, Values

Edge = tuple[int, int]  # (direction held fixed: 0 u, 1 v; side: 0 start, 1 end of the domain)
EDGES = ((0, 0), (0, 1), (1, 0), (1, 1))
DEFAULT_RELATIVE_TOLERANCE = 1e-6  # coincidence tolerance: this fraction of the model size
BOUNDARY_SAMPLES = 201             # samples along an edge when looking for the common boundary
SEED_SAMPLES = 512                 # dense samples of the other edge for the Newton start values
REPORT_SAMPLES = 33                # samples along an edge for the distance an error reports
NEWTON_STEPS = 30


@dataclass
class CommonBoundary:
    """Edge `edge_a` of a coincides with edge `edge_b` of b (each (direction, side)).

    samples_a: t values along a's edge; samples_b: the matching t on b's edge (the nearest
    points, Newton polished); reversed: t runs the other way on b; max_distance: the largest
    distance between matched points (both ways); domain_a / domain_b: the edges' t intervals.
    """
    edge_a: tuple
    edge_b: tuple
    reversed: bool
    samples_a: np.ndarray
    samples_b: np.ndarray
    max_distance: float
    domain_a: tuple = (0.0, 1.0)
    domain_b: tuple = (0.0, 1.0)
    tolerance: float = 0.0

    def swapped(self) -> CommonBoundary:
        """The same boundary seen from b (for measuring or painting b's side)."""
        order = slice(None, None, -1) if self.reversed else slice(None)
        return CommonBoundary(self.edge_b, self.edge_a, self.reversed, self.samples_b[order],
                              self.samples_a[order], self.max_distance, self.domain_b,
                              self.domain_a, self.tolerance)


@dataclass
class JoinFigures:
    """Gap and crease between two surfaces along their common boundary, at `points` on a's edge.

    gap[i]: distance from points[i] to the nearest point of b's edge; crease_deg[i]: angle of
    the unit normals (S_u x S_v) of a and b there; params_a / params_b: (m, 2) (u, v) of the
    matched points; max_gap also counts b's edge against a's (both ways).
    """
    max_gap: float
    max_crease_deg: float
    gap: np.ndarray
    crease_deg: np.ndarray
    points: np.ndarray
    params_a: np.ndarray
    params_b: np.ndarray


# ---------------------------------------------------------------- edges as curves

def edge_label(edge: Edge) -> str:
    direction, side = edge
    return f"{'uv'[direction]}={'01'[side]}"


def edge_domain(surface: BSplineSurface, edge: Edge) -> Interval:
    """The interval of the running parameter t of an edge."""
    return surface.domain[1 - edge[0]]


def edge_parameters(surface: BSplineSurface, edge: Edge,
                    t: ArrayLike) -> tuple[Parameters, Parameters]:
    """(u, v) arrays of the points t of an edge."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    direction, side = edge
    fixed = np.full_like(t, surface.domain[direction][side])
    return (fixed, t) if direction == 0 else (t, fixed)


def edge_curve(surface: BSplineSurface, edge: Edge) -> BSplineCurve:
    """The edge as a curve in t: S(u0, t) = sum_j (sum_i N_i(u0) w_ij P_ij) N_j(t) / (...), so
    its homogeneous control points are the net contracted with the basis values at the fixed
    parameter (exact, clamped or not)."""
    direction, side = edge
    fixed = surface.domain[direction][side]
    values = basis.basis_matrix(surface.knots[direction], surface.degree[direction], [fixed])[0, 0]
    hom = np.tensordot(values, np.moveaxis(surface.homogeneous(), direction, 0), axes=(0, 0))
    weights = hom[:, 3] if surface.rational else None
    return BSplineCurve(surface.degree[1 - direction], surface.knots[1 - direction],
                        hom[:, :3] / hom[:, 3:], weights,
                        name=f"{surface.name} {edge_label(edge)}")


def edge_derivatives(surface: BSplineSurface, edge: Edge, t: ArrayLike,
                     order: int = 0) -> Derivatives:
    """Point and t-derivatives of the edge curve: (order + 1, m, 3)."""
    return edge_curve(surface, edge).derivatives(np.atleast_1d(t), order)


def model_size(*surfaces: BSplineSurface) -> float:
    """The diagonal of the bounding box of the control points (the length tolerances scale
    with; 1.0 for a model of no extent)."""
    return bounding_box_diagonal(*surfaces) or 1.0


def nearest_on_edge(surface: BSplineSurface, edge: Edge, points: ArrayLike,
                    t0: ArrayLike | None = None) -> tuple[Parameters, Values]:
    """t of the nearest point of an edge to each point, and the distance (nearest_on_curve)."""
    return nearest_on_curve(edge_curve(surface, edge), points, t0)


def nearest_on_curve(curve: BSplineCurve, points: ArrayLike,
                     t0: ArrayLike | None = None) -> tuple[Parameters, Values]:
    """t of the nearest point of a curve to each point: dense seeds (or t0), then Newton's
    method on d/dt |C(t) - p|^2 / 2 = C'.(C - p) = 0 (step g / (C'.C' + C''.(C - p)), the
    gradient step where that is not positive), clamped to the domain. Returns (t, distance)."""
    points = np.asarray(points, dtype=float)
    lo, hi = curve.domain
    if t0 is None:
        seeds = np.linspace(lo, hi, SEED_SAMPLES)
        dense = curve.evaluate(seeds)
        d2 = ((points[:, None, :] - dense[None, :, :]) ** 2).sum(axis=2)
        t = seeds[np.argmin(d2, axis=1)]
    else:
        t = np.asarray(t0, dtype=float).copy()
    for _ in range(NEWTON_STEPS):
        c, c1, c2 = curve.derivatives(t, 2)
        r = c - points
        g = np.einsum("ij,ij->i", r, c1)
        speed2 = np.einsum("ij,ij->i", c1, c1)
        h = speed2 + np.einsum("ij,ij->i", r, c2)
        h = np.where(h > 0, h, speed2 + 1e-300)
        t_new = np.clip(t - g / h, lo, hi)
        settled = np.max(np.abs(t_new - t), initial=0.0) <= 1e-14 * (hi - lo)
        t = t_new
        if settled:
            break
    return t, norm(curve.evaluate(t) - points)


# ---------------------------------------------------------------- finding the common boundary

def _curve_edges(surface, tol):
    """{edge: curve} of the edges that are curves, not collapsed to a point (a pole is no
    boundary curve)."""
    curves = {}
    for edge in EDGES:
        curve = edge_curve(surface, edge)
        pts = curve.evaluate(np.linspace(*curve.domain, 33))
        if norm(np.diff(pts, axis=0)).sum() > tol:
            curves[edge] = curve
    return curves


def collapsed_edges(surface: BSplineSurface, tolerance: float | None = None) -> list[Edge]:
    """The edges of a surface collapsed to a point within `tolerance` (a length; default 1e-6
    of its size): its poles, no boundary curves."""
    tol = _tolerance(surface, surface, tolerance)
    curves = _curve_edges(surface, tol)
    return [edge for edge in EDGES if edge not in curves]


def _match(curve_a, curve_b, samples=BOUNDARY_SAMPLES):
    """How curve_a lies on curve_b: (t_a, t_b, distance a->b, distance b->a) on `samples`
    points of each."""
    t_a = np.linspace(*curve_a.domain, samples)
    t_b, dist_ab = nearest_on_curve(curve_b, curve_a.evaluate(t_a))
    _, dist_ba = nearest_on_curve(curve_a, curve_b.evaluate(np.linspace(*curve_b.domain, samples)))
    return t_a, t_b, float(dist_ab.max()), float(dist_ba.max())


def _orient(a, edge_a, b, edge_b, t_a, t_b):
    """reversed, and t_b with its ends put on b's edge ends (a closed edge's seam point matches
    both ends): InputError when the matched parameters do not run monotonically."""
    lo, hi = edge_domain(b, edge_b)
    # the direction most inner steps take (the end samples of a closed edge may sit at either
    # end of b's domain, so they do not vote)
    inner_steps = np.diff(t_b[1:-1])
    reversed_ = bool(np.sum(np.sign(inner_steps)) < 0)
    t_b = t_b.copy()
    t_b[0], t_b[-1] = (hi, lo) if reversed_ else (lo, hi)
    steps = np.diff(t_b) * (-1.0 if reversed_ else 1.0)
    if np.any(steps < -1e-9 * (hi - lo)):
        raise InputError(_not_together(a, edge_a, b, edge_b,
                                       "their parameters do not run together"))
    return reversed_, t_b


def _not_together(a, edge_a, b, edge_b, why):
    return (f"surfaces {a.name} and {b.name}: edges {a.name} {edge_label(edge_a)} and {b.name} "
            f"{edge_label(edge_b)} coincide as point sets but {why} (closed boundaries with "
            f"their seams at different places, or edges that overlap only in part, are not "
            f"supported)")


def _ends_match(curve_a, curve_b, tol):
    """Whether the end points of two edges coincide (same or reversed order): a full common
    edge needs it, and it is cheap to check before the dense matching."""
    ends_a = curve_a.evaluate(np.array(curve_a.domain))
    ends_b = curve_b.evaluate(np.array(curve_b.domain))
    same = norm(ends_a - ends_b).max()
    flipped = norm(ends_a - ends_b[::-1]).max()
    return min(same, flipped) <= tol


def seams(surface: BSplineSurface, tolerance: float | None = None) -> list[CommonBoundary]:
    """The common boundaries of a closed surface with itself: in each direction whose knots
    are clamped (a periodic direction has no seam, its spline runs on smoothly) the first and
    the last edge when they coincide, as a clamped closed surface of revolution has."""
    found = []
    for direction in (0, 1):
        if not _clamped(surface, direction):
            continue
        try:
            seam = common_boundary_or_none(surface, surface, tolerance,
                                           edge_pairs=[((direction, 0), (direction, 1))])
        except InputError:
            seam = None  # the edges coincide but run apart: no seam to measure
        if seam is not None:
            found.append(seam)
    return found


def _clamped(surface, direction):
    knots, degree = surface.knots[direction], surface.degree[direction]
    return bool(np.all(knots[:degree + 1] == knots[0]) and np.all(knots[-degree - 1:] == knots[-1]))


def smooth_closures(surface: BSplineSurface, tolerance: float | None = None) -> list[int]:
    """The directions in which a surface closes on itself with no seam: its knots unclamped
    (periodic: the spline runs on smoothly across) and its first and last edge coinciding, as
    a periodic surface of revolution has. Those edges are no boundary, free or shared."""
    found = []
    for direction in (0, 1):
        if _clamped(surface, direction):
            continue
        try:
            closes = common_boundary_or_none(surface, surface, tolerance,
                                             edge_pairs=[((direction, 0), (direction, 1))])
        except InputError:
            closes = None
        if closes is not None:
            found.append(direction)
    return found


def find_common_boundary(a: BSplineSurface, b: BSplineSurface,
                         tolerance: float | None = None) -> CommonBoundary:
    """The common boundary of surfaces a and b: the edge pair that coincides within `tolerance`
    (a length; default 1e-6 of the model size), checked both ways on dense samples with Newton
    nearest points. InputError when no edge pair coincides, naming the closest one."""
    found = common_boundary_or_none(a, b, tolerance)
    if found is not None:
        return found
    tol = _tolerance(a, b, tolerance)
    curves_a, curves_b = _curve_edges(a, tol), _curve_edges(b, tol)
    pairs = [(ea, eb) for ea in curves_a for eb in curves_b]
    if not pairs:
        raise InputError(f"surfaces {a.name} and {b.name} do not touch: every edge of one "
                         f"of them is collapsed to a point")
    distance, edge_a, edge_b = min(
        (max(_match(curves_a[ea], curves_b[eb], REPORT_SAMPLES)[2:]), ea, eb)
        for ea, eb in pairs)
    if distance <= tol:
        raise InputError(_not_together(a, edge_a, b, edge_b, "their end points differ"))
    raise InputError(
        f"surfaces {a.name} and {b.name} do not touch: the closest edges are {a.name} "
        f"{edge_label(edge_a)} and {b.name} {edge_label(edge_b)} at distance {distance:.6g} "
        f"(tolerance {tol:.3g})")


def common_boundary_or_none(
        a: BSplineSurface, b: BSplineSurface, tolerance: float | None = None,
        edge_pairs: Sequence[tuple[Edge, Edge]] | None = None
) -> CommonBoundary | None:
    """find_common_boundary without the explanation: None, cheaply, when a and b do not join
    (only edge pairs whose end points coincide are matched densely): for searches over many
    surfaces. InputError for edges that coincide but run apart. edge_pairs: only these
    (edge of a, edge of b) are tried. Of several coinciding edge pairs, the closest one
    (every_common_boundary gives them all)."""
    found = _coinciding_edge_pairs(a, b, _tolerance(a, b, tolerance), edge_pairs)
    if not found:
        return None
    return _oriented_boundary(a, b, *min(found, key=lambda match: match[0]))


def every_common_boundary(
        a: BSplineSurface, b: BSplineSurface, tolerance: float | None = None,
        edge_pairs: Sequence[tuple[Edge, Edge]] | None = None
) -> list[CommonBoundary]:
    """Every edge pair of a and b that coincides (common_boundary_or_none's matching), in
    EDGES order of a's then b's edge: two surfaces can join along more than one edge (a tube
    of two patches joins along both of their u edges). InputError for edges that coincide
    but run apart."""
    tol = _tolerance(a, b, tolerance)
    return [_oriented_boundary(a, b, *match)
            for match in _coinciding_edge_pairs(a, b, tol, edge_pairs)]


def _coinciding_edge_pairs(a, b, tol, edge_pairs):
    """(distance, edge_a, edge_b, t_a, t_b, tol) of the edge pairs (all, or those of
    edge_pairs) whose end points coincide and whose dense samples lie within tol of each other
    both ways."""
    curves_a, curves_b = _curve_edges(a, tol), _curve_edges(b, tol)
    found = []
    for edge_a in curves_a:
        for edge_b in curves_b:
            if edge_pairs is not None and (edge_a, edge_b) not in edge_pairs:
                continue
            if a is b and edge_a == edge_b:
                continue  # an edge coincides with itself: no boundary
            if not _ends_match(curves_a[edge_a], curves_b[edge_b], tol):
                continue
            t_a, t_b, d_ab, d_ba = _match(curves_a[edge_a], curves_b[edge_b])
            distance = max(d_ab, d_ba)
            if distance <= tol:
                found.append((distance, edge_a, edge_b, t_a, t_b, tol))
    return found


def _oriented_boundary(a, b, distance, edge_a, edge_b, t_a, t_b, tol):
    reversed_, t_b = _orient(a, edge_a, b, edge_b, t_a, t_b)
    return CommonBoundary(edge_a, edge_b, reversed_, t_a, t_b, distance,
                          edge_domain(a, edge_a), edge_domain(b, edge_b), tol)


def join_candidates(surfaces: Sequence[BSplineSurface]) -> list[tuple[int, int]]:
    """The pairs (i, j), i < j in lexicographic order, of the B-spline surfaces that can have a
    common boundary under common_boundary_or_none's default tolerance; every other pair has
    none (it returns None for it), so a search over many surfaces tries only these instead of
    all pairs (linear in the surfaces for corners that do not pile up at one point).

    A common boundary needs an edge pair whose end points (surface corners) coincide within
    tol = DEFAULT_RELATIVE_TOLERANCE * model_size(a, b); since every point of a surface lies
    in its control points' bounding box (positive weights), model_size(a, b) <= d_a + d_b +
    tol (d: each one's box diagonal), so tol <= r_a + r_b with r = 2e-6 d (plus rounding
    slack). Corners are hashed into cubic cells no smaller than the largest r_a + r_b;
    candidates are corners in neighbouring cells within r_a + r_b of each other."""
    corners, radius, owner = [], [], []
    for index, surface in enumerate(surfaces):
        (u0, u1), (v0, v1) = surface.domain
        points = surface.derivatives(np.array([u0, u0, u1, u1]), np.array([v0, v1, v0, v1]),
                                     0)[0, 0]
        size = bounding_box_diagonal(surface)
        slack = 1e-12 * float(np.max(np.abs(surface.points)))
        corners.append(points)
        radius.append(np.full(4, 2.0 * DEFAULT_RELATIVE_TOLERANCE * size + slack))
        owner.append(np.full(4, index))
    count = len(surfaces)
    if count < 2:
        return []
    corners, radius, owner = np.concatenate(corners), np.concatenate(radius), np.concatenate(owner)
    low = corners.min(axis=0)
    span = float(np.max(corners.max(axis=0) - low))
    cell = max(2.0 * float(radius.max()), span / 2 ** 20)  # at most 2^20 cells a side
    if not (np.isfinite(cell) and cell > 0) or not np.all(np.isfinite(corners)):
        return [(i, j) for i in range(count) for j in range(i + 1, count)]
    cells = np.clip(np.floor((corners - low) / cell).astype(np.int64), 0, 2 ** 20) + 1
    keys = (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    shifts = np.array([(dx << 42) + (dy << 21) + dz for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                       for dz in (-1, 0, 1)], dtype=np.int64)
    wanted = (keys[:, None] + shifts[None, :]).ravel()  # each corner's 27 neighbouring cells
    first = np.searchsorted(sorted_keys, wanted, "left")
    hits = np.searchsorted(sorted_keys, wanted, "right") - first
    total = int(hits.sum())
    if total == 0:
        return []
    a = np.repeat(np.repeat(np.arange(len(keys)), len(shifts)), hits)
    b = order[np.repeat(first, hits) + np.arange(total) - np.repeat(np.cumsum(hits) - hits, hits)]
    near = (owner[a] < owner[b]) & (
        np.linalg.norm(corners[a] - corners[b], axis=1) <= radius[a] + radius[b])
    pairs = np.unique(owner[a[near]] * count + owner[b[near]])
    return [(int(p // count), int(p % count)) for p in pairs]


def common_boundaries(surfaces: Sequence[BSplineSurface]
                      ) -> list[tuple[int, int, CommonBoundary]]:
    """(i, j, CommonBoundary) of every two B-spline surfaces (i < j, in lexicographic order)
    that have a common boundary under common_boundary_or_none's default tolerance: only the
    join_candidates are matched; edges that coincide but run apart are no common boundary."""
    for i, j in join_candidates(surfaces):
        try:
            common = common_boundary_or_none(surfaces[i], surfaces[j])
        except InputError:
            common = None
        if common is not None:
            yield i, j, common


def g1_joins(surfaces: Sequence[BSplineSurface], angle_tolerance_deg: float
             ) -> tuple[list[tuple[int, int, CommonBoundary]], int]:
    """([(i, j, CommonBoundary)] of the surfaces that join G1 - their unit normals agree within
    angle_tolerance_deg along the whole common boundary and neither lies back over the other:
    check_g1, the pair method's own test, Satoh et al. Sec. 3.1 -, the number of common
    boundaries found, G1 or not)."""
    joins, found = [], 0
    for i, j, common in common_boundaries(surfaces):
        found += 1
        try:
            check_g1(surfaces[i], surfaces[j], common, angle_tolerance_deg)
        except InputError:
            continue
        joins.append((i, j, common))
    return joins, found


def _tolerance(a, b, tolerance):
    tol = DEFAULT_RELATIVE_TOLERANCE * model_size(a, b) if tolerance is None else float(tolerance)
    if not (np.isfinite(tol) and tol > 0):
        raise InputError(f"common boundary tolerance must be a positive length, got {tolerance!r}")
    return tol


# ---------------------------------------------------------------- G1 and the join figures

def _angles_deg(n_a, n_b):
    """Angle of unit vectors by atan2(|a x b|, a . b) (accurate near 0), in degrees."""
    return np.degrees(np.arctan2(norm(cross(n_a, n_b)), np.einsum("ij,ij->i", n_a, n_b)))


def _edge_normals(surface, edge, t):
    u, v = edge_parameters(surface, edge, t)
    normals, _, _ = surface.normals(u, v)
    return normals


def edge_orientation(edge: Edge) -> float:
    """sign of N . (t x w) for the normal N = S_u x S_v, the edge tangent t (increasing
    parameter) and w pointing into the surface: u = u0 edge: S_v x S_u = -N; v = v0: +N; the
    far sides (u1, v1) turn w round."""
    direction, side = edge
    return (-1.0 if direction == 0 else 1.0) * (1.0 if side == 0 else -1.0)


def crease_deg(normals_a: Points, tangents_a: Points, edge_a: Edge, normals_b: Points,
               tangents_b: Points, edge_b: Edge) -> Values:
    """The crease angle (degrees, 0 to 180) between two surfaces at matched points of their
    common edge: atan2(|N_a x N_b|, s N_a . N_b) (accurate near 0), where s = +1 if the two are
    consistently oriented there (a mesh would traverse the edge in opposite directions: with
    the same tangent and the insides on either side, N . (t x w) has opposite signs), -1 if one
    is flipped, so that a fold beyond 90 degrees reads as such whatever the parameterisations.
    Where the edge tangents (the derivatives along the edges) vanish or cross, s = sign(N_a .
    N_b) (orientation-free)."""
    along = np.einsum("ij,ij->i", tangents_a, tangents_b)
    scale = norm(tangents_a) * norm(tangents_b)
    sign = -edge_orientation(edge_a) * edge_orientation(edge_b) * np.sign(along)
    fallback = np.where(np.einsum("ij,ij->i", normals_a, normals_b) < 0, -1.0, 1.0)
    oriented = np.where(np.abs(along) > 0.5 * scale, sign, fallback)
    return _angles_deg(normals_a, oriented[:, None] * normals_b)


def oriented_crease(a: BSplineSurface, b: BSplineSurface, boundary: CommonBoundary) -> Values:
    """crease_deg (consistently oriented normals) at the boundary's matched samples."""
    t_a, t_b = boundary.samples_a, boundary.samples_b
    return crease_deg(_edge_normals(a, boundary.edge_a, t_a),
                      edge_derivatives(a, boundary.edge_a, t_a, 1)[1], boundary.edge_a,
                      _edge_normals(b, boundary.edge_b, t_b),
                      edge_derivatives(b, boundary.edge_b, t_b, 1)[1], boundary.edge_b)


def check_not_folded_back(a: BSplineSurface, b: BSplineSurface, boundary: CommonBoundary,
                          angle_tolerance_deg: float, crease: Values) -> None:
    """InputError when b lies back over a along their common boundary (the crease between
    consistently oriented normals, crease_deg, near 180 degrees while the normals agree: the
    same surface twice, or an overlap), which no G1 join is."""
    if np.min(crease) > 180.0 - angle_tolerance_deg:
        raise InputError(
            f"{a.name} and {b.name} lie on the same side of their common boundary "
            f"({a.name} {edge_label(boundary.edge_a)}): they overlap (the same surface twice?) "
            "instead of continuing each other; the pair method joins two surfaces that meet "
            "along an edge")


def normal_angles_deg(a: BSplineSurface, b: BSplineSurface, boundary: CommonBoundary
                      ) -> Values:
    """The angles (degrees) between the unit normals S_u x S_v of a and b at the boundary's
    matched samples, whatever their orientations."""
    return _angles_deg(_edge_normals(a, boundary.edge_a, boundary.samples_a),
                       _edge_normals(b, boundary.edge_b, boundary.samples_b))


def check_g1(a: BSplineSurface, b: BSplineSurface, boundary: CommonBoundary,
             angle_tolerance_deg: float) -> float:
    """The largest angle (degrees) between the unit normals of a and b at the matched boundary
    points; InputError when it exceeds `angle_tolerance_deg` (Sec. 3.1: the pair method needs
    two G1 surfaces), naming where."""
    angles = normal_angles_deg(a, b, boundary)
    worst = int(np.argmax(angles))
    crease = oriented_crease(a, b, boundary)
    check_not_folded_back(a, b, boundary, angle_tolerance_deg, crease)
    if angles[worst] > angle_tolerance_deg:
        point = edge_derivatives(a, boundary.edge_a, boundary.samples_a[worst:worst + 1])[0][0]
        hint = _not_g1_remedy(angles, float(np.max(crease)), angle_tolerance_deg)
        raise InputError(
            f"{a.name} and {b.name} are not G1 along their common boundary: normals differ by "
            f"{angles[worst]:.4g} degrees at ({point[0]:.6g}, {point[1]:.6g}, {point[2]:.6g}) "
            f"({a.name} {edge_label(boundary.edge_a)}, t={boundary.samples_a[worst]:.6g}; "
            f"tolerance {angle_tolerance_deg:g} degrees){hint}")
    return float(angles[worst])


def _not_g1_remedy(angles, crease, angle_tolerance_deg):
    """What to do about a join check_g1 refuses: the normals pointing to opposite sides while
    the consistently oriented ones (crease_deg) agree is one surface's orientation reversed;
    any other is a real crease (a 121 degree fold is one, however far its normals differ)."""
    flipped = np.min(angles) > 90.0 and crease < 90.0
    if flipped and crease <= angle_tolerance_deg:
        return " (the normals point to opposite sides: reverse one surface's orientation)"
    if flipped:
        return (f" (the normals point to opposite sides, and with one surface reversed they "
                f"still meet at a crease of {crease:.4g} degrees: not a G1 join; offset creased "
                f"joins with the elber or independent method)")
    return (f" (a crease of {crease:.4g} degrees between consistently oriented normals: the "
            f"surfaces meet at an angle, not smoothly; the pair method needs a G1 join; offset "
            f"creased joins with the elber or independent method)")


def _rescale(t, source, target):
    """Map t linearly from interval `source` onto `target` (results may live on other domains)."""
    (s0, s1), (r0, r1) = source, target
    return r0 + (np.asarray(t, dtype=float) - s0) * (r1 - r0) / (s1 - s0)


def measure_join(a: BSplineSurface, b: BSplineSurface, boundary: CommonBoundary | None = None,
                 samples: int = 400, tolerance: float | None = None) -> JoinFigures:
    """Gap and crease along the common boundary of a and b (see JoinFigures), at `samples`
    points of a's edge: gap by Newton nearest points on b's edge, crease from the unit normals.

    boundary: the common boundary of the surfaces a and b were made from (results keep their
    sources' edges), else found on a and b themselves within `tolerance`.
    """
    if boundary is None:
        boundary = find_common_boundary(a, b, tolerance)
    edge_a, edge_b = boundary.edge_a, boundary.edge_b
    curve_a, curve_b = edge_curve(a, edge_a), edge_curve(b, edge_b)
    dom_a, dom_b = curve_a.domain, curve_b.domain
    t_a = np.linspace(*dom_a, int(samples))
    # start values from the boundary's parameter matching, rescaled onto these domains
    seed = np.interp(_rescale(t_a, dom_a, boundary.domain_a), boundary.samples_a,
                     boundary.samples_b)
    points = curve_a.evaluate(t_a)
    t_b, gap = nearest_on_curve(curve_b, points, _rescale(seed, boundary.domain_b, dom_b))
    # the other way too: b's edge points against a's edge (a gap can open either side)
    t_b_own = np.linspace(*dom_b, int(samples))
    back_seed = np.interp(_rescale(t_b_own, dom_b, boundary.domain_b),
                          *((boundary.samples_b[::-1], boundary.samples_a[::-1])
                            if boundary.reversed else (boundary.samples_b, boundary.samples_a)))
    _, gap_back = nearest_on_curve(curve_a, curve_b.evaluate(t_b_own),
                                   _rescale(back_seed, boundary.domain_a, dom_a))
    crease = crease_deg(_edge_normals(a, edge_a, t_a), curve_a.derivatives(t_a, 1)[1], edge_a,
                        _edge_normals(b, edge_b, t_b), curve_b.derivatives(t_b, 1)[1], edge_b)
    params_a = np.stack(edge_parameters(a, edge_a, t_a), axis=1)
    params_b = np.stack(edge_parameters(b, edge_b, t_b), axis=1)
    return JoinFigures(float(max(gap.max(), gap_back.max())), float(crease.max()), gap, crease,
                       points, params_a, params_b)
