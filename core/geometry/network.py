"""The G1 network of a model: every common boundary of its surfaces, classified G1 or crease and
tested for C1 after a linear reparameterisation, the poles, the free edges, the corners where
surface corners meet (valence, cyclic order, regular or extraordinary), and the grid components
(maximal sets of surfaces whose C1 joins tile one tensor grid).

Satoh et al., Sec. 3.1: two surfaces join G1 along a common boundary when their normals agree
there; across it the cross-boundary derivatives then are coplanar with the boundary's tangent,
alpha S_a,cross + S_b,cross + gamma S_t = 0 (the balance of Eq. 3.11; Eqs. 3.13-3.14 take
alpha from it at the boundary's ends) with S_t the derivative along the boundary. With
alpha constant and gamma = 0 the join is C1 after the linear reparameterisation that scales
b's cross parameter by alpha, so a grid of such joins is one tensor B-spline with its joints
as knots (the route to offset a whole network: issue 17).

Corners and edges are named as in core.geometry.boundary: an edge is (direction held fixed,
side), a surface corner (side of u, side of v).
"""
from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..splines.bspline import BSplineSurface
from ..splines.differential import balance, cross, norm
from .boundary import (EDGES, CommonBoundary, Edge, check_not_folded_back, collapsed_edges,
                       edge_parameters, every_common_boundary, join_candidates,
                       normal_angles_deg, oriented_crease, seams, smooth_closures)

Corner = tuple[int, int]                     # (side of u, side of v) of a surface
CORNERS = ((0, 0), (1, 0), (0, 1), (1, 1))
CONSTANT_ALPHA = 1e-6      # alpha constant: its spread within this fraction of its size
ZERO_GAMMA = 1e-6          # gamma zero: |gamma S_t| within this fraction of |S_b,cross|
LINEAR_MATCH = 1e-6        # t_b affine in t_a within this fraction of b's edge domain
DEGENERATE = 1e-6          # cross derivatives below this fraction of the largest: at a pole


@dataclass
class NetworkBoundary:
    """The common boundary `common` of surfaces a and b (a == b: a closed surface's seam).

    g1: the consistently oriented normals agree within the angle tolerance (classify);
    flipped: the surfaces' own normals point to opposite sides (one's orientation reversed
    against the other's); crease_deg: the largest crease between consistently oriented
    normals; alpha_range: (min, max) of alpha in alpha S_a,cross + S_b,cross + gamma S_t = 0
    (cross derivatives pointing into each surface, S_t along a's edge) over the samples where
    the cross derivatives do not vanish (None when none); gamma: the largest |gamma S_t| /
    |S_b,cross|; residual: the largest |alpha S_a,cross + S_b,cross + gamma S_t| / |S_b,cross|
    (the cross derivatives not coplanar with S_t); parameter_misfit: how far t_b is from an
    affine function of t_a (fraction of b's edge domain).
    """
    a: int
    b: int
    common: CommonBoundary
    g1: bool
    flipped: bool
    crease_deg: float
    alpha_range: tuple[float, float] | None
    gamma: float
    residual: float
    parameter_misfit: float

    @property
    def alpha(self) -> float | None:
        """The constant alpha (the middle of its range), None when it is not constant."""
        if not self.c1_after_reparameterisation:
            return None
        return 0.5 * (self.alpha_range[0] + self.alpha_range[1])

    @property
    def c1_after_reparameterisation(self) -> bool:
        """G1 with constant alpha, zero gamma and an affine parameter match: the two are C1
        once b's cross parameter is scaled by alpha (Sec. 3.1's relation with gamma = 0)."""
        if not self.g1 or self.alpha_range is None:
            return False
        low, high = self.alpha_range
        return (low > 0 and high - low <= CONSTANT_ALPHA * high and self.gamma <= ZERO_GAMMA
                and self.parameter_misfit <= LINEAR_MATCH)


