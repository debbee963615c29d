"""Fitting bicubic patches to the exact offset O = S + d N, and measuring how far a fit is from it.

The tools the offset approximations share (Satoh et al. Sec. 2 baselines, Sec. 3.2 Step 1-2,
the pair method of core/pair.py):
- the exact offset and its derivatives up to the twist O_uv (corner data of Hermite patches),
- where the offset folds (d kappa >= 1, the cusp scan of the pair method and its baselines),
- cubic Bernstein bases, Hermite patches from corner data (Farouki), Hoschek's boundary cubic
  (end points and end tangent directions fixed, least squares on samples), least-squares inner
  control points of a bicubic Bezier patch with fixed boundary rows (NURBS Book Sec. 9.4),
- patch nets (patch (i, j) = net[3i:3i+4, 3j:3j+4]) as one bicubic B-spline (C0 or C1),
- the distance from points to a surface by Newton nearest points (the paper's profile error).
Every function works on whole batches (all patches, all samples) at once.
"""
import numpy as np

from .bspline import BSplineSurface
from .differential import cross, curvatures, norm, unit_normals

NEWTON_STEPS = 12
DEGENERATE_NUDGE = 1e-5   # a corner on a collapsed edge is evaluated this fraction inside


def dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


# ---------------------------------------------------------------- the exact offset

def offset_points(surface, distance, u, v, grid=False):
    """O = S + d N at scattered (u, v) (or on the grid u x v), with the limit normal on
    collapsed edges (first derivatives only; the second ones just where the normal is
    degenerate)."""
    u, v = np.atleast_1d(np.asarray(u, dtype=float)), np.atleast_1d(np.asarray(v, dtype=float))
    ders = surface.derivatives(u, v, 1, grid=grid)
    normals, degenerate = unit_normals(ders)
    if np.any(degenerate):
        iu, iv = np.nonzero(degenerate) if grid else (degenerate, degenerate)
        normals[degenerate] = surface.normals(u[iu], v[iv])[0]
    return ders[0, 0] + distance * normals


def offset_derivatives(surface, distance, u, v, twist=True, nudge_poles=True):
    """(O, O_u, O_v, O_uv) of the exact offset at scattered (u, v); (O, O_u, O_v) without the
    twist.

    n = S_u x S_v, N = n / |n|; n_u = S_uu x S_v + S_u x S_uv, n_v = S_uv x S_v + S_u x S_vv,
    n_uv = S_uuv x S_v + S_uu x S_vv + S_u x S_uvv; N_u = (n_u - N (N.n_u)) / |n| and
    N_uv = [n_uv - N_v (N.n_u) - N (N_v.n_u + N.n_uv)] / |n| - N_u (N.n_v) / |n| (the
    derivative of N_u along v). Where |n| vanishes (a pole) the data are taken a step
    DEGENERATE_NUDGE of the domain inside (nudge_poles: Farouki's method needs a non-degenerate
    offset), or else O keeps its exact point S + d N with the limit normal and the derivatives
    of N are taken as 0 there (the pair method: its corner points stay on the exact offset).
    """
    u, v = np.array(u, dtype=float), np.array(v, dtype=float)
    order = 3 if twist else 2
    ders = surface.derivatives(u, v, order)
    bad = _pole(ders)
    if nudge_poles and np.any(bad):
        (u0, u1), (v0, v1) = surface.domain
        u[bad] += np.where(u[bad] < 0.5 * (u0 + u1), 1, -1) * DEGENERATE_NUDGE * (u1 - u0)
        v[bad] += np.where(v[bad] < 0.5 * (v0 + v1), 1, -1) * DEGENERATE_NUDGE * (v1 - v0)
        ders = surface.derivatives(u, v, order)
        bad = np.zeros_like(bad)
    su, sv, suu, suv, svv = ders[1, 0], ders[0, 1], ders[2, 0], ders[1, 1], ders[0, 2]
    n = cross(su, sv)
    length = np.where(bad, 1.0, norm(n))[:, None]
    unit = n / length
    inv = np.where(bad[:, None], 0.0, 1.0 / length)  # at a pole kept in place: N_u = N_v = 0
    if np.any(bad):
        unit[bad] = surface.normals(u, v, ders=ders)[0][bad]  # the limit normal
    n_u = cross(suu, sv) + cross(su, suv)
    n_v = cross(suv, sv) + cross(su, svv)
    unit_u = (n_u - unit * dot(unit, n_u)[:, None]) * inv
    unit_v = (n_v - unit * dot(unit, n_v)[:, None]) * inv
    offset = (ders[0, 0] + distance * unit, su + distance * unit_u, sv + distance * unit_v)
    if not twist:
        return offset
    n_uv = cross(ders[2, 1], sv) + cross(suu, svv) + cross(su, ders[1, 2])
    unit_uv = ((n_uv - unit_v * dot(unit, n_u)[:, None]
                - unit * (dot(unit_v, n_u) + dot(unit, n_uv))[:, None]) * inv
               - unit_u * (dot(unit, n_v)[:, None] * inv))
    return offset + (suv + distance * unit_uv,)


