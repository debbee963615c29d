"""Offsets of two G1-joined surfaces as two C1 bicubic B-splines with no gap and no crease on
their common boundary: Satoh, Matsuyama, Konno, Tokuyama, "High-quality approximation technique
for two G1-continuous offset surfaces" (Sections 3.2-3.3, Eqs. 3.1-3.30, Appendix).

Each surface is handled in a canonical parameter frame (s, t) in [0, 1]^2: s runs across the
common boundary (s = 0 on it, into the surface), t along it, the same way on both surfaces.
The piecewise bicubic Bezier patches of one surface form a tensor grid (s breaks x t breaks),
stored as one C0 control net of (3 ms + 1) x (3 mt + 1) points: patch (i, j) is
net[3i:3i+4, 3j:3j+4]; nodes, patch edges and the Becker adjustments are slices of it. Both
surfaces share the t breaks, so their patches meet one-on-one along the common boundary
(Step 4), and they share row 0 of the net (the common boundary curves R, Sec. 3.3.1).

Pipeline (one round per refinement, repeated until every patch is within the tolerance):
  Step 1  patch edges: constrained least squares on adaptive samples (angle tolerance); inner
          points: least squares on the product samples.
  Step 3  Becker's C1 adjustments, Eqs. 3.1-3.6.
  Step 4  at least four couples along the common boundary, one-on-one (shared t breaks).
  3.3     G1 + C1 along the common boundary: alpha (3.14), gamma = 0 at the couples' joints
          (3.12), V_k (3.15), the least-squares moves 3.16-3.30 (Appendix A.1-A.3).
  Step 2  profile error by Newton nearest points at the fitting samples and a check grid;
          bisection of the failing patches (their grid row / column).
  check   once every sample passes: the error of the two B-splines as docs/DESIGN.md defines it,
          the distance from the exact offset measured both ways on a dense grid with
          nearest-point refinement (fitting.offset_distances); where it misses the tolerance,
          Step 2's bisection of the patches holding the missing samples, and again (at most
          MAX_DENSE_REFINEMENTS times; still missing: flagged).
Finally the nets become two bicubic B-splines with interior knots of multiplicity 2.

Each result's meta: method, distance, tolerance, angle_tolerance, source, degree, patches,
grid, couples, alpha, rounds (refinement rounds, dense ones included), dense_refinements,
closed_boundary, max_gap and max_crease_deg (boundary.measure_join of the two results), and
the error figures of fitting.OffsetDistance.meta: max_error (the sampled Hausdorff distance
from the exact offset, the larger direction), max_error_to_offset (result -> offset),
max_error_from_offset (offset -> result), error_measure ("sampled"), measured on a
REPORT_GRID^2 grid of the source's domain plus every knot.
"""
import functools
import time
from dataclasses import dataclass, field

import numpy as np

from ...geometry import boundary as common, nearest
from ...splines.bspline import BSplineSurface, default_tolerance
from ...splines.differential import cross, norm
from ...errors import InputError
from ..fitting import (bernstein, bisect, dot, end_tangent_cubics, fold_region, net_surface,
                       MEASURE_GRID, offset_derivatives, offset_distances, offset_points,
                       patch_nets)

DEFAULT_ANGLE_DEG = 1.0          # the paper's angle tolerance
MIN_COUPLES = 4                  # Step 4: at least four couples of patches on the boundary
MAX_ROUNDS = 16                  # refinement rounds before giving up (and flagging)
MAX_EDGE_DEPTH = 7               # adaptive bisections of a patch edge (4 * 2^7 segments)
CHECK_GRID = 8                   # per patch and direction: extra points the error is measured at
REPORT_GRID = MEASURE_GRID       # per direction: the dense grid of meta["max_error"]
MAX_DENSE_REFINEMENTS = 3        # bisections where the dense check misses, before flagging
JOIN_SAMPLES = 400               # boundary points of meta["max_gap"] / meta["max_crease_deg"]
NEWTON_STEPS = 3
FAR_FACTOR = 3.0                 # Step 2: points this many tolerances off skip Newton
PARAMETER_MATCH = 1e-4           # the two edges' parameters must agree to this fraction


# ---------------------------------------------------------------- small algebra

def least_move_point(originals, slopes, offsets):
    """Appendix A.1-A.2: points X_i = m_i x + c_i (m_i scalars, c_i points) moved as little as
    possible from P_i: d/dx sum |X_i - P_i|^2 = 0 gives x = sum m_i (P_i - c_i) / sum m_i^2.
    Returns the moved points X_i."""
    slopes = [np.asarray(m, dtype=float)[..., None] for m in slopes]
    top = sum(m * (p - c) for m, p, c in zip(slopes, originals, offsets))
    x = top / sum(m * m for m in slopes)
    return [m * x + c for m, c in zip(slopes, offsets)]


def least_move_scalar(originals, bases, directions):
    """Appendix A.3: points X_i = c_i + lam w_i (one unknown scalar lam) moved as little as
    possible: lam = sum w_i.(P_i - c_i) / sum |w_i|^2 (0 where every w_i vanishes)."""
    top = sum(dot(w, p - c) for w, p, c in zip(directions, originals, bases))
    bottom = sum(dot(w, w) for w in directions)
    lam = np.where(bottom > 0, top / np.where(bottom > 0, bottom, 1.0), 0.0)
    return lam, [c + lam[..., None] * w for c, w in zip(bases, directions)]


def balance(a, b, c):
    """Eq. 3.11: (alpha, gamma) with alpha a + b + gamma c = 0 for coplanar a, b, c (the
    balance of three coplanar vectors; least squares if they are not quite coplanar)."""
    ca = cross(c, a)
    den = dot(ca, ca)
    den = np.where(den > 0, den, 1.0)
    return dot(cross(b, c), ca) / den, dot(cross(a, b), ca) / den


# ---------------------------------------------------------------- the exact offset in a frame