@dataclass
class NetworkCorner:
    """A point where surface corners meet. sectors: (surface, its corners there) in cyclic
    order when `ordered` (a surface's two corners at a pole are one sector); valence: the
    number of sectors; closed: the sectors go all the way round (no free edge at the point);
    pole: some surface has a collapsed edge there; regular: see `regular` (the corners a
    tensor grid has)."""
    point: np.ndarray
    sectors: list[tuple[int, tuple[Corner, ...]]]
    ordered: bool
    closed: bool
    pole: bool

    @property
    def valence(self) -> int:
        return len(self.sectors)

    @property
    def quarter_turns(self) -> int:
        """The surface corners at the point not glued by a pole: each turns a quarter of the
        way round in a tensor grid (two glued across a smooth closure: half the way)."""
        return sum(1 if self.pole else len(part) for _, part in self.sectors)

    @property
    def regular(self) -> bool:
        """A grid's corner: a pole, or 4 quarter turns round a closed point, at most 2 (a
        straight or a convex free edge) on a free edge."""
        if self.pole:
            return True
        return self.quarter_turns == 4 if self.closed else self.quarter_turns <= 2


@dataclass
class GridPlacement:
    """Where a surface sits in its grid component: cell (i, j); axes[k]: the grid axis its
    local parameter k (0 u, 1 v) runs along (axes (1, 0): u and v swapped); flips[k]: that
    parameter runs against the grid axis."""
    cell: tuple[int, int]
    axes: tuple[int, int]
    flips: tuple[bool, bool]


@dataclass
class GridComponent:
    """Surfaces whose C1-after-reparameterisation joins tile a tensor grid of shape
    (columns along axis 0, rows along axis 1); periodic[g]: the grid closes on itself along
    axis g (a ring). widths[g][k]: the parameter length of column / row k in the merged
    spline (the first 1; each next from alpha: h_next = alpha h ell_b / ell_a, ell the
    surfaces' own parameter lengths), width_mismatch: the largest relative disagreement of
    the joins on one grid line about it. boundaries: indices of the network's boundaries
    inside the grid; conflicts: those of its C1 joins the grid cannot hold."""
    placements: dict[int, GridPlacement]
    shape: tuple[int, int]
    periodic: tuple[bool, bool]
    widths: tuple[list[float], list[float]]
    width_mismatch: float
    boundaries: list[int] = field(default_factory=list)
    conflicts: list[int] = field(default_factory=list)

    @property
    def size(self) -> int:
        return len(self.placements)


@dataclass
class Network:
    """The G1 network of `count` surfaces (see the module docstring): boundaries, poles
    ((surface, edge) collapsed to a point), closures ((surface, direction) in which it closes
    smoothly, periodic: its first and last edges no boundary), free edges ((surface, edge) in
    no boundary), corners and grid components."""
    count: int
    boundaries: list[NetworkBoundary]
    poles: list[tuple[int, Edge]]
    closures: list[tuple[int, int]]
    free_edges: list[tuple[int, Edge]]
    corners: list[NetworkCorner]
    components: list[GridComponent]

    def summary(self, names: Sequence[str]) -> dict:
        """Counts for a report: boundaries G1 / crease (and C1 after reparameterisation,
        seams), corners by valence, extraordinary corners, collapsed edges and the corners
        they make (poles), free edges, the grid components' sizes, shapes, periods, conflicts
        and surfaces (by `names`, the surfaces' names in order)."""
        valences: dict[str, int] = {}
        for corner in self.corners:
            valences[str(corner.valence)] = valences.get(str(corner.valence), 0) + 1
        return {"boundaries": len(self.boundaries),
                "g1": sum(b.g1 for b in self.boundaries),
                "crease": sum(not b.g1 for b in self.boundaries),
                "c1_after_reparameterisation": sum(b.c1_after_reparameterisation
                                                   for b in self.boundaries),
                "seams": sum(b.a == b.b for b in self.boundaries),
                "corners_by_valence": dict(sorted(valences.items(), key=lambda kv: int(kv[0]))),
                "extraordinary_corners": sum(not c.regular for c in self.corners),
                "collapsed_edges": len(self.poles),
                "pole_corners": sum(c.pole for c in self.corners),
                "smooth_closures": len(self.closures),
                "free_edges": len(self.free_edges),
                "components": [{"size": c.size, "shape": list(c.shape),
                                "periodic": list(c.periodic), "conflicts": len(c.conflicts),
                                "surfaces": [names[s] for s in sorted(c.placements)]}
                               for c in self.components]}


