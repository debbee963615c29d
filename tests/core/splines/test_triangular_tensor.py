"""TriangularBezier.tensor_patch, the exact tensor form the CAD writers use: for random
rational and polynomial triangles of degree 1 to 5 the degenerate (n, n) patch evaluates as
a(s, (1 - s) t), its normal S_s x S_t is (1 - s) a_u x a_v, its edge s = 1 is the vertex
p_n00, and a trimmed patch is refused."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.splines.triangular import (TriangularBezier, TrimPolynomial,
                                                     elevation_matrix, point_count)


def random_triangle(seed, degree, rational):
    rng = np.random.default_rng(seed)
    count = point_count(degree)
    weights = rng.uniform(0.3, 3.0, count) if rational else None
    return TriangularBezier.canonical(degree, rng.normal(size=(count, 3)), weights), rng


@given(st.integers(0, 2**32 - 1), st.integers(1, 5), st.booleans())
def test_the_tensor_patch_is_the_triangle(seed, degree, rational):
    triangle, rng = random_triangle(seed, degree, rational)
    patch = triangle.tensor_patch()
    assert patch.degree == (degree, degree) and patch.shape == (degree + 1, degree + 1)
    assert (patch.weights is None) == (triangle.weights is None)
    s, t = rng.uniform(0, 1, (2, 60))
    scale = np.abs(triangle.points).max()
    expected = triangle.derivatives(s, (1 - s) * t, 1)
    got = patch.derivatives(s, t, 1)
    assert np.abs(got[0, 0] - expected[0, 0]).max() <= 1e-12 * scale
    # chain rule: S_s = a_u - t a_v, S_t = (1 - s) a_v, so S_s x S_t = (1 - s) a_u x a_v
    normal = np.cross(got[1, 0], got[0, 1])
    assert np.abs(normal - (1 - s)[:, None] * np.cross(expected[1, 0], expected[0, 1])).max() \
        <= 1e-9 * max(np.abs(normal).max(), 1.0)
    edge = patch.evaluate(np.ones(7), np.linspace(0, 1, 7))
    assert np.abs(edge - triangle.control_point(degree, 0, 0)).max() <= 1e-12 * scale


@given(st.integers(1, 8), st.integers(0, 4), st.integers(0, 2**32 - 1))
def test_elevation_keeps_the_bezier_row(degree, extra, seed):
    """NURBS Book Eq. 5.36: the elevated row is the same polynomial (Bernstein sums at t)."""
    from math import comb
    rng = np.random.default_rng(seed)
    row, target = rng.normal(size=degree + 1), degree + extra
    t = rng.uniform(0, 1, 20)

    def bezier(coeffs, n):
        return sum(c * comb(n, i) * t ** i * (1 - t) ** (n - i) for i, c in enumerate(coeffs))
    elevated = elevation_matrix(degree, target) @ row
    assert np.allclose(bezier(elevated, target), bezier(row, degree), rtol=0, atol=1e-12)


def test_a_trimmed_triangle_is_refused():
    triangle, _ = random_triangle(1, 2, True)
    trimmed = TriangularBezier.canonical(2, triangle.points, triangle.weights,
                                         trim=[TrimPolynomial.canonical(1, [1.0, -0.5, 1.0])])
    with pytest.raises(InputError, match="trimmed triangular patch"):
        trimmed.tensor_patch()
