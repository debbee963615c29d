"""Basis functions against an independent recursive Cox-de Boor, and their exact identities."""
import numpy as np
from hypothesis import given, strategies as st

from offset_inspector.core.splines import basis


def cox_de_boor(knots, i, p, t):
    """The textbook recursion N_{i,p}(t), scalar, with the right end of the domain closed."""
    if p == 0:
        n = len(knots) - 1
        last = max(j for j in range(n) if knots[j] < knots[j + 1])
        if knots[i] <= t < knots[i + 1] or (i == last and t == knots[i + 1]):
            return 1.0
        return 0.0
    out = 0.0
    if knots[i + p] > knots[i]:
        out += (t - knots[i]) / (knots[i + p] - knots[i]) * cox_de_boor(knots, i, p - 1, t)
    if knots[i + p + 1] > knots[i + 1]:
        out += ((knots[i + p + 1] - t) / (knots[i + p + 1] - knots[i + 1])
                * cox_de_boor(knots, i + 1, p - 1, t))
    return out


@st.composite
def knot_vectors(draw, clamped=None):
    p = draw(st.integers(1, 5))
    n = draw(st.integers(p + 1, p + 6))
    inner = sorted(draw(st.lists(st.sampled_from([0.1, 0.25, 0.4, 0.5, 0.7, 0.9]),
                                 min_size=n - p - 1, max_size=n - p - 1)))
    # a knot may repeat up to p times inside; clamp the ends (p + 1 repeats)
    counts = {k: inner.count(k) for k in inner}
    if any(c > p for c in counts.values()):
        inner = list(np.linspace(0, 1, n - p + 1)[1:-1])
    knots = [0.0] * (p + 1) + inner + [1.0] * (p + 1)
    return p, np.array(knots, dtype=float)


@given(knot_vectors(), st.lists(st.floats(0, 1), min_size=1, max_size=8))
def test_basis_matches_recursive_definition(kp, ts):
    p, knots = kp
    n = len(knots) - p - 1
    mat = basis.basis_matrix(knots, p, np.array(ts))[0]
    ref = np.array([[cox_de_boor(knots, i, p, t) for i in range(n)] for t in ts])
    assert np.allclose(mat, ref, atol=1e-12)


@given(knot_vectors(), st.integers(0, 3))
def test_partition_of_unity_and_derivatives_sum_to_zero(kp, k):
    p, knots = kp
    t = np.linspace(0, 1, 101)
    mats = basis.basis_matrix(knots, p, t, k)
    assert np.allclose(mats[0].sum(axis=1), 1.0, atol=1e-12)
    assert np.all(mats[0] >= -1e-15)
    for d in range(1, k + 1):
        assert np.allclose(mats[d].sum(axis=1), 0.0, atol=1e-8 * (1 + np.abs(mats[d]).max()))


@given(knot_vectors())
def test_derivatives_match_finite_differences(kp):
    p, knots = kp
    inner = np.unique(knots)
    t = np.linspace(0.013, 0.987, 40)
    t = t[np.min(np.abs(t[:, None] - inner[None, :]), axis=1) > 1e-3]  # stay off the knots
    h = 1e-6
    m0 = basis.basis_matrix(knots, p, t, 2)
    plus, minus = basis.basis_matrix(knots, p, t + h, 1), basis.basis_matrix(knots, p, t - h, 1)
    scale = 1 + np.abs(m0[1]).max()
    assert np.allclose((plus[0] - minus[0]) / (2 * h), m0[1], atol=1e-5 * scale)
    assert np.allclose((plus[1] - minus[1]) / (2 * h), m0[2], atol=1e-4 * (1 + np.abs(m0[2]).max()))


def test_derivatives_above_degree_vanish():
    mats = basis.basis_matrix([0, 0, 0.5, 1, 1], 1, np.linspace(0, 1, 7), 3)
    assert np.all(mats[2:] == 0)


def test_right_end_and_interior_spans():
    knots = [0, 0, 0, 0.5, 0.5, 1, 1, 1]
    spans = basis.find_spans(knots, 2, [0, 0.25, 0.5, 0.75, 1.0, 1.5, -1])
    assert spans.tolist() == [2, 2, 4, 4, 4, 4, 2]


def test_greville_of_a_bezier_knot_vector_is_uniform():
    assert np.allclose(basis.greville([0] * 4 + [1] * 4, 3), [0, 1 / 3, 2 / 3, 1])