# ---------------------------------------------------------------- boundaries

def _cross_and_along(surface, edge, t):
    """(cross derivative pointing into the surface, derivative along the edge) at t."""
    direction, side = edge
    u, v = edge_parameters(surface, edge, t)
    ders = surface.derivatives(u, v, 1)
    cross, along = (ders[1, 0], ders[0, 1]) if direction == 0 else (ders[0, 1], ders[1, 0])
    return (1.0 if side == 0 else -1.0) * cross, along


def cross_boundary_relation(a: BSplineSurface, b: BSplineSurface, common: CommonBoundary
                            ) -> tuple[tuple[float, float] | None, float, float]:
    """(alpha range, largest relative gamma, largest relative residual) of alpha, gamma in
    alpha S_a,cross + S_b,cross + gamma S_t = 0 at each matched sample (Satoh et al. Sec. 3.1's
    G1 relation, solved as Eq. 3.11's balance of three coplanar vectors), skipping samples
    where a cross derivative vanishes or is parallel to S_t (at a pole)."""
    x_a, along = _cross_and_along(a, common.edge_a, common.samples_a)
    x_b, _ = _cross_and_along(b, common.edge_b, common.samples_b)
    size_a, size_b, size_t = norm(x_a), norm(x_b), norm(along)
    sine = norm(cross(x_a, along)) / np.where(size_a * size_t > 0, size_a * size_t, 1.0)
    valid = ((size_a > DEGENERATE * size_a.max()) & (size_b > DEGENERATE * size_b.max())
             & (size_t > DEGENERATE * size_t.max()) & (sine > 1e-6))
    if not np.any(valid):
        return None, 0.0, 0.0
    alpha, gamma = balance(x_a, x_b, along)
    residual = norm(alpha[:, None] * x_a + x_b + gamma[:, None] * along)
    scale = np.where(valid, size_b, 1.0)
    return ((float(alpha[valid].min()), float(alpha[valid].max())),
            float(np.max((np.abs(gamma) * size_t / scale)[valid])),
            float(np.max((residual / scale)[valid])))


def _parameter_misfit(common):
    """How far t_b is from the affine function of t_a through the edge ends, as a fraction of
    b's edge domain (a linear reparameterisation along the boundary needs it 0)."""
    (a0, a1), (b0, b1) = common.domain_a, common.domain_b
    start, end = (b1, b0) if common.reversed else (b0, b1)
    affine = start + (common.samples_a - a0) * (end - start) / (a1 - a0)
    return float(np.max(np.abs(common.samples_b - affine)) / (b1 - b0))


def classify(a: BSplineSurface, b: BSplineSurface, index_a: int, index_b: int,
             common: CommonBoundary, angle_tolerance_deg: float) -> NetworkBoundary:
    """A common boundary as a NetworkBoundary: G1 by check_g1's rule (Sec. 3.1: the normals
    agree within the tolerance, neither surface lying back over the other) on consistently
    oriented normals (boundary.crease_deg), so that a surface whose (u, v) runs the other way
    round - its normal flipped against its neighbour's, which check_g1 refuses with "reverse
    one surface's orientation" - still joins G1 (`flipped` says so); the cross-boundary
    relation."""
    angles = normal_angles_deg(a, b, common)
    crease = oriented_crease(a, b, common)
    try:
        check_not_folded_back(a, b, common, angle_tolerance_deg, crease)
        g1 = bool(crease.max() <= angle_tolerance_deg)
    except InputError:
        g1 = False
    alpha_range, gamma, residual = cross_boundary_relation(a, b, common)
    return NetworkBoundary(index_a, index_b, common, g1, bool(np.min(angles) > 90.0),
                           float(crease.max()), alpha_range, gamma, residual,
                           _parameter_misfit(common))


