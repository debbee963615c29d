"""Spline algebra: sums, products, dot products and derivatives are exact B-splines, checked
at random parameters on random splines with different knot vectors and degrees, and on
exact geometric truths (the rational circle and sphere: ||C||^2 - r^2 is the zero spline)."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.models import primitives
from offset_inspector.core.splines import algebra
from offset_inspector.core.splines.algebra import TensorSpline
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
from offset_inspector.core.errors import InputError

seeds = st.integers(0, 2**32 - 1)
degrees = st.integers(1, 5)


def function_knots(rng, p, n):
    """A knot vector on the domain [0, 1] with interior knots repeated up to p + 1 times
    (p + 1: a discontinuity), clamped or with outer knots outside the domain."""
    inner, left = [], n - p - 1
    while left > 0:
        mult = min(int(rng.integers(1, p + 2)), left)
        inner += [float(rng.choice([0.25, 0.5, 0.75, rng.uniform(0.01, 0.99)]))] * mult
        left -= mult
    inner = np.sort(inner)
    values, counts = np.unique(inner, return_counts=True)
    inner = np.repeat(values, np.minimum(counts, p + 1))  # equal draws merged: cap again
    n = len(inner) + p + 1
    outer = rng.random() < 0.5
    lo = np.sort(rng.uniform(-1, 0, p)) if outer else np.zeros(p)
    hi = np.sort(rng.uniform(1, 2, p)) if outer else np.ones(p)
    return np.r_[lo, 0.0, inner, 1.0, hi], n


def random_function(rng, p, dim):
    knots, n = function_knots(rng, p, p + 1 + int(rng.integers(0, 6)))
    return BSplineCurve(p, knots, rng.normal(size=(n, dim)) * 10 ** rng.uniform(-1, 1))


def random_tensor(rng, degree, dim):
    (ku, nu), (kv, nv) = [function_knots(rng, p, p + 1 + int(rng.integers(0, 4))) for p in degree]
    return TensorSpline(degree, (ku, kv), rng.normal(size=(nu, nv, dim)))


def ts(rng, count=40):
    return np.r_[0.0, 1.0, rng.uniform(0, 1, count)]


def coefficient_scale(*functions):
    sizes = [np.abs(f.points if isinstance(f, BSplineCurve) else f.coeffs).max() for f in functions]
    return max(1.0, float(np.prod(sizes)))


def assert_close(a, b, scale):
    assert np.allclose(a, b, rtol=0, atol=1e-12 * scale)


@given(degrees, degrees, st.integers(1, 3), seeds)
def test_product_of_splines_with_different_knots_and_degrees(p, q, dim, seed):
    """(f * g)(t) = f(t) g(t) to 1e-12 at random t, f and g with different knots and degrees."""
    rng = np.random.default_rng(seed)
    f, g = random_function(rng, p, dim), random_function(rng, q, dim)
    h = algebra.multiply(f, g)
    assert h.degree == p + q
    t = ts(rng)
    assert_close(h.evaluate(t), f.evaluate(t) * g.evaluate(t), coefficient_scale(f, g))


@given(degrees, degrees, seeds)
def test_scalar_times_vector_and_dot(p, q, seed):
    rng = np.random.default_rng(seed)
    s, f, g = random_function(rng, p, 1), random_function(rng, q, 3), random_function(rng, p, 3)
    t = ts(rng)
    assert_close(algebra.multiply(s, f).evaluate(t), s.evaluate(t) * f.evaluate(t),
                 coefficient_scale(s, f))
    d = algebra.dot(f, g)
    assert d.points.shape[1] == 1
    assert_close(d.evaluate(t)[:, 0], np.sum(f.evaluate(t) * g.evaluate(t), axis=1),
                 3 * coefficient_scale(f, g))


@given(degrees, degrees, st.integers(1, 3), seeds)
def test_sum_difference_and_scale(p, q, dim, seed):
    rng = np.random.default_rng(seed)
    f, g = random_function(rng, p, dim), random_function(rng, q, dim)
    t = ts(rng)
    scale = coefficient_scale(f) + coefficient_scale(g)
    assert_close(algebra.add(f, g).evaluate(t), f.evaluate(t) + g.evaluate(t), scale)
    assert_close(algebra.subtract(f, g).evaluate(t), f.evaluate(t) - g.evaluate(t), scale)
    assert_close(algebra.scale(f, -2.5).evaluate(t), -2.5 * f.evaluate(t), scale)
    assert algebra.add(f, g).degree == max(p, q)


@given(degrees, st.integers(1, 3), seeds)
def test_derivative_matches_the_evaluator(p, dim, seed):
    rng = np.random.default_rng(seed)
    f = random_function(rng, p, dim)
    df = algebra.derivative(f)
    assert df.degree == max(1, p - 1)
    t = rng.uniform(0, 1, 40)
    expected = f.derivatives(t, 1)[1]
    assert_close(df.evaluate(t), expected, max(1.0, np.abs(expected).max()))


@given(degrees, degrees, st.integers(1, 3), seeds)
def test_tensor_products_and_sums(p, q, dim, seed):
    rng = np.random.default_rng(seed)
    f, g = random_tensor(rng, (p, q), dim), random_tensor(rng, (q, p), dim)
    u, v = ts(rng, 20), ts(rng, 20)
    fu, gu = f.evaluate(u, v), g.evaluate(u, v)
    scale = coefficient_scale(f, g)
    h = algebra.multiply(f, g)
    assert h.degree == (p + q, p + q)
    assert_close(h.evaluate(u, v), fu * gu, scale)
    assert_close(algebra.add(f, g).evaluate(u, v), fu + gu, scale)
    assert_close(algebra.dot(f, g).evaluate(u, v)[:, 0], np.sum(fu * gu, axis=1), dim * scale)


@given(degrees, degrees, seeds)
def test_surface_derivatives_in_u_and_v_match_the_evaluator(p, q, seed):
    rng = np.random.default_rng(seed)
    f = random_tensor(rng, (p, q), 3)
    surface = BSplineSurface(f.degree, f.knots, f.coeffs)
    u, v = rng.uniform(0, 1, 30), rng.uniform(0, 1, 30)
    ders = surface.derivatives(u, v, 1)
    for direction, expected in ((0, ders[1, 0]), (1, ders[0, 1])):
        d = algebra.derivative(f, direction)
        assert_close(d.evaluate(u, v), expected, max(1.0, np.abs(expected).max()))
    assert_close(algebra.as_function(surface).evaluate(u, v, grid=True),
                 surface.evaluate(u, v, grid=True), 1.0)


def test_product_knots_are_minimal():
    """Two C^2 cubics with a simple knot at 0.5: the sextic product is C^2, multiplicity 4."""
    f = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], np.arange(5.0)[:, None])
    h = algebra.multiply(f, f)
    assert np.array_equal(h.knots, np.r_[[0] * 7, [0.5] * 4, [1] * 7])
    g = BSplineCurve(2, [0, 0, 0, 0.25, 1, 1, 1], np.ones((4, 1)))  # knot where f has none
    assert np.array_equal(algebra.multiply(f, g).knots,
                          np.r_[[0] * 6, [0.25] * 4, [0.5] * 3, [1] * 6])


def test_unit_circle_norm_minus_one_is_the_zero_spline():
    """||C||^2 - 1 = (N . N - w^2) / w^2 for the rational quadratic unit circle: every
    coefficient of N . N - w^2 vanishes."""
    numerator, weight = algebra.rational_parts(primitives.circle(1.0))
    eps = algebra.subtract(algebra.dot(numerator, numerator), algebra.multiply(weight, weight))
    assert eps.degree == 4
    assert np.abs(eps.points).max() < 1e-14
    # and the same algebra sees a wrong radius: ||C||^2 - 1.1^2 is -0.21 w^2, never zero
    wrong = algebra.subtract(algebra.dot(numerator, numerator),
                             algebra.scale(algebra.multiply(weight, weight), 1.21))
    assert np.all(wrong.points < -0.1)


def test_sphere_norm_minus_radius_squared_is_the_zero_spline():
    numerator, weight = algebra.rational_parts(primitives.sphere(2.0))
    eps = algebra.subtract(algebra.dot(numerator, numerator),
                           algebra.scale(algebra.multiply(weight, weight), 4.0))
    assert eps.degree == (4, 4)
    assert np.abs(eps.coeffs).max() < 1e-13


@given(degrees, seeds)
def test_rational_curve_derivative_as_a_quotient(p, seed):
    rng = np.random.default_rng(seed)
    knots, n = function_knots(rng, p, p + 1 + int(rng.integers(0, 6)))
    curve = BSplineCurve(p, knots, rng.normal(size=(n, 3)), rng.uniform(0.3, 3.0, n))
    top, bottom = algebra.rational_derivative(curve)
    assert bottom.points.shape[1] == 1 and np.all(bottom.points > 0)
    t = rng.uniform(0, 1, 40)
    expected = curve.derivatives(t, 1)[1]
    assert_close(top.evaluate(t) / bottom.evaluate(t), expected, max(1.0, np.abs(expected).max()))


def test_rational_surface_derivatives_as_quotients():
    torus = primitives.torus(2.0, 0.5)
    rng = np.random.default_rng(5)
    u, v = rng.uniform(0, 1, 50), rng.uniform(0, 1, 50)
    ders = torus.derivatives(u, v, 1)
    for direction, expected in ((0, ders[1, 0]), (1, ders[0, 1])):
        top, bottom = algebra.rational_derivative(torus, direction)
        assert_close(top.evaluate(u, v) / bottom.evaluate(u, v), expected,
                     np.abs(expected).max())


def test_bad_combinations_are_refused():
    f = BSplineCurve(2, [0, 0, 0, 1, 1, 1], np.ones((3, 2)))
    with pytest.raises(InputError, match="rational_parts"):
        algebra.multiply(primitives.circle(), f)
    with pytest.raises(InputError, match="components"):
        algebra.add(f, BSplineCurve(2, [0, 0, 0, 1, 1, 1], np.ones((3, 3))))
    with pytest.raises(InputError, match="domains differ"):
        algebra.multiply(f, BSplineCurve(1, [0, 0, 2, 2], np.ones((2, 2))))
    with pytest.raises(InputError, match="curve with a surface"):
        algebra.add(f, TensorSpline((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), np.ones((2, 2, 2))))
    with pytest.raises(InputError, match="coeffs"):
        TensorSpline((2, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), np.ones((2, 2, 1)))


def test_elber_cohen_error_of_an_approximate_circle_offset():
    """eps = ||A - C||^2 - d^2 for the rational unit circle C = N / w and a polynomial A near
    its offset: eps w^2 = ||A w - N||^2 - d^2 w^2 is a B-spline; it matches sampled values and
    its coefficients bound |eps| (convex hull property), as Elber and Cohen use it."""
    from offset_inspector.core.splines import basis

    d = 0.1
    knots = np.r_[[0] * 4, np.linspace(0, 1, 9)[1:-1], [1] * 4]
    g = 2 * np.pi * basis.greville(knots, 3)
    points = (1 + d) * np.stack([np.cos(g), np.sin(g), 0 * g], axis=1)
    approx = BSplineCurve(3, knots, points)
    circle = primitives.circle(1.0)
    numerator, weight = algebra.rational_parts(circle)
    gap = algebra.subtract(algebra.multiply(approx, weight), numerator)
    eps_w2 = algebra.subtract(algebra.dot(gap, gap),
                              algebra.scale(algebra.multiply(weight, weight), d * d))
    t = np.linspace(0, 1, 2001)
    sampled = np.sum((approx.evaluate(t) - circle.evaluate(t)) ** 2, axis=1) - d * d
    w2 = weight.evaluate(t)[:, 0] ** 2
    assert np.allclose(eps_w2.evaluate(t)[:, 0] / w2, sampled, atol=1e-14)
    bound = np.abs(eps_w2.points).max() / np.min(weight.points) ** 2
    assert np.abs(sampled).max() <= bound
    assert 0 < np.abs(sampled).max() < 0.05  # a real, small error


def test_knot_operations_work_on_tensor_splines():
    from offset_inspector.core.splines import knot_ops

    rng = np.random.default_rng(11)
    f = random_tensor(rng, (2, 3), 2)
    u, v = ts(rng, 20), ts(rng, 20)
    for g in (knot_ops.refine_knots(f, [0.3, 0.3, 0.6], 1), knot_ops.elevate_degree(f, 2, 0),
              knot_ops.clamp(f)):
        assert isinstance(g, TensorSpline)
        assert_close(g.evaluate(u, v), f.evaluate(u, v), coefficient_scale(f))