@dataclass
class Frame:
    """The canonical (s, t) frame of one surface: s = 0 on the common boundary, t along it
    (the same way on both surfaces). cross_axis: the native parameter s stands for (0: u)."""
    surface: BSplineSurface
    distance: float
    cross_axis: int
    s_range: tuple
    t_range: tuple

    def native(self, s, t):
        (s0, s1), (t0, t1) = self.s_range, self.t_range
        cross_value = s0 + np.asarray(s, dtype=float) * (s1 - s0)
        run_value = t0 + np.asarray(t, dtype=float) * (t1 - t0)
        return (cross_value, run_value) if self.cross_axis == 0 else (run_value, cross_value)

    def canonical(self, u, v):
        """The canonical (s, t) of native parameters (the inverse of `native`)."""
        (s0, s1), (t0, t1) = self.s_range, self.t_range
        cross_value, run_value = (u, v) if self.cross_axis == 0 else (v, u)
        return ((np.asarray(cross_value, dtype=float) - s0) / (s1 - s0),
                (np.asarray(run_value, dtype=float) - t0) / (t1 - t0))

    def points_grid(self, s, t):
        """Exact offset points on the grid s x t (canonical): (len(s), len(t), 3), by the
        source's grid evaluation (matrix products)."""
        u, v = self.native(s, t)
        points = offset_points(self.surface, self.distance, u, v, grid=True)
        return points if self.cross_axis == 0 else points.transpose(1, 0, 2)

    def offset(self, s, t):
        """Exact offset points and their s, t derivatives at canonical parameters."""
        s, t = np.broadcast_arrays(np.asarray(s, float).ravel(), np.asarray(t, float).ravel())
        u, v = self.native(s, t)
        point, o_u, o_v = offset_derivatives(self.surface, self.distance, u, v,
                                             twist=False, nudge_poles=False)
        o_cross, o_run = (o_u, o_v) if self.cross_axis == 0 else (o_v, o_u)
        return (point, o_cross * (self.s_range[1] - self.s_range[0]),
                o_run * (self.t_range[1] - self.t_range[0]))


def frame_of(surface, distance, edge, reverse):
    direction, side = edge
    dom = surface.domain
    s_range = (dom[direction][side], dom[direction][1 - side])
    t_range = tuple(dom[1 - direction][::-1]) if reverse else tuple(dom[1 - direction])
    return Frame(surface, distance, direction, s_range, t_range)


# ---------------------------------------------------------------- Step 1: patch edges

@dataclass
class EdgeFit:
    """Cubic edge curves: control points (E, 4, 3); their samples (edge id, local tau, point)."""
    points: np.ndarray
    sample_edge: np.ndarray
    sample_tau: np.ndarray
    sample_xyz: np.ndarray


def _tangent(frame, starts, steps, tau):
    """Exact offset point and derivative d/dtau along the edges p(tau) = start + tau step."""
    s = starts[:, 0] + tau * steps[:, 0]
    t = starts[:, 1] + tau * steps[:, 1]
    point, o_s, o_t = frame.offset(s, t)
    return point, o_s * steps[:, :1] + o_t * steps[:, 1:]


def _adaptive_samples(frame, starts, steps, angle_deg):
    """Step 1's sample points: four equal sections per edge, then bisect every section whose end
    tangents differ by more than the angle tolerance, until all sections pass (per edge, at
    the corners of the adaptive polyline). Returns edge id, tau, exact point, d/dtau of every
    sample (each evaluated once: the section ends of all levels)."""
    count = len(starts)
    cos_tol = np.cos(np.radians(angle_deg))
    edge = np.repeat(np.arange(count), 5)
    tau = np.tile(np.arange(5) / 4.0, count)
    point, deriv = _tangent(frame, starts[edge], steps[edge], tau)
    found = [(edge, tau, point, deriv)]
    # sections: (edge, index of the start sample, index of the end sample) in the newest level
    lo_idx = (np.arange(count)[:, None] * 5 + np.arange(4)).ravel()
    hi_idx = lo_idx + 1
    d_lo, d_hi, e_sec = deriv[lo_idx], deriv[hi_idx], edge[lo_idx]
    t_lo, t_hi = tau[lo_idx], tau[hi_idx]
    for _ in range(MAX_EDGE_DEPTH):
        l0, l1 = norm(d_lo), norm(d_hi)
        good = (l0 > 0) & (l1 > 0)
        cosine = np.where(good, dot(d_lo, d_hi) / np.where(good, l0 * l1, 1.0), 1.0)
        split = cosine < cos_tol
        if not np.any(split):
            break
        e_sec, t_lo, t_hi, d_lo, d_hi = (x[split] for x in (e_sec, t_lo, t_hi, d_lo, d_hi))
        t_mid = 0.5 * (t_lo + t_hi)
        p_mid, d_mid = _tangent(frame, starts[e_sec], steps[e_sec], t_mid)
        found.append((e_sec, t_mid, p_mid, d_mid))
        e_sec, t_lo, t_hi = np.r_[e_sec, e_sec], np.r_[t_lo, t_mid], np.r_[t_mid, t_hi]
        d_lo, d_hi = np.concatenate([d_lo, d_mid]), np.concatenate([d_mid, d_hi])
    edge, tau, point, deriv = (np.concatenate(x) for x in zip(*found))
    return edge, tau, point, deriv


def fit_edges(frame, starts, steps, angle_deg):
    """Step 1, boundary curves (after Hoschek): cubic Bezier edges through the exact end points
    with end tangents along the exact ones, P1 = P0 + l0 T0, P2 = P3 - l1 T1 (T the d/dtau
    derivatives / 3), l0, l1 by least squares on the adaptive samples (fitting.end_tangent_cubics,
    all edges at once)."""
    count = len(starts)
    edge, tau, xyz, deriv = _adaptive_samples(frame, starts, steps, angle_deg)
    first, last = np.nonzero(tau == 0.0)[0][:count], np.nonzero(tau == 1.0)[0][:count]
    points = end_tangent_cubics(tau, xyz, xyz[first], xyz[last], deriv[first] / 3.0,
                                deriv[last] / 3.0, edge)
    return EdgeFit(points, edge, tau, xyz)


# ---------------------------------------------------------------- Step 1 + 3: one surface

