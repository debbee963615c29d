"""The knot-line grid of tessellate_surface clipped to a surface's trimming loops (issue 12).

1. Each loop becomes a polygon of exact curve points (formats.trims.samples' parameters, the
   curves' starts, and the exact crossings of every grid line, found on the curve by Newton in
   the sample bracket), so each polygon edge lies in one closed grid cell; points within SNAP
   of a grid line are put on it, points outside the domain (by formats.trims.DOMAIN_TOLERANCE
   at most) onto its edge. An edge that still crosses a line (a gap between two curves,
   a curve wiggling between samples) gets the chord's crossing (not on the curve: `exact`
   False).
2. Consecutive edges in one cell form a chain, entering and leaving through the cell's
   boundary. In each cut cell, each chain's exit is joined counter-clockwise along the cell's
   boundary (through the corners passed) to the next entry: the cycles are the pieces of the
   trimmed region in the cell, simple polygons counter-clockwise in (u, v). A loop inside one
   cell gets a grid line through its middle first, so no piece has a hole.
3. The pieces are ear-clipped, all at once (padded arrays; each round clips, per piece, the
   ears shaped better than their neighbours and at least half as well as the best; only
   reflex or flat vertices can block an ear); cells no chain enters are kept whole (two
   triangles) when their centre is inside the loops, else dropped. Extra grid lines: through
   a loop lying inside one cell, and halving cells with more than CROWDED loop points.
Everything is numpy over all points, edges, chains or pieces; Python loops run per curve,
per loop, per round of ear clipping and per chain of a cut cell's cycle.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..formats import trims as trimming
from ..formats.trims import Loop
from ..splines.bspline import BSplineSurface
from ..splines.types import Array, Indices, Mask, Parameters, Points, Values

SNAP = 1e-7  # of the domain's size (formats.trims.DOMAIN_TOLERANCE): a loop point this near a
# grid line is put on it, consecutive points this near are one
NEWTON_STEPS = 40  # at most, per curve: crossings of grid lines found in their sample bracket
EAR_AREA = 1e-10  # relative to the cell's area: an ear needs more (twice its area) to be convex
SAMPLES_PER_SPAN = trimming.SAMPLES_PER_SPAN  # along curves of degree 2 and more
CROWDED = 24  # a cut cell with more loop points is halved both ways (its u and v lines added)
REFINE = 6  # at most this many rounds of halving
NEAR = 1e-3  # of a cell's size: a curve sample this near a grid line or the next point is left
# out (not a crossing, not a curve's start)


def _lines_between(lines, a, b):
    """(interval index, line index) of every line strictly between a[i] and b[i]."""
    lo = np.searchsorted(lines, np.minimum(a, b), side="right")
    hi = np.searchsorted(lines, np.maximum(a, b), side="left")
    count = np.maximum(hi - lo, 0)
    which = np.repeat(np.arange(len(a)), count)
    start = np.repeat(np.cumsum(count) - count, count)
    line = np.repeat(lo, count) + np.arange(count.sum()) - start
    return which, line


def _snap(points, us, vs, tol):
    """Points within tol of a grid line moved onto it (in place)."""
    for axis, lines in enumerate((us, vs)):
        x = points[:, axis]
        k = np.clip(np.searchsorted(lines, x), 1, len(lines) - 1)
        near = np.where(np.abs(x - lines[k - 1]) <= np.abs(x - lines[k]), k - 1, k)
        on = np.abs(x - lines[near]) <= tol
        x[on] = lines[near[on]]
    return points


def _clamp(points, us, vs):
    """Points into the domain (loops may leave it by formats.trims.DOMAIN_TOLERANCE)."""
    points[:, 0] = np.clip(points[:, 0], us[0], us[-1])
    points[:, 1] = np.clip(points[:, 1], vs[0], vs[-1])
    return points


def _sample_parameters(curve):
    """SAMPLES_PER_SPAN per knot span (one on a straight, degree-1 span), both ends."""
    breaks = np.unique(curve.knots[curve.degree:len(curve.knots) - curve.degree])
    per_span = 1 if curve.degree == 1 else SAMPLES_PER_SPAN
    steps = np.arange(per_span) / per_span
    return np.r_[(breaks[:-1, None] + np.diff(breaks)[:, None] * steps).ravel(), breaks[-1]]


def _curve_points(curve, us, vs, tol):
    """(t, points, exact crossing flag) of one curve, its end left out: samples and the
    curve's crossings of the grid lines, in order of t."""
    t = _sample_parameters(curve)
    p = _snap(_clamp(curve.evaluate(t), us, vs), us, vs, tol)
    # the crossings of the u lines (axis 0) then of the v lines (axis 1), solved together
    found = [(np.full(len(which), axis), which, lines[line]) for axis, lines in enumerate((us, vs))
             for which, line in [_lines_between(lines, p[:-1, axis], p[1:, axis])]]
    axis, which, target = (np.concatenate(parts) for parts in zip(*found))
    if not len(which):
        return t[:-1], p[:-1], np.zeros(len(t) - 1, dtype=bool)
    span = np.arange(len(which))
    lo, hi = t[which].copy(), t[which + 1].copy()
    sign_lo = np.sign(p[which, axis] - target)
    x = 0.5 * (lo + hi)
    linear = curve.degree == 1 and not curve.rational
    if linear:  # linear in t: the chord's fraction
        fa, fb = p[which, axis], p[which + 1, axis]
        x = lo + (target - fa) / (fb - fa) * (hi - lo)
    # Newton's method in the sample bracket, bisection where a step would leave it
    for _ in range(0 if linear else NEWTON_STEPS):
        d = curve.derivatives(x, 1)
        g = d[0, span, axis] - target
        done = (np.abs(g) <= 1e-3 * tol) | (hi - lo <= 4e-16 * (1 + np.abs(x)))
        if np.all(done):
            break
        same = np.sign(g) == sign_lo
        lo, hi = np.where(same, x, lo), np.where(same, hi, x)
        slope = d[1, span, axis]
        step = x - g / np.where(slope == 0, np.inf, slope)
        step = np.where((step >= lo) & (step <= hi), step, 0.5 * (lo + hi))
        x = np.where(done, x, step)
    q = _clamp(curve.evaluate(x), us, vs)
    q[span, axis] = target
    ts = [t[:-1], x]
    ps = [p[:-1], _snap(q, us, vs, tol)]
    cross = [np.zeros(len(t) - 1, dtype=bool), np.ones(len(x), dtype=bool)]
    t, p, cross = np.concatenate(ts), np.concatenate(ps), np.concatenate(cross)
    order = np.argsort(t, kind="stable")
    return t[order], p[order], cross[order]