def every_boundary(surfaces: Sequence[BSplineSurface]
                   ) -> list[tuple[int, int, CommonBoundary]]:
    """(i, j, CommonBoundary) of every coinciding edge pair of two surfaces (i < j, only the
    join_candidates matched: near-linear in the surfaces) and every closed surface's seams
    (i == j). Edge pairs that coincide but run apart are none."""
    found = []
    for i, j in join_candidates(surfaces):
        try:
            found += [(i, j, c) for c in every_common_boundary(surfaces[i], surfaces[j])]
        except InputError:
            continue
    for i, surface in enumerate(surfaces):
        found += [(i, i, seam) for seam in seams(surface)]
    return found


# ---------------------------------------------------------------- corners

def _edge_ends(edge):
    """The surface corners at the start and the end of an edge's running parameter."""
    direction, side = edge
    return ((side, 0), (side, 1)) if direction == 0 else ((0, side), (1, side))


def _edges_at(corner):
    """The two edges of a surface meeting at a corner."""
    return ((0, corner[0]), (1, corner[1]))


class _Union:
    def __init__(self, count):
        self.parent = list(range(count))

    def find(self, x):
        while self.parent[x] != x:
            self.parent[x] = self.parent[self.parent[x]]
            x = self.parent[x]
        return x

    def join(self, x, y):
        self.parent[self.find(x)] = self.find(y)


def _corner_key(surface, corner):
    return 4 * surface + CORNERS.index(corner)


def _glued_corners(collapsed, closures):
    """{surface: [(corner, corner)]}: the corners of one surface at one point with no boundary
    between them: a collapsed edge's two ends, and the matching ends of the first and last
    edge of a direction in which the surface closes smoothly."""
    glued: dict[int, list[tuple[Corner, Corner]]] = {}
    for s, edge in collapsed:
        glued.setdefault(s, []).append(_edge_ends(edge))
    for s, direction in closures:
        glued.setdefault(s, []).extend(zip(_edge_ends((direction, 0)),
                                           _edge_ends((direction, 1))))
    return glued


def _corners(surfaces, boundaries, collapsed, closures):
    """The NetworkCorners: surface corners glued by the boundaries' edge ends, the collapsed
    edges and the smooth closures; a surface's glued corners are one sector; sectors ordered
    by walking round the point across the boundaries."""
    union = _Union(4 * len(surfaces))
    for item in boundaries:
        for end_a, end_b in _matched_ends(item.common):
            union.join(_corner_key(item.a, end_a), _corner_key(item.b, end_b))
    glued = _glued_corners(collapsed, closures)
    across = _across(boundaries)
    for s, pairs in glued.items():
        for first, last in pairs:
            union.join(_corner_key(s, first), _corner_key(s, last))
    groups: dict[int, list[tuple[int, Corner]]] = {}
    for s in range(len(surfaces)):
        for corner in CORNERS:
            groups.setdefault(union.find(_corner_key(s, corner)), []).append((s, corner))
    collapsed_set = set(collapsed)
    inner = collapsed_set | {(s, (d, side)) for s, d in closures for side in (0, 1)}
    corners = []
    for members in groups.values():
        sectors: dict[tuple[int, tuple[Corner, ...]], set] = {}
        by_surface: dict[int, list[Corner]] = {}
        for s, corner in members:
            by_surface.setdefault(s, []).append(corner)
        for s, own in by_surface.items():
            parts = [[c] for c in own]
            for first, last in glued.get(s, []):
                a_part = next((p for p in parts if first in p), None)
                b_part = next((p for p in parts if last in p), None)
                if a_part is not None and b_part is not None and a_part is not b_part:
                    a_part += b_part
                    parts.remove(b_part)
            for part in parts:
                sides = {(e, c) for c in part for e in _edges_at(c) if (s, e) not in inner}
                sectors[(s, tuple(sorted(part)))] = sides
        s0, c0 = members[0]
        u, v = [np.array([surfaces[s0].domain[k][c0[k]]]) for k in (0, 1)]
        point = surfaces[s0].evaluate(u, v)[0]
        order, ordered, closed = _walk(sectors, across)
        pole = any((s, e) in collapsed_set for s, part in sectors
                   for c in part for e in _edges_at(c))
        corners.append(NetworkCorner(point, order, ordered, closed, pole))
    return corners