@dataclass
class SurfaceFit:
    """One surface's patch grid: net (3 ms + 1, 3 mt + 1, 3) and the samples its error is
    measured at: the edge samples (canonical s, t, exact point, kind 0: on a t-edge, 1: on an
    s-edge) and per patch product grids (SampleGrid: kind 2 the inner fitting samples, kind 3
    the check grid)."""
    frame: Frame
    s_breaks: np.ndarray
    t_breaks: np.ndarray
    net: np.ndarray
    edge_st: np.ndarray
    edge_xyz: np.ndarray
    edge_kind: np.ndarray
    grids: list
    periodic: bool = False

    @property
    def shape(self):
        return len(self.s_breaks) - 1, len(self.t_breaks) - 1

    @functools.cached_property
    def samples(self):
        """All samples flat: canonical (s, t), kind, patch, local sig, tau, exact point (edge
        samples first, then the grids in order)."""
        ms, mt = self.shape
        patch, sig, tau = local_parameters(self, self.edge_st)
        st, kind, patches, sigs, taus, xyz = [self.edge_st], [self.edge_kind], [patch], [sig], \
            [tau], [self.edge_xyz]
        for g in self.grids:
            l_s, l_t = (x.ravel() for x in np.meshgrid(g.sig, g.tau, indexing="ij"))
            s0, s1 = self.s_breaks[g.i], self.s_breaks[g.i + 1]
            t0, t1 = self.t_breaks[g.j], self.t_breaks[g.j + 1]
            st.append(np.stack([s0 + l_s * (s1 - s0), t0 + l_t * (t1 - t0)], axis=1))
            kind.append(np.full(l_s.size, g.kind))
            patches.append(np.full(l_s.size, g.i * mt + g.j))
            sigs.append(l_s)
            taus.append(l_t)
            xyz.append(g.xyz.reshape(-1, 3))
        return tuple(map(np.concatenate, (st, kind, patches, sigs, taus, xyz)))


@dataclass
class SampleGrid:
    """Samples of patch (i, j) at the local product grid sig x tau, exact points (ns, nt, 3)."""
    i: int
    j: int
    sig: np.ndarray
    tau: np.ndarray
    xyz: np.ndarray
    kind: int

    def __post_init__(self):
        self.bs, self.bt_t = bernstein(self.sig)[0], bernstein(self.tau)[0].T


def _patch_of(breaks, values):
    return np.clip(np.searchsorted(breaks, values, side="right") - 1, 0, len(breaks) - 2)


def fit_surface(frame, s_breaks, t_breaks, angle_deg, periodic):
    """Steps 1 and 3 on a grid: edges, inner points, Becker's C1 adjustments."""
    ms, mt = len(s_breaks) - 1, len(t_breaks) - 1
    ds, dt = np.diff(s_breaks), np.diff(t_breaks)
    net = np.zeros((3 * ms + 1, 3 * mt + 1, 3))
    # t-edges: rows i = 0..ms, intervals j; s-edges: columns j = 0..mt, intervals i
    ii, jj = np.meshgrid(np.arange(ms + 1), np.arange(mt), indexing="ij")
    t_starts = np.stack([s_breaks[ii.ravel()], t_breaks[jj.ravel()]], axis=1)
    t_steps = np.stack([np.zeros(ii.size), dt[jj.ravel()]], axis=1)
    ii2, jj2 = np.meshgrid(np.arange(ms), np.arange(mt + 1), indexing="ij")
    s_starts = np.stack([s_breaks[ii2.ravel()], t_breaks[jj2.ravel()]], axis=1)
    s_steps = np.stack([ds[ii2.ravel()], np.zeros(ii2.size)], axis=1)
    edges = fit_edges(frame, np.concatenate([t_starts, s_starts]),
                      np.concatenate([t_steps, s_steps]), angle_deg)
    n_t = ii.size
    t_ctrl = edges.points[:n_t].reshape(ms + 1, mt, 4, 3)
    s_ctrl = edges.points[n_t:].reshape(ms, mt + 1, 4, 3)
    for k in range(4):  # loops over the degree: place the edge control points
        net[0::3, k::3][:, :mt] = t_ctrl[:, :, k]
        net[k::3, 0::3][:ms] = s_ctrl[:, :, k]
    # sample bookkeeping of the edges: canonical parameters
    e_all = edges.sample_edge
    starts = np.concatenate([t_starts, s_starts])[e_all]
    steps = np.concatenate([t_steps, s_steps])[e_all]
    edge_st = starts + edges.sample_tau[:, None] * steps
    edge_kind = np.where(e_all < n_t, 0, 1)
    grids = _fit_inner(frame, net, s_breaks, t_breaks, edges, n_t)
    becker_c1(net, ds, dt, periodic)
    return SurfaceFit(frame, np.asarray(s_breaks, float), np.asarray(t_breaks, float), net,
                      edge_st, edges.sample_xyz, edge_kind,
                      grids + check_grids(frame, s_breaks, t_breaks), periodic)