def _chord_crossings(points, us, vs):
    """The closed polygon with the chord's crossing of every grid line an edge still crosses:
    (points, index of the original point each new point follows, fraction along the edge)."""
    a, b = points, np.roll(points, -1, axis=0)
    edge, frac = [np.arange(len(points))], [np.zeros(len(points))]
    on_u, on_v = [np.full(len(points), np.nan)], [np.full(len(points), np.nan)]
    for axis, lines in enumerate((us, vs)):
        which, line = _lines_between(lines, a[:, axis], b[:, axis])
        edge.append(which)
        frac.append((lines[line] - a[which, axis]) / (b[which, axis] - a[which, axis]))
        (on_u, on_v)[axis].append(lines[line])
        (on_v, on_u)[axis].append(np.full(len(which), np.nan))
    edge, frac = np.concatenate(edge), np.concatenate(frac)
    if len(edge) == len(points):
        return points, edge, frac
    order = np.lexsort((frac, edge))
    edge, frac = edge[order], frac[order]
    new = a[edge] + frac[:, None] * (b[edge] - a[edge])
    for axis, on in enumerate((on_u, on_v)):  # exactly on the line crossed
        on = np.concatenate(on)[order]
        new[~np.isnan(on), axis] = on[~np.isnan(on)]
    return new, edge, frac


