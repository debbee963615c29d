"""Step 3 of Satoh et al. (core/methods/satoh/becker.py): the least moves of Appendix A give
Becker's closed forms (Eqs. 3.2, 3.4, 3.6), and a net after Step 3 is a C1 B-spline."""
import numpy as np
from hypothesis import given, settings, strategies as st

from offset_inspector.core.methods import fitting
from offset_inspector.core.methods.satoh import becker

vectors = st.lists(st.floats(-10, 10), min_size=3, max_size=3).map(np.array)
ratios = st.floats(0.2, 5.0)


@settings(max_examples=40)
@given(st.lists(vectors, min_size=8, max_size=8), ratios, ratios)
def test_appendix_least_squares_reproduces_becker_eqs(points, mu, nu):
    a, b, c, d, e, f, g, h = points
    # Eq. 3.2
    new_a, new_c = becker.becker_edge(a[None], b[None], c[None], np.array([mu]))
    if np.dot(a - b, a - b) > 1e-6:
        lam = (np.dot(a - b, a - b) + mu * np.dot(a - b, b - c)) / (
            (1 + mu ** 2) * np.dot(a - b, a - b))
        np.testing.assert_allclose(new_a[0], b + lam * (a - b), rtol=0, atol=1e-9)
        np.testing.assert_allclose(new_c[0] - b, mu * (b - new_a[0]), rtol=0, atol=1e-9)
    # Eq. 3.4 (corner of four patches; i, h, j, k on C1 edges through the corner x)
    x, i, hh = c, d, e
    k, j = x + nu * (x - i), x + mu * (x - hh)
    dd, ee, ff, gg = a, b, f, g
    d_tilde = (dd + mu * ((1 + mu) * i - ee) + nu * ((1 + nu) * hh - gg)
               + mu * nu * (mu * (1 + nu) * hh - (1 + mu) * k + ff)) / (
        1 + mu ** 2 + nu ** 2 + mu ** 2 * nu ** 2)
    out = becker.becker_corner(dd[None], ee[None], ff[None], gg[None], hh[None], i[None], j[None],
                               k[None], np.array([mu]), np.array([nu]))
    np.testing.assert_allclose(out[0][0], d_tilde, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out[1][0] - i, mu * (i - out[0][0]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(out[3][0] - hh, nu * (hh - out[0][0]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(out[2][0] - k, mu * (k - out[3][0]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(out[2][0] - j, nu * (j - out[1][0]), rtol=0, atol=1e-9)
    # Eq. 3.6
    l_tilde = (a + mu * ((1 + mu) * b - c)) / (1 + mu ** 2)
    new_l, new_n = becker.becker_side(a[None], b[None], c[None], np.array([mu]))
    np.testing.assert_allclose(new_l[0], l_tilde, rtol=0, atol=1e-9)
    np.testing.assert_allclose(new_n[0] - b, mu * (b - new_l[0]), rtol=0, atol=1e-9)


def test_becker_nets_are_c1_b_splines():
    """After Step 3 a random C0 net is C1: the B-spline with double knots (junction points
    implied by their neighbours) is the same surface as the net with triple knots."""
    rng = np.random.default_rng(5)
    s_breaks, t_breaks = np.array([0, 0.3, 0.45, 1.0]), np.array([0, 0.5, 0.6, 0.8, 1.0])
    net = rng.normal(size=(10, 13, 3))
    becker.becker_c1(net, np.diff(s_breaks), np.diff(t_breaks), False)
    c0 = fitting.net_surface(net, s_breaks, t_breaks, multiplicity=3)
    c1 = fitting.net_surface(net, s_breaks, t_breaks, multiplicity=2)
    u, v = rng.random(200), rng.random(200)
    np.testing.assert_allclose(c1.evaluate(u, v), c0.evaluate(u, v), rtol=0, atol=1e-12)
