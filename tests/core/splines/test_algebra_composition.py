"""algebra.compose: the surface along a (u, v) curve as one exact B-spline curve of degree
k (p + q), for random curves (rational or not, clamped or not) on random surfaces (rational or
not, with interior knots the curve crosses many times), checked against S(c(t)) at random
parameters; a curve lying on a knot line, a rational surface whose composed weights need a
halving, and the errors."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.splines import algebra
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface

from ...support import random_knots, random_surface


def assert_composition(curve, surface, composed, rng, count=300):
    assert composed.degree == curve.degree * sum(surface.degree)
    assert composed.domain == pytest.approx(curve.domain, abs=0)
    t = np.r_[curve.domain, rng.uniform(*curve.domain, count)]
    uv = curve.evaluate(t)
    error = np.abs(composed.evaluate(t) - surface.evaluate(uv[:, 0], uv[:, 1])).max()
    assert error <= 1e-12 * np.abs(surface.points).max()
    assert composed.weights is None or composed.weights.min() > 0


@settings(max_examples=80)
@given(st.integers(0, 2**32 - 1), st.tuples(st.integers(1, 3), st.integers(1, 3)),
       st.integers(1, 3), st.booleans(), st.booleans(), st.booleans())
def test_the_composition_is_the_surface_along_the_curve(seed, degrees, k, rational_surface,
                                                        rational_curve, clamped):
    rng = np.random.default_rng(seed)
    surface = random_surface(rng, degrees, rational_surface, clamped, extra=7)
    n = k + 1 + int(rng.integers(0, 6))
    weights = rng.uniform(0.3, 3.0, n) if rational_curve else None
    # control points inside [0, 1]^2: the curve stays in the domain (convex hull)
    curve = BSplineCurve(k, random_knots(rng, k, n, clamped), rng.uniform(0, 1, (n, 2)), weights)
    composed = algebra.compose(curve, surface)
    assert_composition(curve, surface, composed, rng)
    assert (composed.weights is not None) == (rational_surface or rational_curve)


def test_a_curve_along_a_knot_line_and_a_crossing_at_a_dyadic_point():
    rng = np.random.default_rng(5)
    surface = BSplineSurface((2, 2), [np.r_[0, 0, 0, 0.25, 0.5, 0.5, 0.75, 1, 1, 1]] * 2,
                             rng.normal(size=(7, 7, 3)), rng.uniform(0.5, 2, (7, 7)))
    along = BSplineCurve(1, [0, 0, 1, 1], [(0.5, 0.1), (0.5, 0.9)])  # on the knot line u = 0.5
    across = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [(0.1, 0.2), (0.5, 0.9), (0.9, 0.3)])
    for curve in (along, across):
        assert_composition(curve, surface, algebra.compose(curve, surface), rng)


def test_weights_that_need_halving():
    """A rational surface with a tiny weight and a curve whose control polygon leaves its
    patch: the first composed Bezier coefficients of the weight are not all positive."""
    rng = np.random.default_rng(7)
    weights = np.ones((3, 3))
    weights[1] = (0.005, 0.46, 0.005)
    surface = BSplineSurface((2, 2), [np.r_[0, 0, 0, 1, 1, 1]] * 2, rng.normal(size=(3, 3, 3)),
                             weights)
    curve = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1],
                         [(0.0, 0.5), (2.72, 0.5), (-1.37, 0.5), (1.0, 0.5)])
    u = curve.evaluate(np.linspace(0, 1, 1001))[:, 0]
    assert u.min() >= 0 and u.max() <= 1  # the curve is inside the domain, its polygon is not
    composed = algebra.compose(curve, surface)
    assert len(np.unique(composed.knots)) > 2  # halved
    assert_composition(curve, surface, composed, rng)


def test_what_is_not_composed():
    surface = random_surface(np.random.default_rng(1), (2, 2), False)
    with pytest.raises(InputError, match="2-D curve"):
        algebra.compose(BSplineCurve(1, [0, 0, 1, 1], [(0, 0, 0), (1, 1, 1)]), surface)
    with pytest.raises(InputError, match="expected a surface"):
        algebra.compose(BSplineCurve(1, [0, 0, 1, 1], [(0, 0), (1, 1)]), "surface")
