"""Section 3.3 of Satoh et al. (core/methods/satoh/constraints.py, the least moves of
core/methods/satoh/least_moves.py): the closed forms of the pair equations (3.19, 3.25, 3.28,
3.30), and the two nets G1 along their common boundary afterwards."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.methods import fitting
from offset_inspector.core.methods.satoh import becker, constraints, least_moves

vectors = st.lists(st.floats(-10, 10), min_size=3, max_size=3).map(np.array)
ratios = st.floats(0.2, 5.0)


@settings(max_examples=40)
@given(st.lists(vectors, min_size=8, max_size=8), st.floats(-4.0, -0.25), ratios, st.floats(-1, 1))
def test_appendix_least_squares_reproduces_pair_eqs(points, alpha, nu, gamma):
    p1, q1, r1, r2, r3, p2, q2, p3 = points
    # Eq. 3.28 from the linear relation 3.27
    p_tilde = (p1 + alpha * q1 + alpha * (alpha - 1) * r1 + alpha * gamma * (r3 - r2) / 3) / (
        1 + alpha ** 2)
    moved_p, moved_q = least_moves.least_move_point(
        [p1, q1], [1.0, alpha], [np.zeros(3), (1 - alpha) * r1 - gamma * (r3 - r2) / 3])
    np.testing.assert_allclose(moved_p, p_tilde, rtol=0, atol=1e-9)
    np.testing.assert_allclose(moved_q, r1 - alpha * (r1 - p_tilde) - gamma * (r3 - r2) / 3,
                               rtol=0, atol=1e-9)
    # Eq. 3.30 from the system 3.29 (rows 1-3; unknowns P_1^2, Q_1^2, P_2^1, Q_2^1)
    q1_next, p1_next = q1, p1
    x = (p2 + alpha * q2 - nu * p1_next - alpha * nu * q1_next
         + alpha * (alpha - 1) * (r2 - nu * r1) + nu * (nu + 1) * (1 + alpha ** 2) * p3) / (
        1 + alpha ** 2 + nu ** 2 + alpha ** 2 * nu ** 2)
    out = least_moves.least_move_point(
        [p2, p1_next, q2, q1_next], [1.0, -nu, alpha, -alpha * nu],
        [np.zeros(3), (1 + nu) * p3, (1 - alpha) * r2, alpha * (1 + nu) * p3 + (1 - alpha) * r1])
    np.testing.assert_allclose(out[0], x, rtol=0, atol=1e-8)
    # Eq. 3.19 and 3.25
    w = r1 - p1
    if np.dot(w, w) > 1e-6:
        lam_v = 0.5 - np.dot(w, r3 + 2 * p1 - 3 * r2) / (6 * np.dot(w, w))
        lam, _ = least_moves.least_move_scalar([r1, r2], [p1, p1 + (r3 - p1) / 3], [w, w])
        assert lam == pytest.approx(lam_v, abs=1e-9)
    v = p2 - q2
    if np.dot(v, v) > 1e-6:
        a3, b3 = r3 - p3, q1 - r3
        lam_u = (np.dot(v, a3) - alpha * np.dot(v, b3)) / ((1 + alpha ** 2) * np.dot(v, v))
        lam, _ = least_moves.least_move_scalar([p3, q1], [r3, r3], [-v, -alpha * v])
        assert lam == pytest.approx(lam_u, abs=1e-9)


def test_pair_constraints_make_couples_g1():
    """Section 3.3 on random nets (open boundary): the two nets share the boundary row and their
    cross-boundary derivatives satisfy alpha D_a + D_b + gamma(t) D_t = 0, i.e. the normals
    agree along the whole boundary, while both stay C1 along it."""
    rng = np.random.default_rng(7)
    t_breaks = np.array([0, 0.2, 0.45, 0.7, 0.85, 1.0])
    base = np.stack(np.meshgrid(np.arange(4.0), np.arange(16.0), indexing="ij"), axis=2)
    row = np.concatenate([base, np.zeros((4, 16, 1))], axis=2)
    net_a = row * [-1, 1, 1] + rng.normal(scale=0.1, size=row.shape)
    net_b = row * [1.5, 1, 1] + rng.normal(scale=0.1, size=row.shape)
    net_b[0] = net_a[0]
    s = np.array([0.0, 1.0])
    for net in (net_a, net_b):
        becker.becker_c1(net, np.diff(s), np.diff(t_breaks), False)
    constraints.pair_constraints(net_a, net_b, t_breaks, -1.4, False)
    a = fitting.net_surface(net_a, s, t_breaks, multiplicity=2)
    b = fitting.net_surface(net_b, s, t_breaks, multiplicity=2)
    np.testing.assert_array_equal(net_a[0], net_b[0])
    t = np.linspace(0, 1, 301)
    na, _, _ = a.normals(np.zeros_like(t), t)
    nb, _, _ = b.normals(np.zeros_like(t), t)
    # a runs away from the boundary as s grows, like b: its normal is flipped
    angle = np.degrees(np.arctan2(np.linalg.norm(np.cross(-na, nb), axis=1),
                                  np.sum(-na * nb, axis=1)))
    assert angle.max() <= 1e-9