def _pole(ders):
    """Where |S_u x S_v| vanishes (relative to the largest |S_u|^2 + |S_v|^2 of the batch)."""
    scale = dot(ders[1, 0], ders[1, 0]).max(initial=0.0) + dot(ders[0, 1], ders[0, 1]).max(
        initial=0.0)
    return norm(cross(ders[1, 0], ders[0, 1])) <= 1e-10 * max(scale, 1e-300)


def fold_region(surface, distance, u, v):
    """Where the offset folds (cusps) on the grid u x v: d kappa >= 1 for a principal curvature
    kappa (signed along S_u x S_v, so positive d moves along the normal: O_u = (I - d W) S_u is
    singular at d kappa = 1). None, or (the largest d kappa, (u_lo, u_hi), (v_lo, v_hi)) with
    the parameter box of the folding grid points (collapsed-edge points left out)."""
    ders = surface.derivatives(u, v, 2, grid=True)
    normals, degenerate, _ = surface.normals(u, v, grid=True, ders=ders)
    _, _, kmin, kmax = curvatures(ders, normals)
    worst = np.where(degenerate, 0.0, np.maximum(distance * kmin, distance * kmax))
    bad = worst >= 1.0
    if not np.any(bad):
        return None
    iu, iv = np.nonzero(bad)
    return float(worst.max()), (u[iu.min()], u[iu.max()]), (v[iv.min()], v[iv.max()])


# ---------------------------------------------------------------- Bezier fitting