def _fit_inner(frame, net, s_breaks, t_breaks, edges, n_t):
    """Step 1, inner control points: least squares (NURBS Book 9.4) on the samples at the
    products of the parameters used on the patch's four edges, the edges held fixed."""
    ms, mt = len(s_breaks) - 1, len(t_breaks) - 1
    t_tau = [[[] for _ in range(mt)] for _ in range(ms + 1)]
    s_tau = [[[] for _ in range(mt + 1)] for _ in range(ms)]
    order = np.argsort(edges.sample_edge, kind="stable")
    ids, taus = edges.sample_edge[order], edges.sample_tau[order]
    cuts = np.searchsorted(ids, np.arange(len(edges.points) + 1))
    for e in range(len(edges.points)):  # one pass over the (few) edges
        values = taus[cuts[e]:cuts[e + 1]]
        if e < n_t:
            t_tau[e // mt][e % mt] = values
        else:
            i, j = divmod(e - n_t, mt + 1)
            s_tau[i][j] = values
    grids = []
    for i in range(ms):  # loop over the patches (a few tens)
        for j in range(mt):
            sig = np.unique(np.concatenate([s_tau[i][j], s_tau[i][j + 1]]))
            tau = np.unique(np.concatenate([t_tau[i][j], t_tau[i + 1][j]]))
            grids.append((i, j, sig[(sig > 0) & (sig < 1)], tau[(tau > 0) & (tau < 1)]))
    params = [(s_breaks[i] + sig * (s_breaks[i + 1] - s_breaks[i]),
               t_breaks[j] + tau * (t_breaks[j + 1] - t_breaks[j])) for i, j, sig, tau in grids]
    # the exact offset once on the union grid of all patches' values (matrix products)
    all_s = np.unique(np.concatenate([p[0] for p in params] + [[0.0]]))
    all_t = np.unique(np.concatenate([p[1] for p in params] + [[0.0]]))
    union = frame.points_grid(all_s, all_t)
    samples = []
    for (i, j, sig, tau), (s, t) in zip(grids, params):  # per patch: its product grid
        xyz = union[np.ix_(np.searchsorted(all_s, s), np.searchsorted(all_t, t))]
        patch = net[3 * i:3 * i + 4, 3 * j:3 * j + 4]
        patch[1:3, 1:3] = _inner_least_squares(patch, bernstein(sig)[0], bernstein(tau)[0], xyz)
        samples.append(SampleGrid(i, j, sig, tau, xyz, 2))
    return samples


def check_grids(frame, s_breaks, t_breaks):
    """CHECK_GRID^2 points inside every patch besides the fitting samples (the same local grid
    in each patch), with their exact offset points from one grid evaluation."""
    local = (np.arange(CHECK_GRID) + 0.5) / CHECK_GRID
    s = (s_breaks[:-1, None] + local * np.diff(s_breaks)[:, None]).ravel()
    t = (t_breaks[:-1, None] + local * np.diff(t_breaks)[:, None]).ravel()
    xyz = frame.points_grid(s, t)
    ms, mt, c = len(s_breaks) - 1, len(t_breaks) - 1, CHECK_GRID
    return [SampleGrid(i, j, local, local, xyz[i * c:(i + 1) * c, j * c:(j + 1) * c], 3)
            for i in range(ms) for j in range(mt)]


def _inner_least_squares(patch, bs, bt, xyz):
    """The four inner points minimising sum |X(sig_i, tau_j) - x_ij|^2 over a product grid of
    samples: the normal equations split into (Bs^T Bs) P (Bt^T Bt) = Bs^T (x - fixed) Bt (the
    Kronecker structure of tensor-product least squares, NURBS Book 9.4)."""
    fixed = np.moveaxis(patch, 2, 0).copy()  # (3, 4, 4), coordinate first
    fixed[:, 1:3, 1:3] = 0.0
    resid = np.moveaxis(xyz, 2, 0) - bs @ fixed @ bt.T  # (3, ns, nt)
    bs_in, bt_in = bs[:, 1:3], bt[:, 1:3]
    rhs = bs_in.T @ resid @ bt_in  # (3, 2, 2)
    inner = np.linalg.solve(bs_in.T @ bs_in, rhs) @ np.linalg.inv(bt_in.T @ bt_in)
    return np.moveaxis(inner, 0, 2)


# ---------------------------------------------------------------- Step 3: Becker's C1

def junctions(breaks, periodic=False):
    """(prev, node, next) net indices and ratio mu = next interval / previous interval of the
    inner joints of a row of patches (the seam too when the row is closed)."""
    m = len(breaks) - 1
    widths = np.diff(breaks)
    k = np.arange(1, m)
    prev, node, nxt, mu = 3 * k - 1, 3 * k, 3 * k + 1, widths[k] / widths[k - 1]
    if periodic:
        prev, node = np.r_[prev, 3 * m - 1], np.r_[node, 0]
        nxt, mu = np.r_[nxt, 1], np.r_[mu, widths[0] / widths[-1]]
    return prev, node, nxt, mu


def becker_edge(a, b, c, mu):
    """Eqs. 3.1-3.2: c~ - b = mu (b - a~), a~ - b = lam (a - b), lam by least squares (A.3)."""
    w = a - b
    _, (new_a, new_c) = least_move_scalar([a, c], [b, b], [w, -mu[..., None] * w])
    return new_a, new_c


def becker_corner(d, e, f, g, h, i, j, k, mu, nu):
    """Eqs. 3.3-3.4: the four inner points around a corner of four patches as linear functions of
    d~ (e~ = (1 + mu) i - mu d~, g~ = (1 + nu) h - nu d~, f~ = (1 + mu) k - mu g~), least
    squares (A.2)."""
    mu, nu = mu[..., None], nu[..., None]
    return least_move_point(
        [d, e, f, g], [np.ones(mu.shape[:-1]), -mu[..., 0], (mu * nu)[..., 0], -nu[..., 0]],
        [np.zeros_like(d), (1 + mu) * i, (1 + mu) * k - mu * (1 + nu) * h, (1 + nu) * h])


def becker_side(ell, m, n, mu):
    """Eqs. 3.5-3.6: n~ - m = mu (m - l~) with l~ by least squares (A.2)."""
    mu3 = mu[..., None]
    return least_move_point([ell, n], [np.ones(mu.shape), -mu], [np.zeros_like(ell), (1 + mu3) * m])


def becker_c1(net, ds, dt, periodic):
    """Step 3 on a whole net, in place: edge curves (3.2), corners of four patches (3.4), inner
    points beside the outer boundary (3.6). The seam column is copied when t is closed."""
    s_breaks = np.r_[0.0, np.cumsum(ds)]
    t_breaks = np.r_[0.0, np.cumsum(dt)]
    sp, sn, sx, smu = junctions(s_breaks)
    tp, tn, tx, tmu = junctions(t_breaks, periodic)
    rows, cols = np.arange(0, net.shape[0], 3), np.arange(0, net.shape[1], 3)
    # 3.2 along s at every column node, along t at every row node
    if len(sn):
        a, c = becker_edge(net[sp][:, cols], net[sn][:, cols], net[sx][:, cols], smu[:, None])
        net[sp[:, None], cols] = a
        net[sx[:, None], cols] = c
    if len(tn):
        a, c = becker_edge(net[rows][:, tp], net[rows][:, tn], net[rows][:, tx], tmu[None, :])
        net[rows[:, None], tp] = a
        net[rows[:, None], tx] = c
    _close_seam(net, periodic)
    # 3.4 at the inner corners
    if len(sn) and len(tn):
        P, N, X = sp[:, None], sn[:, None], sx[:, None]
        out = becker_corner(net[P, tp], net[X, tp], net[X, tx], net[P, tx],
                            net[P, tn], net[N, tp], net[X, tn], net[N, tx],
                            smu[:, None] * np.ones(len(tn)), np.ones(len(sn))[:, None] * tmu)
        for (r, c), value in zip(((P, tp), (X, tp), (X, tx), (P, tx)), out):
            net[r, c] = value
    # 3.6 beside the outer boundary: rows s = 0 and s = 1, columns t = 0 and t = 1 (open t)
    if len(tn):
        for row, inner in ((0, 1), (net.shape[0] - 1, net.shape[0] - 2)):
            ell, n = becker_side(net[inner, tp], net[inner, tn], net[inner, tx], tmu)
            net[inner, tp], net[inner, tx] = ell, n
    if len(sn) and not periodic:
        for inner in (1, net.shape[1] - 2):
            ell, n = becker_side(net[sp, inner], net[sn, inner], net[sx, inner], smu)
            net[sp, inner], net[sx, inner] = ell, n
    _close_seam(net, periodic)


def _close_seam(net, periodic):
    if periodic:
        net[:, -1] = net[:, 0]


# ---------------------------------------------------------------- Section 3.3: the pair

def end_alpha(frames, fits, periodic):
    """Eqs. 3.13-3.14: alpha from the exact offsets' partial derivatives at both ends of the
    common boundary (alpha_0 a_0 + b_0 + gamma_0 c_0 = 0), alpha = (alpha_0 + alpha_1) / 2. The
    derivatives are scaled to control-vector size (width of the first patch row / 3), so that
    alpha also holds for the control vectors a_j = R_j - P_j, b_j = Q_j - R_j when the two rows
    differ in width. A closed boundary has no ends: the mean over its joints is used."""
    t = np.array([0.0, 1.0]) if not periodic else fits[0].t_breaks[:-1]
    zeros = np.zeros_like(t)
    _, s_a, t_a = frames[0].offset(zeros, t)
    _, s_b, _ = frames[1].offset(zeros, t)
    a = -s_a * (fits[0].s_breaks[1] / 3.0)
    b = s_b * (fits[1].s_breaks[1] / 3.0)
    alpha, _ = balance(a, b, t_a)
    return float(np.mean(alpha))


def _coplanar(a, b, c):
    """a and b projected onto the plane through c and their mean direction (the tangent plane
    the G1 equation of a corner needs them in, Eq. 3.13)."""
    mean = a / np.maximum(norm(a), 1e-300)[..., None] + b / np.maximum(norm(b), 1e-300)[..., None]
    n = cross(c, mean)
    n = n / np.maximum(norm(n), 1e-300)[..., None]
    return a - dot(a, n)[..., None] * n, b - dot(b, n)[..., None] * n


def _end_cross_vectors(R, P, Q, col, c, alpha):
    """Eqs. 3.20-3.22 at an end of the boundary: a~ = lam_a a, b~ = lam_b b, lam_b = (alpha /
    alpha^) lam_a with alpha^ of the fitted a, b and the adjusted c (3.11); lam_a by least
    squares (A.3). Returns the moved P, Q."""
    a, b = _coplanar(R[col] - P[col], Q[col] - R[col], c)
    alpha_hat, _ = balance(a, b, c)
    ratio = alpha / alpha_hat if abs(alpha_hat) > 1e-12 else 1.0
    _, (p, q) = least_move_scalar([P[col], Q[col]], [R[col], R[col]], [-a, ratio * b])
    return p, q


def pair_constraints(net_a, net_b, t_breaks, alpha, periodic):
    """Section 3.3.2 in place on rows 0 (R, shared) and 1 (P on a, Q on b) of the two nets:
    G1 between the couples of patches and C1 along the boundary (Eqs. 3.7, 3.10, 3.12)."""
    R, P, Q = net_a[0].copy(), net_a[1].copy(), net_b[1].copy()
    n = len(t_breaks) - 1
    prev, node, nxt, nu = junctions(t_breaks, periodic)
    # (a) control points on the common boundary, R_1^k, R_2^k
    if not periodic:
        # Eqs. 3.16-3.19: R~_1 = R_0 + lam_v (R_1 - R_0), R~_2 = R~_1 + (R_3 - R_0) / 3 (3.18)
        w = R[1] - R[0]
        _, (R[1], R[2]) = least_move_scalar(
            [R[1], R[2]], [R[0], R[0] + (R[3] - R[0]) / 3.0], [w, w])
        R[4] = R[3] + nu[0] * (R[3] - R[2])  # Eq. 3.7
        last = 3 * n
        w = R[last - 1] - R[last]
        _, (R[last - 1], R[last - 2]) = least_move_scalar(
            [R[last - 1], R[last - 2]], [R[last], R[last] - (R[last] - R[last - 3]) / 3.0], [w, w])
        R[last - 4] = R[last - 3] - (R[last - 2] - R[last - 3]) / nu[-1]  # Eq. 3.7
    # the other joints: Becker's C1 adjustment (Sec. 3.2, Eq. 3.2)
    mid = slice(None) if periodic else slice(1, -1)
    R[prev[mid]], R[nxt[mid]] = becker_edge(R[prev[mid]], R[node[mid]], R[nxt[mid]], nu[mid])
    if periodic:
        R[-1] = R[0]
    # (b) control points beside the boundary on the patches' u-direction edges
    if not periodic:
        P[0], Q[0] = _end_cross_vectors(R, P, Q, 0, R[1] - R[0], alpha)  # Eqs. 3.20-3.22
        last = 3 * n
        P[last], Q[last] = _end_cross_vectors(R, P, Q, last, R[last] - R[last - 1], alpha)
    # Eqs. 3.23-3.25 at the joints: a~_3 = lam_u V_k (3.15), b~_3 = -alpha a~_3 (gamma = 0)
    a3, b3 = R[node] - P[node], Q[node] - R[node]
    V = a3 / np.maximum(norm(a3), 1e-300)[:, None] + b3 / np.maximum(norm(b3), 1e-300)[:, None]
    _, (P[node], Q[node]) = least_move_scalar([P[node], Q[node]], [R[node], R[node]],
                                              [-V, -alpha * V])
    # (c) the inner points P_1, P_2, Q_1, Q_2
    if not periodic:
        # Eqs. 3.26-3.28: Q~_1^1 = alpha P~_1^1 + (1 - alpha) R~_1^1 - gamma_1(0) c~_2^1 / 3
        _, gamma0 = balance(R[0] - P[0], Q[0] - R[0], R[1] - R[0])
        P[1], Q[1] = least_move_point(
            [P[1], Q[1]], [1.0, alpha],
            [np.zeros(3), (1 - alpha) * R[1] - gamma0 * (R[3] - R[2]) / 3])
        # mirrored at the far end:
        # Q~_2^n = alpha P~_2^n + (1 - alpha) R~_2^n - gamma_n(1) c~_0^n / 3
        last = 3 * n
        _, gamma1 = balance(R[last] - P[last], Q[last] - R[last], R[last] - R[last - 1])
        P[last - 1], Q[last - 1] = least_move_point(
            [P[last - 1], Q[last - 1]], [1.0, alpha],
            [np.zeros(3), (1 - alpha) * R[last - 1] - gamma1 * (R[last - 2] - R[last - 3]) / 3])
    # Eqs. 3.29-3.30 around each joint: P~_1^{k+1} = (1 + nu) P~_3 - nu P~_2^k,
    # Q~_2^k = alpha P~_2^k + (1 - alpha) R~_2^k,
    # Q~_1^{k+1} = alpha P~_1^{k+1} + (1 - alpha) R~_1^{k+1}
    nu3 = nu[:, None]
    P[prev], P[nxt], Q[prev], Q[nxt] = least_move_point(
        [P[prev], P[nxt], Q[prev], Q[nxt]],
        [np.ones_like(nu), -nu, alpha * np.ones_like(nu), -alpha * nu],
        [np.zeros_like(P[prev]), (1 + nu3) * P[node], (1 - alpha) * R[prev],
         alpha * (1 + nu3) * P[node] + (1 - alpha) * R[nxt]])
    if periodic:
        P[-1], Q[-1] = P[0], Q[0]
    net_a[0], net_b[0], net_a[1], net_b[1] = R, R, P, Q


# ---------------------------------------------------------------- Step 2: errors, subdivision

def patch_derivatives(nets, sig, tau, order=1):
    """Points and derivatives of bicubic Bezier patches (one (4, 4, 3) net per point) at local
    (sig, tau): (order + 1, order + 1, N, 3), [k, l] = d^(k+l) / dsig^k dtau^l for k + l <=
    order (zero beyond), by Bernstein contraction."""
    bs, bt = bernstein(sig, order), bernstein(tau, order)
    out = np.zeros((order + 1, order + 1, len(nets), 3))
    for k in range(order + 1):
        half = np.einsum("ni,nilx->nlx", bs[k], nets)
        for ell in range(order + 1 - k):
            out[k, ell] = np.einsum("nl,nlx->nx", bt[ell], half)
    return out


def patch_nearest(nets, patch, sig, tau, points, tolerance=None, start=None):
    """Distance from each point to its patch nets[patch] (the paper's profile tolerance, Step
    2): nearest.distances on the patches as a PerPoint family (each point its own patch, on
    [0, 1]^2), at most NEWTON_STEPS iterations from (sig, tau); never above the start distance
    (an upper bound of the nearest distance; `start`: the distances at the start values when
    known). With a tolerance, only the points farther than it from their start are iterated
    (the others are within it already), and those more than FAR_FACTOR times it away keep the
    start distance."""
    if start is None:
        start = norm(patch_derivatives(nets[patch], sig, tau, 0)[0, 0] - points)
    best = start.copy()
    if tolerance is None:
        todo = np.arange(len(best))
    else:  # far beyond the tolerance: failing anyway (an upper bound only over-refines)
        todo = np.nonzero((best > tolerance) & (best <= FAR_FACTOR * tolerance))[0]
    if len(todo):
        own = nets[patch[todo]]
        patches = nearest.PerPoint(lambda i, s, t, order: patch_derivatives(own[i], s, t, order))
        dist, _ = nearest.distances(patches, points[todo], np.column_stack([sig[todo], tau[todo]]),
                                    steps=NEWTON_STEPS)
        best[todo] = np.minimum(best[todo], dist)
    return best


def local_parameters(fit, st):
    """Patch index (row-major) and local (sig, tau) of canonical parameters."""
    ms, mt = fit.shape
    pi, pj = _patch_of(fit.s_breaks, st[:, 0]), _patch_of(fit.t_breaks, st[:, 1])
    sig = (st[:, 0] - fit.s_breaks[pi]) / np.diff(fit.s_breaks)[pi]
    tau = (st[:, 1] - fit.t_breaks[pj]) / np.diff(fit.t_breaks)[pj]
    return pi * mt + pj, sig, tau


def profile_errors(fit, net, tolerance):
    """Step 2: the distance from each exact sample point (fitting samples and check grid) to its
    patch (Newton nearest points, the paper's profile tolerance). Returns canonical (s, t),
    kind and distance of every sample (fit.samples order). The product grids start from one
    matrix product per patch (Bs P Bt^T)."""
    ms, mt = fit.shape
    nets = patch_nets(net, ms, mt)
    coords = np.ascontiguousarray(np.moveaxis(nets, 3, 1))  # (P, 3, 4, 4)
    st, kind, patch, sig, tau, xyz = fit.samples
    edges = len(fit.edge_st)
    start = [norm(patch_derivatives(nets[patch[:edges]], sig[:edges], tau[:edges], 0)[0, 0]
                  - xyz[:edges])]
    for g in fit.grids:  # loop over the patches: small matrix products
        x = g.bs @ coords[g.i * mt + g.j] @ g.bt_t  # (3, ns, nt)
        start.append(norm(np.moveaxis(x, 0, 2) - g.xyz).ravel())
    return st, kind, patch_nearest(nets, patch, sig, tau, xyz, tolerance, np.concatenate(start))


def subdivision(fit, net, st, kind, dist, tolerance):
    """Step 2's bisection requests (s intervals, t intervals) for the failing patches: a failing
    point on a patch edge along t (s) bisects the t (s) interval; inside a patch, the direction
    in which the failing points' excess errors differ more between the two halves."""
    ms, mt = fit.shape
    split_s, split_t = np.zeros(ms, bool), np.zeros(mt, bool)
    fail = dist > tolerance
    if not np.any(fail):
        return split_s, split_t
    patch, sig, tau = local_parameters(fit, st)
    pi, pj = np.divmod(patch, mt)
    split_t[pj[fail & (kind == 0)]] = True
    split_s[pi[fail & (kind == 1)]] = True
    edge_fail = np.zeros(ms * mt, bool)
    edge_fail[patch[fail & (kind < 2)]] = True
    body = fail & (kind >= 2) & ~edge_fail[patch]
    if np.any(body):
        excess = np.where(body, dist - tolerance, 0.0)

        def half_difference(low):
            lo = np.bincount(patch, weights=excess * low, minlength=ms * mt)
            hi = np.bincount(patch, weights=excess * ~low, minlength=ms * mt)
            return np.abs(lo - hi), lo + hi
        diff_s, total = half_difference(sig < 0.5)
        diff_t, _ = half_difference(tau < 0.5)
        nets = patch_nets(net, ms, mt)
        long_s = norm(nets[:, 3, :] - nets[:, 0, :]).sum(axis=1) >= \
            norm(nets[:, :, 3] - nets[:, :, 0]).sum(axis=1)
        tie = np.abs(diff_s - diff_t) <= 0.05 * total
        choose_s = np.where(tie, long_s, diff_s > diff_t)
        bad = total > 0
        split_s[np.unique(np.nonzero(bad & choose_s)[0] // mt)] = True
        split_t[np.unique(np.nonzero(bad & ~choose_s)[0] % mt)] = True
    return split_s, split_t


# ---------------------------------------------------------------- the refinement loop

@dataclass
class PairFit:
    """The refinement's outcome: per surface its fit, final net and dense measure
    (fitting.OffsetDistance), and flags per surface."""
    fits: list
    nets: list
    alpha: float
    rounds: int
    max_sample_error: float
    converged: bool
    measured: list
    dense_refinements: int = 0
    flags: list = field(default_factory=lambda: [[], []])


def dense_check(fit, net, tolerance):
    """The error of one surface's result as docs/DESIGN.md defines it: fitting.offset_distances of
    the C1 B-spline (native parameters) from the exact offset, both ways, on a REPORT_GRID^2
    grid plus every knot (independent of the fitting samples and the check grid)."""
    frame = fit.frame
    result = native_surface(frame, net, fit.s_breaks, fit.t_breaks, "check", {})
    return offset_distances(result, frame.surface, frame.distance, REPORT_GRID, tolerance)


def dense_subdivision(fit, net, measured, tolerance):
    """Step 2's bisection requests (s intervals, t intervals) from the dense samples that miss
    the tolerance (either direction), by subdivision's rule: a missing sample on a patch edge
    along t (s) bisects the t (s) interval, one inside the patch the direction whose halves'
    excess errors differ more."""
    uv, dist = measured.missed(tolerance)
    s, t = fit.frame.canonical(uv[:, 0], uv[:, 1])
    st = np.column_stack([np.clip(s, 0.0, 1.0), np.clip(t, 0.0, 1.0)])

    def on_break(values, breaks):
        nearest = np.abs(values[:, None] - breaks[None, :]).min(axis=1)
        return nearest <= 1e-9
    kind = np.where(on_break(st[:, 0], fit.s_breaks), 0,
                    np.where(on_break(st[:, 1], fit.t_breaks), 1, 2))
    return subdivision(fit, net, st, kind, dist, tolerance)


def knot_breaks(knots, value_range):
    """The distinct knots inside a parameter range, as canonical values in [0, 1]: the first
    grid (the exact offset is least smooth across the source's knot lines)."""
    lo, hi = value_range
    canonical = (np.unique(knots) - lo) / (hi - lo)
    inner = canonical[(canonical > 1e-9) & (canonical < 1 - 1e-9)]
    return np.unique(np.r_[0.0, np.round(inner, 12), 1.0])


def fit_pair(frames, tolerance, angle_deg, periodic, progress=None):
    """Sections 3.2-3.3 repeated until every patch of both surfaces is within the tolerance:
    fit (Steps 1, 3), pair constraints (3.3), measure (Step 2), bisect. The first grid is the
    sources' knot lines (one patch per knot span; the paper starts from one patch). A patch that
    passes before the pair constraints but not after them lies in the boundary row: its
    cross-boundary interval is bisected (the moves of 3.3 shrink with that width). Once every
    sample passes, the dense check (dense_check, both ways) decides: where it misses, the
    patches holding the missing samples are bisected (dense_subdivision) and the rounds go on,
    at most MAX_DENSE_REFINEMENTS times."""
    s_breaks = [knot_breaks(f.surface.knots[f.cross_axis], f.s_range) for f in frames]
    t_breaks = np.union1d(*[knot_breaks(f.surface.knots[1 - f.cross_axis], f.t_range)
                            for f in frames])
    while len(t_breaks) - 1 < MIN_COUPLES:  # Step 4: four or more couples (bisections)
        t_breaks = bisect(t_breaks, np.ones(len(t_breaks) - 1, bool))
    dense_rounds = 0
    for rounds in range(1, MAX_ROUNDS + 1):
        fits = [fit_surface(frame, breaks, t_breaks, angle_deg, periodic)
                for frame, breaks in zip(frames, s_breaks)]
        # Step 4: the couples' boundary curves are the same curves (the mean of both fits:
        # identical for exactly G1 sources, halfway when their normals differ a little)
        common_row = 0.5 * (fits[0].net[0] + fits[1].net[0])
        fits[0].net[0], fits[1].net[0] = common_row, common_row
        nets = [fit.net.copy() for fit in fits]
        alpha = end_alpha(frames, fits, periodic)
        pair_constraints(nets[0], nets[1], t_breaks, alpha, periodic)
        worst, split_t = 0.0, np.zeros(len(t_breaks) - 1, bool)
        split_s = []
        for fit, net in zip(fits, nets):
            st, kind, after = profile_errors(fit, net, tolerance)
            worst = max(worst, float(after.max()))
            if worst > tolerance:  # the Step-3 patches (before 3.3) decide where to bisect
                before = profile_errors(fit, fit.net, tolerance)[2]
            else:
                before = after
            s_req, t_req = subdivision(fit, fit.net, st, kind, before, tolerance)
            new = (after > tolerance) & (before <= tolerance)
            if np.any(new):
                on_row = st[:, 0] <= 0.0
                t_req[_patch_of(fit.t_breaks, st[new & on_row & (kind == 0), 1])] = True
                s_req[0] |= bool(np.any(new & ~(on_row & (kind == 0))))
            split_s.append(s_req)
            split_t |= t_req
        if progress is not None:
            progress(min(rounds / MAX_ROUNDS, 0.95),
                     f"pair offset: round {rounds}, {sum(f.shape[0] * f.shape[1] for f in fits)}"
                     f" patches, max error {worst:.3g}")
        if worst <= tolerance:
            measured = [dense_check(fit, net, tolerance) for fit, net in zip(fits, nets)]
            missed = [m.max_error > tolerance for m in measured]
            if not any(missed) or dense_rounds == MAX_DENSE_REFINEMENTS or rounds == MAX_ROUNDS:
                flags = [[f"tolerance not reached on the dense check grid (both ways): "
                          f"max_error {m.max_error:.3g} > {tolerance:.3g} after {dense_rounds} "
                          f"dense refinements"] if miss else []
                         for m, miss in zip(measured, missed)]
                return PairFit(fits, nets, alpha, rounds, worst, not any(missed), measured,
                               dense_rounds, flags)
            dense_rounds += 1
            split_t = np.zeros(len(t_breaks) - 1, bool)
            split_s = []
            for fit, net, m in zip(fits, nets, measured):
                s_req, t_req = dense_subdivision(fit, net, m, tolerance)
                split_s.append(s_req)
                split_t |= t_req
        s_breaks = [bisect(b, s) for b, s in zip(s_breaks, split_s)]
        t_breaks = bisect(t_breaks, split_t)
    measured = [dense_check(fit, net, tolerance) for fit, net in zip(fits, nets)]
    flag = (f"tolerance not reached: max error {worst:.3g} > {tolerance:.3g} at the fitting "
            f"samples after {MAX_ROUNDS} refinement rounds")
    return PairFit(fits, nets, alpha, MAX_ROUNDS, worst, False, measured, dense_rounds,
                   [[flag, f"max_error {m.max_error:.3g} on the dense check grid (both ways)"]
                    for m in measured])


# ---------------------------------------------------------------- input checks

def _check_entities(entities, options):
    if options:
        raise InputError(f"offset method 'pair' does not take the option(s) "
                         f"{', '.join(sorted(options))}")
    if len(entities) != 2 or not all(isinstance(e, BSplineSurface) for e in entities):
        kinds = ", ".join(f"{getattr(e, 'name', '?')} ({type(e).__name__})" for e in entities)
        raise InputError(f"offset method 'pair' needs exactly two B-spline surfaces joined along "
                         f"a common boundary; got {len(entities)} entities: {kinds}")


def check_parameterisation(a, b, boundary):
    """The two edges must be parameterised alike (up to an affine map), so that the couples of
    patches (Step 4) and the shared boundary curves meet one-on-one."""
    (a0, a1), (b0, b1) = boundary.domain_a, boundary.domain_b
    ta = (boundary.samples_a - a0) / (a1 - a0)
    tb = (boundary.samples_b - b0) / (b1 - b0)
    if boundary.reversed:
        tb = 1.0 - tb
    worst = float(np.max(np.abs(ta - tb)))
    if worst > PARAMETER_MATCH:
        raise InputError(
            f"{a.name} {common.edge_label(boundary.edge_a)} and {b.name} "
            f"{common.edge_label(boundary.edge_b)} coincide but are parameterised differently "
            f"(relative parameter mismatch {worst:.3g}); the pair method needs edges whose "
            f"parameters match up to an affine map")


def is_closed(a, boundary, angle_deg):
    """A closed common boundary (its ends meet, smoothly): the t direction is periodic."""
    lo, hi = boundary.domain_a
    ends = common.edge_derivatives(a, boundary.edge_a, np.array([lo, hi]), 1)
    gap = norm(ends[0, 0] - ends[0, 1])
    t0, t1 = ends[1, 0], ends[1, 1]
    cos = dot(t0, t1) / max(norm(t0) * norm(t1), 1e-300)
    return bool(gap <= boundary.tolerance and cos >= np.cos(np.radians(angle_deg)))


def cusp_check(surface, distance):
    """A region where the offset cusps: d kappa >= 1 for a principal curvature kappa (signed
    along S_u x S_v, so positive d moves along the normal: O_u = (I - d W) S_u is singular at
    d kappa = 1). InputError naming the surface and the parameter box of the region."""
    folds = fold_region(surface, distance)  # an adaptive search (fitting.folded_spans)
    if folds is not None:
        worst, (ua, ub), (va, vb) = folds
        raise InputError(
            f"offset distance {distance:g} cusps on {surface.name}: d * kappa reaches "
            f"{worst:.3g} >= 1 in the parameter box u in [{ua:.4g}, {ub:.4g}], v in "
            f"[{va:.4g}, {vb:.4g}] (radius of curvature {abs(distance) / worst:.4g} < |d| on "
            f"the offset side)")


# ---------------------------------------------------------------- results

def native_surface(frame, net, s_breaks, t_breaks, name, meta):
    """The C1 bicubic B-spline (interior knots of multiplicity 2) in the source's own parameters:
    canonical (s, t) mapped back onto (u, v), flipped where s or t runs against them."""
    canonical = net_surface(net, s_breaks, t_breaks, multiplicity=2)
    points = canonical.points
    ks, kt = canonical.knots
    (s0, s1), (t0, t1) = frame.s_range, frame.t_range
    ks, kt = s0 + ks * (s1 - s0), t0 + kt * (t1 - t0)
    if s1 < s0:
        points, ks = points[::-1], ks[::-1]
    if t1 < t0:
        points, kt = points[:, ::-1], kt[::-1]
    knots = (ks, kt)
    if frame.cross_axis == 1:
        points, knots = points.transpose(1, 0, 2), (kt, ks)
    return BSplineSurface((3, 3), knots, np.ascontiguousarray(points), name=name, meta=meta)


def offset_entities(entities, distance, tolerance, angle_tolerance=None, progress=None,
                    **options):
    """Satoh et al.'s pair method on exactly two G1-joined B-spline surfaces: two C1 bicubic
    B-spline offsets with no gap and no crease along their common boundary."""
    started = time.perf_counter()
    _check_entities(entities, options)
    a, b = entities
    size = common.model_size(a, b)
    tolerance = default_tolerance(a, b) if tolerance is None else float(tolerance)
    angle = DEFAULT_ANGLE_DEG if angle_tolerance is None else float(angle_tolerance)
    if not (np.isfinite(angle) and 0 < angle < 90):
        raise InputError(
            f"angle tolerance must be between 0 and 90 degrees, got {angle_tolerance!r}")
    found = common.find_common_boundary(a, b, min(1e-6 * size, 0.5 * tolerance))
    common.check_g1(a, b, found, angle)
    check_parameterisation(a, b, found)
    for surface in (a, b):
        cusp_check(surface, distance)
    periodic = is_closed(a, found, angle)
    frames = [frame_of(a, distance, found.edge_a, False),
              frame_of(b, distance, found.edge_b, found.reversed)]
    result = fit_pair(frames, tolerance, angle, periodic, progress)
    outputs = []
    for source, frame, fit, net in zip((a, b), frames, result.fits, result.nets):
        meta = {"method": "pair", "distance": distance, "tolerance": tolerance,
                "angle_tolerance": angle, "source": [source.name], "degree": [3, 3],
                "patches": fit.shape[0] * fit.shape[1], "grid": list(fit.shape),
                "couples": fit.shape[1], "alpha": result.alpha, "rounds": result.rounds,
                "dense_refinements": result.dense_refinements, "closed_boundary": periodic}
        outputs.append(native_surface(frame, net, fit.s_breaks, fit.t_breaks,
                                      f"{source.name}.offset", meta))
    join = common.measure_join(outputs[0], outputs[1], found, JOIN_SAMPLES)
    for measured, flags, out in zip(result.measured, result.flags, outputs):
        out.meta.update(measured.meta())
        out.meta["max_gap"] = join.max_gap
        out.meta["max_crease_deg"] = join.max_crease_deg
        out.meta["flags"] = list(flags)
    seconds = time.perf_counter() - started
    for out in outputs:
        out.meta["seconds"] = seconds
    if progress is not None:
        progress(1.0, "pair offset: done")
    return outputs
