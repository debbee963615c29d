"""Patch edges (after Hoschek): cubic Bezier edges through the exact end points with end
tangents along the exact ones, fitted by least squares on adaptive samples (bisected until
neighbouring tangents differ by less than the angle tolerance).
Paper: Satoh et al., Sec. 3.2 Step 1. Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...splines.differential import norm
from ..fitting import dot, end_tangent_cubics
from .frame import Frame
from ...splines.types import Indices, Parameters, Points

MAX_EDGE_DEPTH = 7               # adaptive bisections of a patch edge (4 * 2^7 segments)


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


def adaptive_samples(frame: Frame, starts: Parameters, steps: Parameters,
                     angle_deg: float) -> tuple[Indices, Parameters, Points, Points]:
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


def fit_edges(frame: Frame, starts: Parameters, steps: Parameters, angle_deg: float) -> EdgeFit:
    """Step 1, boundary curves (after Hoschek): cubic Bezier edges through the exact end points
    with end tangents along the exact ones, P1 = P0 + l0 T0, P2 = P3 - l1 T1 (T the d/dtau
    derivatives / 3), l0, l1 by least squares on the adaptive samples (fitting.end_tangent_cubics,
    all edges at once)."""
    count = len(starts)
    edge, tau, xyz, deriv = adaptive_samples(frame, starts, steps, angle_deg)
    first, last = np.nonzero(tau == 0.0)[0][:count], np.nonzero(tau == 1.0)[0][:count]
    points = end_tangent_cubics(tau, xyz, xyz[first], xyz[last], deriv[first] / 3.0,
                                deriv[last] / 3.0, edge)
    return EdgeFit(points, edge, tau, xyz)