def bernstein(t, nderiv=0):
    """Cubic Bernstein polynomials and derivatives at t (any shape, a scalar as one value):
    (nderiv + 1,) + t.shape + (4,)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    s = 1.0 - t
    out = np.empty((nderiv + 1,) + t.shape + (4,))
    out[0, ..., 0], out[0, ..., 1] = s * s * s, 3 * t * s * s
    out[0, ..., 2], out[0, ..., 3] = 3 * t * t * s, t * t * t
    if nderiv >= 1:
        out[1, ..., 0], out[1, ..., 1] = -3 * s * s, 3 * s * (s - 2 * t)
        out[1, ..., 2], out[1, ..., 3] = 3 * t * (2 * s - t), 3 * t * t
    if nderiv >= 2:
        out[2, ..., 0], out[2, ..., 1] = 6 * s, 6 * (t - 2 * s)
        out[2, ..., 2], out[2, ..., 3] = 6 * (s - 2 * t), 6 * t
    return out


def hermite_nets(corner, du, dv):
    """Bezier control points of bicubic Hermite patches (Farouki 1986): corner = (O, O_u, O_v,
    O_uv) on a grid of nodes (mu + 1, mv + 1, 3) each, du (mu,), dv (mv,) the cell sizes.

    P_10 = O + O_u du / 3, P_01 = O + O_v dv / 3, P_11 = O + (O_u du + O_v dv) / 3
    + O_uv du dv / 9, and the mirror images at the other corners. Returns the C0 net
    (3 mu + 1, 3 mv + 1, 3) holding every patch; neighbours share their corner data, so they
    join C1 (their edge curves and cross derivatives are built from the same Hermite data).
    """
    o, ou, ov, ouv = corner
    mu, mv = len(du), len(dv)
    net = np.zeros((3 * mu + 1, 3 * mv + 1, 3))
    a = (np.asarray(du, dtype=float) / 3.0)[:, None, None]
    b = (np.asarray(dv, dtype=float) / 3.0)[None, :, None]

    def every_third(start, count):
        return slice(start, start + 3 * count, 3)
    # each patch corner: (net offset, node slice, sign into the patch) per direction
    for cu, iu, su in ((0, slice(0, mu), 1), (3, slice(1, mu + 1), -1)):
        for cv, iv, sv in ((0, slice(0, mv), 1), (3, slice(1, mv + 1), -1)):
            step_u, step_v = su * a * ou[iu, iv], sv * b * ov[iu, iv]
            rows, cols = every_third(cu, mu), every_third(cv, mv)
            rows_in, cols_in = every_third(cu + su, mu), every_third(cv + sv, mv)
            net[rows, cols] = o[iu, iv]
            net[rows_in, cols] = o[iu, iv] + step_u
            net[rows, cols_in] = o[iu, iv] + step_v
            net[rows_in, cols_in] = o[iu, iv] + step_u + step_v + su * sv * a * b * ouv[iu, iv]
    return net


def end_tangent_cubics(t, points, p0, p3, d0, d3, edge=None):
    """Hoschek's boundary cubics: control points (k, 4, 3) of cubics through p0 and p3 (k, 3)
    with P1 = p0 + alpha d0, P2 = p3 - beta d3 (the end tangent directions kept), alpha and beta
    by least squares (2 x 2 normal equations, all cubics at once) on `points` (k, m, 3) at the
    local parameters t (m,) in [0, 1], or, given `edge` (M,), on points (M, 3) at t (M,) each
    belonging to cubic edge[i] (any number of samples per cubic)."""
    count = len(p0)
    if edge is None:
        edge = np.repeat(np.arange(count), len(t))
        t, points = np.tile(t, count), points.reshape(-1, 3)
    b = bernstein(t)[0]
    resid = points - (b[:, :1] + b[:, 1:2]) * p0[edge] - (b[:, 2:3] + b[:, 3:]) * p3[edge]
    w0, w1 = b[:, 1:2] * d0[edge], -b[:, 2:3] * d3[edge]

    def total(values):
        return np.bincount(edge, weights=values, minlength=count)
    m00, m01, m11 = total(dot(w0, w0)), total(dot(w0, w1)), total(dot(w1, w1))
    r0, r1 = total(dot(w0, resid)), total(dot(w1, resid))
    # a tiny pull towards the Hermite lengths (alpha = beta = 1) keeps collapsed tangents solvable
    ridge = 1e-12 * (m00 + m11) + 1e-300
    m00, m11, r0, r1 = m00 + ridge, m11 + ridge, r0 + ridge, r1 + ridge
    det = m00 * m11 - m01 * m01
    ok = det > 1e-24 * (m00 * m11 + 1e-300)
    det = np.where(ok, det, 1.0)
    alpha = np.where(ok, (r0 * m11 - r1 * m01) / det, 1.0)  # collapsed edge: Hermite lengths
    beta = np.where(ok, (r1 * m00 - r0 * m01) / det, 1.0)
    return np.stack([p0, p0 + alpha[:, None] * d0, p3 - beta[:, None] * d3, p3], axis=1)


def inner_points(nets, su, sv, points):
    """Least-squares inner control points P_11, P_12, P_21, P_22 of bicubic Bezier patches whose
    boundary rows are fixed: nets (k, 4, 4, 3), samples at local (su[i], sv[i]) in [0, 1]^2
    (the same for every patch), points (k, m, 3). Returns the nets with the inner points set.

    Minimises sum |sum_ab B_a(su) B_b(sv) P_ab - X|^2 over the free points (NURBS Book Sec. 9.4):
    one design matrix, all patches as right-hand sides."""
    design = np.einsum("ma,mb->mab", bernstein(su)[0], bernstein(sv)[0]).reshape(len(su), 16)
    free = np.zeros((4, 4), dtype=bool)
    free[1:3, 1:3] = True
    free = free.ravel()
    fixed_part = np.einsum("mf,kfc->kmc", design[:, ~free], nets.reshape(len(nets), 16, 3)[:, ~free])
    rhs = np.moveaxis(points - fixed_part, 0, 1).reshape(len(su), -1)  # (m, k * 3)
    solution, *_ = np.linalg.lstsq(design[:, free], rhs, rcond=None)
    out = nets.reshape(len(nets), 16, 3).copy()
    out[:, free] = np.moveaxis(solution.reshape(4, len(nets), 3), 1, 0)
    return out.reshape(nets.shape)


def patch_view(net, mu, mv):
    """The (mu, mv, 4, 4, 3) patches of a C0 net, as a copy."""
    idx_u = 3 * np.arange(mu)[:, None] + np.arange(4)
    idx_v = 3 * np.arange(mv)[:, None] + np.arange(4)
    return net[idx_u[:, None, :, None], idx_v[None, :, None, :]]


def patch_nets(net, mu, mv):
    """The (mu * mv, 4, 4, 3) patches of a C0 net, row by row, as a copy."""
    return patch_view(net, mu, mv).reshape(mu * mv, 4, 4, 3)


def subdivide(breaks, n):
    """Each interval of `breaks` cut into n equal parts."""
    steps = np.linspace(0.0, 1.0, n + 1)[:-1]
    inner = (breaks[:-1, None] + np.diff(breaks)[:, None] * steps).ravel()
    return np.r_[inner, breaks[-1]]


def bisect(breaks, which):
    """The breaks with the intervals picked by the mask `which` cut in half (Sec. 3.2 Step 2's
    subdivision of failing patches)."""
    return np.sort(np.r_[breaks, 0.5 * (breaks[:-1] + breaks[1:])[which]])


def net_surface(net, breaks_u, breaks_v, name="patches", meta=None, multiplicity=3):
    """A patch net as one bicubic B-spline: interior breaks of multiplicity 3 (the C0 net as it
    is: the shared rows of neighbouring patches are one row of the net) or 2 (a C1 net: the
    joint rows are implied by their neighbours and dropped)."""
    def knots(breaks):
        return np.r_[[breaks[0]] * 4, np.repeat(np.asarray(breaks[1:-1], dtype=float),
                                                multiplicity), [breaks[-1]] * 4]

    def kept_rows(cells):
        rows = np.arange(3 * cells + 1)
        return np.delete(rows, 3 * np.arange(1, cells)) if multiplicity == 2 else rows
    points = net[np.ix_(kept_rows(len(breaks_u) - 1), kept_rows(len(breaks_v) - 1))]
    return BSplineSurface((3, 3), (knots(breaks_u), knots(breaks_v)), points, name=name, meta=meta)


# ---------------------------------------------------------------- distances

def nearest_distances(surface, points, u, v):
    """Distance from each point to the surface and the foot parameters: Newton's method on
    (F - p).F_u = (F - p).F_v = 0 from (u, v), Gauss-Newton where the Hessian is not positive
    definite, clamped to the domain; the smallest distance met is kept. Points whose step has
    become negligible drop out of the iteration."""
    (u0, u1), (v0, v1) = surface.domain
    u, v = np.array(u, dtype=float), np.array(v, dtype=float)
    best = np.full(len(points), np.inf)
    best_u, best_v = u.copy(), v.copy()
    active = np.arange(len(points))
    settled = 1e-13 * max(u1 - u0, v1 - v0)
    for step in range(NEWTON_STEPS + 1):
        au, av = u[active], v[active]
        ders = surface.derivatives(au, av, 0 if step == NEWTON_STEPS else 2)
        r = ders[0, 0] - points[active]
        dist = norm(r)
        better = dist < best[active]
        idx = active[better]
        best[idx], best_u[idx], best_v[idx] = dist[better], au[better], av[better]
        if step == NEWTON_STEPS or len(active) == 0:
            break
        fu, fv = ders[1, 0], ders[0, 1]
        gu, gv = dot(fu, r), dot(fv, r)
        guu, guv, gvv = dot(fu, fu), dot(fu, fv), dot(fv, fv)
        huu, huv, hvv = guu + dot(ders[2, 0], r), guv + dot(ders[1, 1], r), gvv + dot(ders[0, 2], r)
        pd = (huu > 0) & (huu * hvv - huv * huv > 0)
        huu, huv, hvv = np.where(pd, huu, guu), np.where(pd, huv, guv), np.where(pd, hvv, gvv)
        det = huu * hvv - huv * huv
        det = np.where(np.abs(det) > 1e-300, det, 1e-300)
        nu = np.clip(au - (hvv * gu - huv * gv) / det, u0, u1)
        nv = np.clip(av - (huu * gv - huv * gu) / det, v0, v1)
        moving = np.maximum(np.abs(nu - au), np.abs(nv - av)) > settled
        u[active], v[active] = nu, nv
        # a point whose last step was negligible is evaluated once more (its best) and dropped
        done = active[~moving]
        if len(done):
            final = surface.derivatives(u[done], v[done], 0)[0, 0]
            dist_done = norm(final - points[done])
            better = dist_done < best[done]
            best[done[better]] = dist_done[better]
            best_u[done[better]], best_v[done[better]] = u[done[better]], v[done[better]]
        active = active[moving]
    return best, best_u, best_v


def offset_error(result, source, distance, grid=61):
    """The largest distance from the exact offset of `source` (on a grid x grid parameter grid
    with every knot of the result) to the `result` surface, by Newton nearest points started
    at the same parameters (the result lives on the source's domain)."""
    (u0, u1), (v0, v1) = source.domain
    u = np.unique(np.r_[np.linspace(u0, u1, grid), np.clip(result.knots[0], u0, u1)])
    v = np.unique(np.r_[np.linspace(v0, v1, grid), np.clip(result.knots[1], v0, v1)])
    uu, vv = (a.ravel() for a in np.meshgrid(u, v, indexing="ij"))
    exact = offset_points(source, distance, uu, vv)
    dist, _, _ = nearest_distances(result, exact, uu, vv)
    return float(dist.max())