def _not_crowding(points, fixed, us, vs):
    """Which points to keep: all but samples (not `fixed`) nearer than NEAR of their cell's
    size to a grid line they are not on, or to the point before or after them (they would
    leave slivers; the chord past them stays within the cell's NEAR)."""
    size = []
    crowd = np.zeros(len(points), dtype=bool)
    for axis, lines in enumerate((us, vs)):
        x = points[:, axis]
        k = np.clip(np.searchsorted(lines, x, side="right"), 1, len(lines) - 1)
        width = lines[k] - lines[k - 1]
        gap = np.minimum(x - lines[k - 1], lines[k] - x)
        crowd |= (gap > 0) & (gap < NEAR * width)
        size.append(width)
    size = np.minimum(*size)
    for shift in (1, -1):
        crowd |= np.linalg.norm(points - np.roll(points, shift, axis=0), axis=1) < NEAR * size
    return ~crowd | fixed


def loop_points(surface: BSplineSurface, loop: Loop, us: Parameters,
                vs: Parameters) -> tuple[Parameters, Indices, Parameters, Mask]:
    """One trimming loop as a closed polygon for the grid us x vs: (points (m, 2), curve index
    (m,), parameter t (m,), exact (m,): the point is S's trim curve evaluated at t (False: a
    chord's crossing, t interpolated)). Every edge lies in one closed cell of the grid."""
    (u0, u1), (v0, v1) = surface.domain
    tol = SNAP * max(u1 - u0, v1 - v0)
    pts, ids, ts, fixed = [], [], [], []
    for number, curve in enumerate(loop):
        t, p, cross = _curve_points(curve, us, vs, tol)
        pts.append(p)
        ts.append(t)
        ids.append(np.full(len(t), number))
        fixed.append(cross | (np.arange(len(t)) == 0))  # crossings and the curve's start
    points, ids, ts = np.concatenate(pts), np.concatenate(ids), np.concatenate(ts)
    keep = _not_crowding(points, np.concatenate(fixed), us, vs)
    points, ids, ts = points[keep], ids[keep], ts[keep]
    keep = np.linalg.norm(points - np.roll(points, 1, axis=0), axis=1) > tol  # no repeats
    if keep.any():
        points, ids, ts = points[keep], ids[keep], ts[keep]
    new, edge, frac = _chord_crossings(points, us, vs)
    exact = frac == 0
    nxt = (edge + 1) % len(points)
    same_curve = ids[nxt] == ids[edge]
    t = np.where(same_curve, ts[edge] + frac * (ts[nxt] - ts[edge]), ts[edge])
    return new, ids[edge], t, exact


def _cells(a, b, us, vs):
    """(i, j) cell of each edge a -> b (edges lie in one closed cell); an edge on a grid line
    belongs to the cell on its left (the side the trimmed region is on)."""
    out = []
    for axis, lines in enumerate((us, vs)):
        mid = 0.5 * (a[:, axis] + b[:, axis])
        cell = np.searchsorted(lines, mid, side="right") - 1
        on = (a[:, axis] == b[:, axis]) & (lines[np.clip(cell, 0, len(lines) - 1)] == mid)
        # along a u line (axis 0) going +v the left is -u; along a v line going +u it is +v
        other = b[:, 1 - axis] - a[:, 1 - axis]
        left_lower = other > 0 if axis == 0 else other < 0
        cell = np.where(on & left_lower, cell - 1, cell)
        out.append(np.clip(cell, 0, len(lines) - 2))
    return out[0], out[1]


def _perimeter(points, i, j, us, vs):
    """Counter-clockwise position in [0, 4) of boundary points around their cell: bottom 0-1,
    right 1-2, top 2-3, left 3-4, from the corner (u0, v0)."""
    u0, u1, v0, v1 = us[i], us[i + 1], vs[j], vs[j + 1]
    x = (points[:, 0] - u0) / (u1 - u0)
    y = (points[:, 1] - v0) / (v1 - v0)
    x, y = np.clip(x, 0, 1), np.clip(y, 0, 1)
    dist = np.stack([y, 1 - x, 1 - y, x])  # to bottom, right, top, left
    side = np.argmin(dist, axis=0)
    along = np.choose(side, [x, y, 1 - x, 1 - y])
    return np.mod(side + along, 4.0)


