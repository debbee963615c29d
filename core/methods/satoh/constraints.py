"""The pair constraints on the two nets' rows along the common boundary (row 0, R, shared; row
1, P on one surface and Q on the other): G1 between the couples of patches and C1 along the
boundary, alpha, gamma = 0 at the couples' joints, V_k, the least-squares moves.
Paper: Satoh et al., Sec. 3.3, Eqs. 3.7-3.30 (Appendix A.1-A.3). Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

from collections.abc import Sequence
import numpy as np

from ...splines.differential import cross, norm
from ..fitting import dot
from .becker import becker_edge, junctions
from .frame import Frame
from ...splines.differential import balance
from .least_moves import least_move_point, least_move_scalar
from .surface import SurfaceFit
from ...splines.types import ControlPoints, Parameters


def end_alpha(frames: Sequence[Frame], fits: Sequence[SurfaceFit], periodic: bool) -> float:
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


def pair_constraints(net_a: ControlPoints, net_b: ControlPoints, t_breaks: Parameters, alpha: float,
                     periodic: bool) -> None:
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
