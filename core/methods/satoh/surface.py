"""Steps 1 and 3 on one surface's patch grid (s breaks x t breaks): the edges, the inner
control points by least squares on product samples, Becker's C1 adjustments; the samples its
error is measured at. Patch (i, j) of the grid is net[3i:3i+4, 3j:3j+4] of one C0 net.
Paper: Satoh et al., Sec. 3.2 Steps 1 and 3. Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..fitting import bernstein
from .becker import becker_c1
from .edges import fit_edges
from .frame import Frame
from ...splines.types import Array, ArrayLike, Indices, Parameters

CHECK_GRID = 8                   # per patch and direction: extra points the error is measured at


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
    def shape(self) -> tuple[int, int]:
        return len(self.s_breaks) - 1, len(self.t_breaks) - 1

    @functools.cached_property
    def samples(self) -> tuple[Array, ...]:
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


def patch_of(breaks: Parameters, values: ArrayLike) -> Indices:
    return np.clip(np.searchsorted(breaks, values, side="right") - 1, 0, len(breaks) - 2)


def patch_edges(s_breaks: ArrayLike, t_breaks: ArrayLike) -> tuple[Parameters, Parameters]:
    """The edges of the grid's patches as lines start + tau step (tau in [0, 1]) in (s, t):
    first the t-edges (rows i = 0..ms, intervals j: edge i * mt + j), then the s-edges
    (columns j = 0..mt, intervals i: edge (ms + 1) * mt + i * (mt + 1) + j)."""
    s_breaks, t_breaks = np.asarray(s_breaks, float), np.asarray(t_breaks, float)
    ms, mt = len(s_breaks) - 1, len(t_breaks) - 1
    ii, jj = (x.ravel() for x in np.meshgrid(np.arange(ms + 1), np.arange(mt), indexing="ij"))
    kk, ll = (x.ravel() for x in np.meshgrid(np.arange(ms), np.arange(mt + 1), indexing="ij"))
    starts = np.concatenate([np.stack([s_breaks[ii], t_breaks[jj]], axis=1),
                             np.stack([s_breaks[kk], t_breaks[ll]], axis=1)])
    steps = np.concatenate([np.stack([np.zeros(ii.size), np.diff(t_breaks)[jj]], axis=1),
                            np.stack([np.diff(s_breaks)[kk], np.zeros(kk.size)], axis=1)])
    return starts, steps


def fit_surface(frame: Frame, s_breaks: ArrayLike, t_breaks: ArrayLike, angle_deg: float,
                periodic: bool) -> SurfaceFit:
    """Steps 1 and 3 on a grid: edges, inner points, Becker's C1 adjustments."""
    ms, mt = len(s_breaks) - 1, len(t_breaks) - 1
    ds, dt = np.diff(s_breaks), np.diff(t_breaks)
    net = np.zeros((3 * ms + 1, 3 * mt + 1, 3))
    starts, steps = patch_edges(s_breaks, t_breaks)
    edges = fit_edges(frame, starts, steps, angle_deg)
    n_t = (ms + 1) * mt
    t_ctrl = edges.points[:n_t].reshape(ms + 1, mt, 4, 3)
    s_ctrl = edges.points[n_t:].reshape(ms, mt + 1, 4, 3)
    for k in range(4):  # loops over the degree: place the edge control points
        net[0::3, k::3][:, :mt] = t_ctrl[:, :, k]
        net[k::3, 0::3][:ms] = s_ctrl[:, :, k]
    # sample bookkeeping of the edges: canonical parameters
    e_all = edges.sample_edge
    edge_st = starts[e_all] + edges.sample_tau[:, None] * steps[e_all]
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


def check_grids(frame: Frame, s_breaks: Parameters, t_breaks: Parameters) -> list[SampleGrid]:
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


def local_parameters(fit: SurfaceFit, st: Parameters) -> tuple[Indices, Parameters, Parameters]:
    """Patch index (row-major) and local (sig, tau) of canonical parameters."""
    ms, mt = fit.shape
    pi, pj = patch_of(fit.s_breaks, st[:, 0]), patch_of(fit.t_breaks, st[:, 1])
    sig = (st[:, 0] - fit.s_breaks[pi]) / np.diff(fit.s_breaks)[pi]
    tau = (st[:, 1] - fit.t_breaks[pj]) / np.diff(fit.t_breaks)[pj]
    return pi * mt + pj, sig, tau