def trim_polygons(
        surface: BSplineSurface, us: Parameters, vs: Parameters
) -> tuple[Parameters, Indices, Parameters, Mask, Indices, tuple[Parameters, Parameters]]:
    """The loops as polygons for the grid (loop_points), and the grid lines: us, vs with a u
    line through each loop lying in a single cell, and cells holding more than CROWDED loop
    points halved both ways (up to REFINE times). Returns points, curve, t, exact, the loop
    index of every point, and the lines (us, vs)."""
    samples = [np.concatenate([c.evaluate(_sample_parameters(c)[:-1]) for c in loop])
               for loop in surface.trims]  # the samples alone (no lines), judged first
    for _ in range(REFINE):
        add_u, add_v = [], []
        for p in samples:
            i, j = _cells(p, np.roll(p, -1, axis=0), us, vs)
            if np.all(i == i[0]) and np.all(j == j[0]):
                add_u.append(0.5 * (p[:, 0].min() + p[:, 0].max()))
        if not add_u:
            p = np.concatenate(samples)
            i, j = _cells(p, np.roll(p, -1, axis=0), us, vs)
            cells, count = np.unique(i * len(vs) + j, return_counts=True)
            ci, cj = np.divmod(cells[count > CROWDED], len(vs))
            add_u = 0.5 * (us[ci] + us[ci + 1])
            add_v = 0.5 * (vs[cj] + vs[cj + 1])
        if not len(add_u):
            break
        us, vs = np.unique(np.r_[us, add_u]), np.unique(np.r_[vs, add_v])
    parts = [loop_points(surface, loop, us, vs) for loop in surface.trims]
    loop = np.concatenate([np.full(len(p[0]), k) for k, p in enumerate(parts)])
    points, curve, t, exact = (np.concatenate(a) for a in zip(*parts))
    return points, curve, t, exact, loop, (us, vs)


def _cycles(nxt):
    """Cycle id (its smallest member) and rank of every element of the permutation nxt."""
    n = len(nxt)
    low, jump = np.arange(n), nxt.copy()
    for _ in range(max(1, int(np.ceil(np.log2(max(n, 2))))) + 1):
        low = np.minimum(low, low[jump])
        jump = jump[jump]
    rank = np.zeros(n, dtype=int)
    roots = np.flatnonzero(low == np.arange(n))
    cur, k = nxt[roots], 1
    while True:
        open_ = cur != roots
        if not open_.any():
            break
        cur, roots = cur[open_], roots[open_]
        rank[cur] = k
        cur, k = nxt[cur], k + 1
    return low, rank


def _ragged(starts, counts):
    """Flat indices starts[k] + 0 .. counts[k] - 1, and the owner k of each."""
    owner = np.repeat(np.arange(len(counts)), counts)
    offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    return np.repeat(starts, counts) + offset, owner


