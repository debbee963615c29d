"""The profile error, the distance from each exact sample point to its patch (Newton nearest
points), and the bisection of the failing patches' grid rows / columns it asks for.
Paper: Satoh et al., Sec. 3.2 Step 2. Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

import numpy as np

from ...geometry import nearest
from ...splines.differential import norm
from ..fitting import bernstein, patch_nets
from .surface import SurfaceFit, local_parameters
from ...splines.types import ControlPoints, Derivatives, Indices, Mask, Parameters, Points, Values

NEWTON_STEPS = 3
FAR_FACTOR = 3.0                 # Step 2: points this many tolerances off skip Newton


def patch_derivatives(nets: ControlPoints, sig: Parameters, tau: Parameters,
                      order: int = 1) -> Derivatives:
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


def patch_nearest(nets: ControlPoints, patch: Indices, sig: Parameters, tau: Parameters,
                  points: Points, tolerance: float | None = None,
                  start: Values | None = None) -> Values:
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


def profile_errors(fit: SurfaceFit, net: ControlPoints,
                   tolerance: float) -> tuple[Parameters, Indices, Values]:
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


def subdivision(fit: SurfaceFit, net: ControlPoints, st: Parameters, kind: Indices, dist: Values,
                tolerance: float) -> tuple[Mask, Mask]:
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