def _matched_ends(common):
    """[(corner of a, corner of b)]: the two ends of a common boundary's edges, matched (b's
    reversed when the boundary runs the other way on b)."""
    ends_a, ends_b = _edge_ends(common.edge_a), _edge_ends(common.edge_b)
    return list(zip(ends_a, ends_b[::-1] if common.reversed else ends_b))


def _across(boundaries):
    """{(surface, edge, corner): (surface, edge, corner)}: where each end of a boundary's edge
    lands on the other side (the edge ends matched, reversed or not), both ways."""
    found = {}
    for item in boundaries:
        c = item.common
        for end_a, end_b in _matched_ends(c):
            found.setdefault((item.a, c.edge_a, end_a), (item.b, c.edge_b, end_b))
            found.setdefault((item.b, c.edge_b, end_b), (item.a, c.edge_a, end_a))
    return found


def _walk(sectors, across):
    """Sectors in cyclic order: a sector's sides are (edge, corner): its edges leaving the
    point (an edge twice when the sector's corners are glued across a smooth closure); from a
    sector leave by one side, cross the boundary to the sector holding the corner the edge's
    end lands on, leave that by its other side, ... (from a free edge when there is one, so
    an open fan is walked end to end). (order, all visited once, closed: the walk came round
    with no free edge, or the one sector has no edge at all: a surface closing round a
    pole)."""
    keys = list(sectors)
    sector_at = {(key[0], corner): key for key in keys for corner in key[1]}

    def crossing(key, side):
        return across.get((key[0], *side))

    free = [k for k in keys if any(crossing(k, side) is None for side in sectors[k])]
    start = free[0] if free else keys[0]
    entered = next((side for side in sorted(sectors[start]) if crossing(start, side) is None),
                   None)
    order, current, closed = [start], start, False
    while True:
        leaving = [side for side in sorted(sectors[current]) if side != entered]
        landing = crossing(current, leaving[0]) if leaving else None
        nxt = None if landing is None else sector_at.get((landing[0], landing[2]))
        if nxt is None:
            break
        if nxt == start:
            closed = True
            break
        if nxt in order:
            break
        order.append(nxt)
        current, entered = nxt, landing[1:]
    ordered = len(order) == len(keys)
    if not ordered:
        order += [k for k in keys if k not in order]
    edgeless = all(not sectors[k] for k in keys)
    return order, ordered, ordered and not free and (closed or edgeless)


# ---------------------------------------------------------------- grid components

def _neighbour_placement(placed, edge_a, edge_b, reversed_):
    """Sec. 3.1's joins as a grid: b across a's edge edge_a (b's edge edge_b, running
    reversed or not). The grid axis g normal to the boundary is a's axes[d_a]; b sits one cell
    beyond a's edge on g with its edge on the opposite side, and b's running parameter runs
    along the other axis the way a's does (against it when reversed). (cell, placement)."""
    (d_a, s_a), (d_b, s_b) = edge_a, edge_b
    g = placed.axes[d_a]
    global_side = s_a ^ int(placed.flips[d_a])
    axes = [0, 0]
    flips = [False, False]
    axes[d_b], axes[1 - d_b] = g, 1 - g
    flips[d_b] = bool(s_b ^ (1 - global_side))
    flips[1 - d_b] = bool(placed.flips[1 - d_a] ^ reversed_)
    step = 1 if global_side == 1 else -1
    cell = list(placed.cell)
    cell[g] += step
    return GridPlacement((cell[0], cell[1]), (axes[0], axes[1]), (flips[0], flips[1])), g


def _parameter_length(surface, direction):
    low, high = surface.domain[direction]
    return high - low