def ear_clip(xy: Array, scale: Values) -> tuple[Indices, Indices]:
    """Triangles of simple counter-clockwise polygons: xy (P, W, 2) padded with NaN past each
    polygon's vertex count; scale (P,) an area the ear threshold is relative to. Returns
    (triangles (T, 3) local vertex indices, polygon (T,) owner). Each round clips convex,
    empty ears with the best shapes (area over the squares of the sides), never two
    neighbours."""
    P, W = xy.shape[:2]
    n = np.sum(~np.isnan(xy[..., 0]), axis=1)
    k = np.arange(W)
    nxt = np.where(k[None] + 1 < n[:, None], k[None] + 1, 0)
    prv = np.where(k[None] > 0, k[None] - 1, n[:, None] - 1)
    alive = k[None] < n[:, None]
    left = n.copy()
    tris, owner = [], []
    rows = np.arange(P)
    tiny = EAR_AREA * scale
    while True:
        act = np.flatnonzero(left > 3)
        if not len(act):
            break
        x, al = xy[act], alive[act]
        pv, nv = prv[act], nxt[act]
        a = np.take_along_axis(x, pv[..., None], axis=1)
        c = np.take_along_axis(x, nv[..., None], axis=1)
        ab, bc, ca = x - a, c - x, a - c
        area2 = ab[..., 0] * (c - a)[..., 1] - ab[..., 1] * (c - a)[..., 0]
        convex = al & (area2 > 2 * tiny[act, None])
        # any other live vertex inside or on the ear (a, b, c) blocks it: only a reflex or
        # flat one can, so polygons without such vertices (convex ones) skip the test, and
        # only convex ears are tested (the others are no ears anyway)
        blocker = al & ~convex
        row, ear = np.nonzero(convex & blocker.any(axis=1)[:, None])
        blocked = np.zeros_like(convex)
        if len(row):
            q = x[row]  # (E, W, 2) candidates q against the E ears

            def side(p0, d):
                r = q - p0[row, ear][:, None, :]
                return d[row, ear, None, 0] * r[..., 1] - d[row, ear, None, 1] * r[..., 0]

            eps = -tiny[act[row], None]
            inside = (side(a, ab) >= eps) & (side(x, bc) >= eps) & (side(c, ca) >= eps)
            others = blocker[row] & (k[None] != ear[:, None]) \
                & (k[None] != pv[row, ear][:, None]) & (k[None] != nv[row, ear][:, None])
            blocked[row, ear] = np.any(inside & others, axis=1)
        quality = area2 / (np.sum(ab ** 2, -1) + np.sum(bc ** 2, -1) + np.sum(ca ** 2, -1))
        good = convex & ~blocked
        score = np.where(good, quality, np.where(al, -np.inf, np.nan))
        fallback = ~good.any(axis=1)  # no clean ear (not a simple polygon): the fullest
        score[fallback] = np.where(al[fallback], area2[fallback], -np.inf)
        best = np.nanargmax(score, axis=1)
        # every ear better than both neighbours' and half as good as the best goes at once
        # (no two neighbours: each clipped ear keeps its triangle); else the best alone
        s_prev = np.take_along_axis(score, pv, axis=1)
        s_next = np.take_along_axis(score, nv, axis=1)
        top = np.nanmax(score, axis=1, keepdims=True)
        chosen = good & (score > s_prev) & (score >= s_next) & (score >= 0.5 * top)
        chosen[left[act] - chosen.sum(axis=1) < 3] = False
        alone = ~chosen.any(axis=1)
        chosen[rows[:len(act)][alone], best[alone]] = True
        r, ear = np.nonzero(chosen)
        pe, ne = pv[r, ear], nv[r, ear]
        tris.append(np.column_stack([pe, ear, ne]))
        owner.append(act[r])
        alive[act[r], ear] = False
        nxt[act[r], pe] = ne
        prv[act[r], ne] = pe
        left[act] -= chosen.sum(axis=1)
    last = np.flatnonzero(left == 3)
    if len(last):
        b = np.argmax(alive[last], axis=1)
        tris.append(np.column_stack([prv[last, b], b, nxt[last, b]]))
        owner.append(last)
    if not tris:
        return np.zeros((0, 3), dtype=int), np.zeros(0, dtype=int)
    return np.concatenate(tris), np.concatenate(owner)


def _triangulate(pieces_xy, pieces_index, starts, counts, scale):
    """ear_clip over pieces bucketed by size (padding to the next power of two)."""
    out, patch_of = [], []
    width = np.maximum(4, 2 ** np.ceil(np.log2(np.maximum(counts, 1))).astype(int))
    for w in np.unique(width):
        sel = np.flatnonzero(width == w)
        xy = np.full((len(sel), w, 2), np.nan)
        flat, own = _ragged(starts[sel], counts[sel])
        col = flat - np.repeat(starts[sel], counts[sel])
        xy[own, col] = pieces_xy[flat]
        tri, poly = ear_clip(xy, scale[sel])
        out.append(pieces_index[starts[sel][poly][:, None] + tri])
        patch_of.append(sel[poly])
    return np.concatenate(out), np.concatenate(patch_of)


