"""Becker's C1 adjustments of a net of bicubic Bezier patches: edge curves, corners of four
patches, inner points beside the outer boundary, each a least move. The baselines share it.
Paper: Satoh et al., Step 3, Eqs. 3.1-3.6 (Appendix A). Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

import numpy as np

from .least_moves import least_move_point, least_move_scalar
from ...splines.types import ControlPoints, Indices, Parameters, Points, Values


def junctions(breaks: Parameters,
              periodic: bool = False) -> tuple[Indices, Indices, Indices, Values]:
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


def becker_edge(a: Points, b: Points, c: Points, mu: Values) -> tuple[Points, Points]:
    """Eqs. 3.1-3.2: c~ - b = mu (b - a~), a~ - b = lam (a - b), lam by least squares (A.3)."""
    w = a - b
    _, (new_a, new_c) = least_move_scalar([a, c], [b, b], [w, -mu[..., None] * w])
    return new_a, new_c


def becker_corner(d: Points, e: Points, f: Points, g: Points, h: Points, i: Points, j: Points,
                  k: Points, mu: Values, nu: Values) -> list[Points]:
    """Eqs. 3.3-3.4: the four inner points around a corner of four patches as linear functions of
    d~ (e~ = (1 + mu) i - mu d~, g~ = (1 + nu) h - nu d~, f~ = (1 + mu) k - mu g~), least
    squares (A.2)."""
    mu, nu = mu[..., None], nu[..., None]
    return least_move_point(
        [d, e, f, g], [np.ones(mu.shape[:-1]), -mu[..., 0], (mu * nu)[..., 0], -nu[..., 0]],
        [np.zeros_like(d), (1 + mu) * i, (1 + mu) * k - mu * (1 + nu) * h, (1 + nu) * h])


def becker_side(ell: Points, m: Points, n: Points, mu: Values) -> list[Points]:
    """Eqs. 3.5-3.6: n~ - m = mu (m - l~) with l~ by least squares (A.2)."""
    mu3 = mu[..., None]
    return least_move_point([ell, n], [np.ones(mu.shape), -mu], [np.zeros_like(ell), (1 + mu3) * m])


def becker_c1(net: ControlPoints, ds: Values, dt: Values, periodic: bool) -> None:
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