def grid_components(surfaces: Sequence[BSplineSurface], boundaries: Sequence[NetworkBoundary],
                    closures: Sequence[tuple[int, int]] = ()) -> list[GridComponent]:
    """The grid components: breadth first over the C1-after-reparameterisation joins, each
    surface placed by _neighbour_placement from the first placed neighbour; every other join
    must agree with the placement (up to a period along one axis: a closed ring, or a
    surface's own seam), else it is a conflict. Grid cells and axes start from the lowest
    surface's own (u, v); shape and periods from the cells; a grid one cell across an axis
    along which its surfaces close smoothly (closures: (surface, direction)) is periodic
    along it too. A surface with no C1 join but a closure is a component of its own."""
    joins: dict[int, list[tuple[int, int, Edge, Edge, bool]]] = {}
    for index, item in enumerate(boundaries):
        if not item.c1_after_reparameterisation:
            continue
        c = item.common
        joins.setdefault(item.a, []).append((index, item.b, c.edge_a, c.edge_b, c.reversed))
        if item.a != item.b:
            joins.setdefault(item.b, []).append((index, item.a, c.edge_b, c.edge_a, c.reversed))
    closed: dict[int, set[int]] = {}
    for s, direction in closures:
        closed.setdefault(s, set()).add(direction)
    done: set[int] = set()
    components = []
    for first in range(len(surfaces)):
        if first in done or (first not in joins and first not in closed):
            continue
        placements = {first: GridPlacement((0, 0), (0, 1), (False, False))}
        tree, queue = set(), deque([first])
        while queue:
            s = queue.popleft()
            for index, other, edge_s, edge_o, reversed_ in joins.get(s, []):
                if other in placements:
                    continue
                placements[other], _ = _neighbour_placement(placements[s], edge_s, edge_o,
                                                            reversed_)
                tree.add(index)
                queue.append(other)
        done |= set(placements)
        component = _check_grid(surfaces, boundaries, placements, joins, tree)
        periodic = list(component.periodic)
        for s, p in component.placements.items():
            for direction in closed.get(s, ()):
                g = p.axes[direction]
                periodic[g] = periodic[g] or component.shape[g] == 1
        component.periodic = (periodic[0], periodic[1])
        components.append(component)
    return components


def _check_grid(surfaces, boundaries, placements, joins, tree):
    """The GridComponent of placed surfaces: periods from the joins that wrap round, then every
    join checked against the placement modulo the periods; cells shifted to start at 0."""
    offsets = {}
    candidates = sorted({index for s in placements for index, *_ in joins.get(s, [])})
    for index in candidates:
        item = boundaries[index]
        expected, _ = _neighbour_placement(placements[item.a], item.common.edge_a,
                                           item.common.edge_b, item.common.reversed)
        actual = placements[item.b]
        offsets[index] = (expected, actual)
    periods = [0, 0]
    for index, (expected, actual) in offsets.items():
        shift = (actual.cell[0] - expected.cell[0], actual.cell[1] - expected.cell[1])
        if index in tree or (expected.axes, expected.flips) != (actual.axes, actual.flips):
            continue
        for g in (0, 1):
            if shift[1 - g] == 0 and shift[g] != 0 and periods[g] == 0:
                periods[g] = abs(shift[g])
    inside, conflicts = [], []

    def wrapped(cell):
        return tuple(cell[g] % periods[g] if periods[g] else cell[g] for g in (0, 1))

    for index, (expected, actual) in offsets.items():
        same = (expected.axes, expected.flips) == (actual.axes, actual.flips) and \
            wrapped(expected.cell) == wrapped(actual.cell)
        (inside if same else conflicts).append(index)
    cells = [wrapped(p.cell) for p in placements.values()]
    if len(set(cells)) != len(cells):  # two surfaces on one cell: the tree itself overlaps
        conflicts = sorted(set(conflicts) | set(inside))
        inside = []
    low = [min(c[g] for c in cells) for g in (0, 1)]
    for s, p in placements.items():
        cell = wrapped(p.cell)
        placements[s] = GridPlacement((cell[0] - low[0], cell[1] - low[1]), p.axes, p.flips)
    shape = tuple(max(p.cell[g] for p in placements.values()) + 1 for g in (0, 1))
    widths, mismatch = _widths(surfaces, boundaries, placements, inside, shape,
                               (periods[0] > 0, periods[1] > 0))
    return GridComponent(placements, (shape[0], shape[1]), (periods[0] > 0, periods[1] > 0),
                         widths, mismatch, sorted(inside), sorted(conflicts))