def clip(
        surface: BSplineSurface, us: Parameters, vs: Parameters
) -> tuple[Parameters, tuple[Indices, Parameters, Mask, Indices], Indices,
           tuple[Indices, Indices], tuple[Parameters, Parameters]]:
    """The trimmed region of the grid us x vs: (uv of the trim vertices (m, 2), their
    (curve, t, exact, loop), triangles (F, 3) indexing grid vertices iu * nv + iv first, then
    the trim vertices, each triangle's cell (i, j), the grid lines used (us, vs))."""
    points, curve, t, exact, loop, (us, vs) = trim_polygons(surface, us, vs)
    nu, nv = len(us), len(vs)
    grid_count = nu * nv
    m = len(points)
    # edges and their cells, chains of consecutive edges in one cell (per loop, cyclic)
    first = np.r_[0, np.flatnonzero(np.diff(loop)) + 1]
    nxt_point = np.arange(1, m + 1)
    last = np.r_[first[1:], m] - 1
    nxt_point[last] = first
    ci, cj = _cells(points, points[nxt_point], us, vs)
    cell = ci * (nv - 1) + cj
    prev_edge = np.arange(-1, m - 1)
    prev_edge[first] = last
    starts = np.flatnonzero(cell != cell[prev_edge])  # a chain starts at these edges
    # each chain: its first edge, its number of edges (to the next start in its loop)
    start_loop = loop[starts]
    following = np.r_[starts[1:], 0]
    wraps = np.r_[start_loop[1:] != start_loop[:-1], True]
    loop_first_start = starts[np.searchsorted(start_loop, start_loop)]
    following = np.where(wraps, loop_first_start, following)
    loop_len = (last - first + 1)[start_loop]
    lf = first[start_loop]
    size = np.mod((following - lf) - (starts - lf), loop_len)
    size = np.where(size == 0, loop_len, size)
    chain_cell = cell[starts]
    ch_i, ch_j = ci[starts], cj[starts]
    entry = starts  # point index of the chain's first vertex
    exit_ = np.mod(starts - lf + size, loop_len) + lf  # its last vertex
    n_chain = len(starts)
    s_in = _perimeter(points[entry], ch_i, ch_j, us, vs)
    s_out = _perimeter(points[exit_], ch_i, ch_j, us, vs)
    # per cell, boundary points in counter-clockwise order (exit before entry where equal)
    key_cell = np.r_[chain_cell, chain_cell]
    key_s = np.r_[s_out, s_in]
    key_kind = np.r_[np.zeros(n_chain, int), np.ones(n_chain, int)]
    order = np.lexsort((key_kind, key_s, key_cell))
    pos = np.empty(2 * n_chain, dtype=int)
    pos[order] = np.arange(2 * n_chain)
    sorted_cell = key_cell[order]
    group_first = np.r_[0, np.flatnonzero(np.diff(sorted_cell)) + 1]
    group_of = np.repeat(np.arange(len(group_first)),
                         np.diff(np.r_[group_first, 2 * n_chain]))
    succ_pos = pos[:n_chain] + 1
    group_end = np.r_[group_first[1:], 2 * n_chain]
    succ_pos = np.where(succ_pos >= group_end[group_of[pos[:n_chain]]],
                        group_first[group_of[pos[:n_chain]]], succ_pos)
    succ = order[succ_pos]
    if np.any(succ < n_chain):
        raise InputError(f"{surface.name}: trimming loops cross or touch (a boundary point "
                         f"of a cut cell is not followed by an entry)")
    nxt_chain = succ - n_chain
    # corners passed from each exit to the next entry, counter-clockwise
    s_next = s_in[nxt_chain]
    s_end = np.where(s_next >= s_out, s_next, s_next + 4.0)
    lo_corner = np.floor(s_out).astype(int) + 1
    hi_corner = np.ceil(s_end).astype(int) - 1
    n_corner = np.maximum(hi_corner - lo_corner + 1, 0)
    corner_k, corner_owner = _ragged(lo_corner, n_corner)
    corner_k = np.mod(corner_k, 4)
    di, dj = np.array([0, 1, 1, 0])[corner_k], np.array([0, 0, 1, 1])[corner_k]
    corner_vertex = (ch_i[corner_owner] + di) * nv + ch_j[corner_owner] + dj
    # pieces: cycles of chains; each chain contributes its points (entry .. exit) + corners
    piece, rank = _cycles(nxt_chain)
    chain_order = np.lexsort((rank, piece))
    # flat vertex sequence: for each chain in order, its points then its corners
    pts_flat, pts_owner = _ragged(np.zeros(n_chain, int), size + 1)
    pts_index = lf[pts_owner] + np.mod(entry[pts_owner] - lf[pts_owner] + pts_flat,
                                       loop_len[pts_owner])
    seq_vertex = np.r_[pts_index + grid_count, corner_vertex]
    seq_owner = np.r_[pts_owner, corner_owner]
    seq_sub = np.r_[pts_flat, size[corner_owner] + 1 + np.arange(len(corner_owner))
                    - np.repeat(np.cumsum(n_corner) - n_corner, n_corner)]
    chain_rank = np.empty(n_chain, dtype=int)
    chain_rank[chain_order] = np.arange(n_chain)
    seq = np.lexsort((seq_sub, chain_rank[seq_owner]))
    seq_vertex, seq_owner = seq_vertex[seq], seq_owner[seq]
    piece_of_seq = piece[seq_owner]
    piece_ids, piece_start, piece_count = np.unique(piece_of_seq, return_index=True,
                                                    return_counts=True)
    grid_uv = np.stack(np.meshgrid(us, vs, indexing="ij"), axis=-1).reshape(-1, 2)
    all_uv = np.r_[grid_uv, points]
    seq_xy = all_uv[seq_vertex]
    cell_area = (np.diff(us)[ch_i] * np.diff(vs)[ch_j])[piece_ids]
    triangles, owner = _triangulate(seq_xy, seq_vertex, piece_start, piece_count, cell_area)
    tri_cell = (ch_i[piece_ids][owner], ch_j[piece_ids][owner])
    # whole cells: no chain in them, centre inside the loops (even-odd over all edges)
    cut = np.zeros((nu - 1) * (nv - 1), dtype=bool)
    cut[chain_cell] = True
    free = np.flatnonzero(~cut)
    kept = free
    if len(free):
        fi, fj = np.divmod(free, nv - 1)
        # a run of free cells along v meets no loop: one centre decides for the run
        run = np.cumsum(np.r_[True, (np.diff(free) != 1) | (np.diff(fi) != 0)]) - 1
        head = np.r_[0, np.flatnonzero(np.diff(run)) + 1]
        centre = np.column_stack([0.5 * (us[fi[head]] + us[fi[head] + 1]),
                                  0.5 * (vs[fj[head]] + vs[fj[head] + 1])])
        kept = free[inside_loops(centre, points, points[nxt_point])[run]]
    ki, kj = np.divmod(kept, nv - 1)
    a = ki * nv + kj
    quads = np.column_stack([a, a + nv, a + nv + 1, a + 1])
    whole = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    faces = np.concatenate([whole, triangles])
    face_i = np.r_[ki, ki, tri_cell[0]]
    face_j = np.r_[kj, kj, tri_cell[1]]
    return points, (curve, t, exact, loop), faces, (face_i, face_j), (us, vs)


def inside_loops(q: Points, a: Points, b: Points, chunk: int = 1 << 21) -> Mask:
    """Even-odd test of points q (K, 2) against the closed polygons' edges a -> b (E, 2)."""
    out = np.zeros(len(q), dtype=bool)
    step = max(1, chunk // max(len(a), 1))
    for lo in range(0, len(q), step):
        x, y = q[lo:lo + step, 0, None], q[lo:lo + step, 1, None]
        straddle = (a[:, 1] > y) != (b[:, 1] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        out[lo:lo + step] = np.sum(straddle & (x < xc), axis=1) % 2 == 1
    return out
