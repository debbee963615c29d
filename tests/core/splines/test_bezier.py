"""Bezier curves and patches: de Casteljau against the Bernstein sum, subdivision, elevation,
products and the power basis, on random control points of any trailing dimension."""
from math import comb

import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.splines import bezier

degrees = st.integers(1, 6)
seeds = st.integers(0, 2**32 - 1)
trailing = st.sampled_from([(), (1,), (2,), (4,), (3, 2)])


def bernstein(p, t):
    """B_i^p(t) for all i, straight from the definition: (len(t), p + 1)."""
    t = np.asarray(t, dtype=float)[:, None]
    i = np.arange(p + 1)
    binom = np.array([comb(p, k) for k in i], dtype=float)
    return binom * t ** i * (1 - t) ** (p - i)


def close(a, b, scale=1.0):
    return np.allclose(a, b, rtol=0, atol=1e-12 * max(1.0, scale))


@given(degrees, trailing, seeds)
def test_de_casteljau_is_the_bernstein_sum(p, shape, seed):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(p + 1,) + shape)
    t = rng.uniform(0, 1, 40)
    expected = np.tensordot(bernstein(p, t), points, axes=(1, 0))
    assert bezier.evaluate(points, t).shape == (40,) + shape
    assert close(bezier.evaluate(points, t), expected)


@given(degrees, degrees, trailing, seeds)
def test_patch_is_the_tensor_bernstein_sum(p, q, shape, seed):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(p + 1, q + 1) + shape)
    u, v = rng.uniform(0, 1, 30), rng.uniform(0, 1, 30)
    expected = np.einsum("mi,mj,ij...->m...", bernstein(p, u), bernstein(q, v), points)
    assert close(bezier.evaluate_patch(points, u, v), expected)
    grid = np.einsum("ai,bj,ij...->ab...", bernstein(p, u), bernstein(q, v[:7]), points)
    assert close(bezier.evaluate_patch(points, u, v[:7], grid=True), grid)


@given(degrees, trailing, seeds, st.floats(0.01, 0.99))
def test_split_halves_reproduce_the_curve(p, shape, seed, at):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(p + 1,) + shape)
    left, right = bezier.split(points, at)
    s = rng.uniform(0, 1, 40)
    assert close(bezier.evaluate(left, s), bezier.evaluate(points, at * s))
    assert close(bezier.evaluate(right, s), bezier.evaluate(points, at + (1 - at) * s))
    assert close(left[-1], right[0])  # both halves meet at C(at)


@given(degrees, degrees, seeds, st.floats(0.01, 0.99), st.sampled_from([0, 1]))
def test_split_patch_halves_reproduce_the_patch(p, q, seed, at, direction):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(p + 1, q + 1, 4))
    left, right = bezier.split_patch(points, at, direction)
    a, b = rng.uniform(0, 1, 30), rng.uniform(0, 1, 30)
    if direction == 0:
        assert close(bezier.evaluate_patch(left, a, b), bezier.evaluate_patch(points, at * a, b))
        assert close(bezier.evaluate_patch(right, a, b),
                     bezier.evaluate_patch(points, at + (1 - at) * a, b))
    else:
        assert close(bezier.evaluate_patch(left, a, b), bezier.evaluate_patch(points, a, at * b))
        assert close(bezier.evaluate_patch(right, a, b),
                     bezier.evaluate_patch(points, a, at + (1 - at) * b))


def test_split_of_a_homogeneous_quarter_circle_stays_on_the_circle():
    # rational quadratic quarter circle in homogeneous form (w x, w y, w)
    h = np.array([[1.0, 0.0, 1.0], [np.sqrt(0.5), np.sqrt(0.5), np.sqrt(0.5)], [0.0, 1.0, 1.0]])
    left, right = bezier.split(h, 0.3)
    s = np.linspace(0, 1, 101)
    for half in (left, right):
        xyw = bezier.evaluate(half, s)
        assert np.allclose(np.hypot(xyw[:, 0], xyw[:, 1]) / xyw[:, 2], 1.0, atol=1e-14)


@given(degrees, st.integers(1, 3), trailing, seeds)
def test_elevation_keeps_the_curve(p, times, shape, seed):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(p + 1,) + shape)
    up = bezier.elevate(points, times)
    assert up.shape == (p + times + 1,) + shape
    t = rng.uniform(0, 1, 40)
    assert close(bezier.evaluate(up, t), bezier.evaluate(points, t))
    assert close(up[[0, -1]], points[[0, -1]])  # end points interpolated


@given(degrees, degrees, seeds)
def test_product_of_curves_is_the_pointwise_product(p, q, seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(p + 1, 3)), rng.normal(size=(q + 1, 1))  # vector times scalar
    c = bezier.product(a, b)
    t = rng.uniform(0, 1, 40)
    assert c.shape == (p + q + 1, 3)
    assert close(bezier.evaluate(c, t), bezier.evaluate(a, t) * bezier.evaluate(b, t))


@given(degrees, degrees, degrees, degrees, seeds)
def test_product_of_patches_is_the_pointwise_product(p1, q1, p2, q2, seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(p1 + 1, q1 + 1, 5, 2))  # a batch of 5 two-component patches
    b = rng.normal(size=(p2 + 1, q2 + 1, 5, 2))
    c = bezier.product(a, b, naxes=2)
    u, v = rng.uniform(0, 1, 20), rng.uniform(0, 1, 20)
    assert c.shape == (p1 + p2 + 1, q1 + q2 + 1, 5, 2)
    expected = bezier.evaluate_patch(a, u, v) * bezier.evaluate_patch(b, u, v)
    assert close(bezier.evaluate_patch(c, u, v), expected)


@given(degrees, seeds)
def test_power_basis_conversion(p, seed):
    rng = np.random.default_rng(seed)
    b = rng.normal(size=p + 1)
    to_power, to_bernstein = bezier.bernstein_to_power(p), bezier.power_to_bernstein(p)
    assert np.allclose(to_power @ to_bernstein, np.eye(p + 1), atol=1e-12)
    t = rng.uniform(0, 1, 40)
    power = to_power @ b
    assert close(np.polyval(power[::-1], t), bezier.evaluate(b, t), scale=np.abs(power).max())


def test_power_basis_of_a_known_polynomial():
    # t^2 on Bernstein degree 2: coefficients (0, 0, 1); 1 - 2t + t^2 = (1 - t)^2: (1, 0, 0)
    assert np.allclose(bezier.bernstein_to_power(2) @ [0, 0, 1], [0, 0, 1])
    assert np.allclose(bezier.bernstein_to_power(2) @ [1, 0, 0], [1, -2, 1])
    assert np.allclose(bezier.power_to_bernstein(3) @ [0, 1, 0, 0], [0, 1 / 3, 2 / 3, 1])


def test_patch_scattered_needs_matching_lengths():
    with pytest.raises(ValueError):
        bezier.evaluate_patch(np.zeros((2, 2, 3)), [0.1, 0.2], [0.3])