def _widths(surfaces, boundaries, placements, inside, shape, periodic):
    """Per column / row parameter lengths of the merged spline: across a join along grid axis
    g from cell k to k + 1, C1 of the merged spline needs the derivatives in the merged
    parameter to agree: (ell_a / h_k) S_a,cross = -(ell_b / h_k+1) S_b,cross, with S_b,cross =
    -alpha S_a,cross (Sec. 3.1's relation, gamma = 0): h_k+1 = alpha h_k ell_b / ell_a. Ratios
    from every join on the line, the first one's used; the largest relative disagreement
    (round a periodic axis also the closing line's ratios against h_0 / h_last: alpha must
    multiply to 1 round a ring)."""
    ratios: list[dict[int, list[float]]] = [{}, {}]
    for index in inside:
        item = boundaries[index]
        pa, pb = placements[item.a], placements[item.b]
        g = pa.axes[item.common.edge_a[0]]
        ell_a = _parameter_length(surfaces[item.a], item.common.edge_a[0])
        ell_b = _parameter_length(surfaces[item.b], item.common.edge_b[0])
        ratio = item.alpha * ell_b / ell_a  # h_b / h_a
        if item.common.edge_a[1] ^ int(pa.flips[item.common.edge_a[0]]):  # b after a on g
            ratios[g].setdefault(pa.cell[g], []).append(ratio)
        else:
            ratios[g].setdefault(pb.cell[g], []).append(1.0 / ratio)
    widths, mismatch = ([], []), 0.0
    for g in (0, 1):
        width = 1.0
        first = next((s for s, p in placements.items() if p.cell[g] == 0), None)
        if first is not None:
            direction = placements[first].axes.index(g)
            width = _parameter_length(surfaces[first], direction)
        widths[g].append(width)
        for k in range(shape[g] - 1):
            found = ratios[g].get(k, [1.0])
            mismatch = max(mismatch, (max(found) - min(found)) / max(found))
            width *= found[0]
            widths[g].append(width)
        if periodic[g]:
            closing = widths[g][0] / widths[g][-1]
            found = ratios[g].get(shape[g] - 1, [closing])
            mismatch = max(mismatch, max(abs(r - closing) for r in found) / max(*found, closing))
    return widths, mismatch


# ---------------------------------------------------------------- the network

def network(surfaces: Sequence[BSplineSurface], angle_tolerance_deg: float) -> Network:
    """The G1 network of the surfaces (see the module docstring): every common boundary
    (every_boundary) classified (classify), the poles and free edges, the corners, the grid
    components. InputError for an angle tolerance that is not a positive angle."""
    angle = float(angle_tolerance_deg)
    if not (np.isfinite(angle) and 0 < angle < 90):
        raise InputError(f"the angle tolerance must be in (0, 90) degrees, got "
                         f"{angle_tolerance_deg!r}")
    surfaces = list(surfaces)
    boundaries = [classify(surfaces[i], surfaces[j], i, j, common, angle)
                  for i, j, common in every_boundary(surfaces)]
    collapsed = [(s, edge) for s, surface in enumerate(surfaces)
                 for edge in collapsed_edges(surface)]
    partner = {}
    for item in boundaries:
        partner.setdefault((item.a, item.common.edge_a), (item.b, item.common.edge_b))
        partner.setdefault((item.b, item.common.edge_b), (item.a, item.common.edge_a))
    closures = [(s, direction) for s, surface in enumerate(surfaces)
                for direction in smooth_closures(surface)]
    inner = set(collapsed) | {(s, (d, side)) for s, d in closures for side in (0, 1)}
    free = [(s, edge) for s in range(len(surfaces)) for edge in EDGES
            if (s, edge) not in inner and (s, edge) not in partner]
    corners = _corners(surfaces, boundaries, collapsed, closures)
    return Network(len(surfaces), boundaries, collapsed, closures, free, corners,
                   grid_components(surfaces, boundaries, closures))
