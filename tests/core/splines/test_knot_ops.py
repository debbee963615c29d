"""Knot insertion, refinement, clamping, Bezier extraction and degree elevation leave random
(rational) curves and surfaces unchanged, with the knot vectors the NURBS Book prescribes."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.splines import bezier, knot_ops
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
from offset_inspector.core.errors import InputError

from ...support import random_curve, random_surface

seeds = st.integers(0, 2**32 - 1)


@st.composite
def curves(draw):
    rng = np.random.default_rng(draw(seeds))
    return random_curve(rng, draw(st.integers(1, 5)), draw(st.booleans()), draw(st.booleans()))


@st.composite
def surfaces(draw):
    rng = np.random.default_rng(draw(seeds))
    degrees = (draw(st.integers(1, 5)), draw(st.integers(1, 5)))
    return random_surface(rng, degrees, draw(st.booleans()), draw(st.booleans()))


def params(rng, count=40):
    return np.r_[0.0, 1.0, rng.uniform(0, 1, count)]


def assert_same_curve(a, b, rng):
    t = params(rng)
    scale = max(1.0, np.abs(a.points).max())
    assert np.allclose(a.evaluate(t), b.evaluate(t), rtol=0, atol=1e-12 * scale)


def assert_same_surface(a, b, rng):
    u, v = params(rng), params(rng)
    scale = max(1.0, np.abs(a.points).max())
    assert np.allclose(a.evaluate(u, v), b.evaluate(u, v), rtol=0, atol=1e-12 * scale)


def insertable(rng, spline_knots, p, limit):
    """A value to insert: an existing knot, a domain end or a random one, below `limit` mult."""
    choices = [rng.uniform(0, 1), 0.0, 1.0] + list(spline_knots[(spline_knots >= 0)
                                                               & (spline_knots <= 1)])
    value = choices[int(rng.integers(len(choices)))]
    room = limit - knot_ops.multiplicity(spline_knots, value)
    return (value, room) if room > 0 else (rng.uniform(0.01, 0.99), None)


@given(curves(), seeds)
def test_insert_knot_keeps_the_curve(curve, seed):
    rng = np.random.default_rng(seed)
    p = curve.degree
    value, room = insertable(rng, curve.knots, p, p)
    room = room or p - knot_ops.multiplicity(curve.knots, value)
    times = int(rng.integers(1, room + 1))
    new = knot_ops.insert_knot(curve, value, times)
    assert new.count == curve.count + times
    before = knot_ops.multiplicity(curve.knots, value)
    assert knot_ops.multiplicity(new.knots, value) == before + times
    assert (new.weights is None) == (curve.weights is None)
    assert_same_curve(curve, new, rng)


@given(curves(), seeds)
def test_refinement_keeps_the_curve_and_equals_repeated_insertion(curve, seed):
    rng = np.random.default_rng(seed)
    p, knots, new = curve.degree, curve.knots, []
    for _ in range(int(rng.integers(1, 9))):
        value, room = insertable(rng, np.sort(np.r_[knots, new]), p, p + 1)
        if room:
            new.append(value)
    refined = knot_ops.refine_knots(curve, new)
    assert np.array_equal(refined.knots, np.sort(np.r_[knots, new]))
    assert_same_curve(curve, refined, rng)
    one_by_one = curve
    for value in sorted(new):
        one_by_one = knot_ops.refine_knots(one_by_one, [value])
    assert np.allclose(one_by_one.homogeneous(), refined.homogeneous(), atol=1e-12 * max(
        1.0, np.abs(curve.homogeneous()).max()))


@given(curves(), seeds)
def test_single_insertion_algorithms_agree(curve, seed):
    """Boehm's A5.1 and the refinement A5.4 give the same control points."""
    rng = np.random.default_rng(seed)
    value = rng.uniform(0.01, 0.99)
    times = curve.degree - knot_ops.multiplicity(curve.knots, value)
    a = knot_ops.insert_knot(curve, value, times)
    b = knot_ops.refine_knots(curve, [value] * times)
    assert np.array_equal(a.knots, b.knots)
    assert np.allclose(a.homogeneous(), b.homogeneous(), atol=1e-12 * np.abs(a.homogeneous()).max())


def test_insertion_into_a_bezier_curve_is_de_casteljau():
    rng = np.random.default_rng(7)
    for p in range(1, 6):
        points = rng.normal(size=(p + 1, 3))
        curve = BSplineCurve(p, np.r_[np.zeros(p + 1), np.ones(p + 1)], points)
        left, right = bezier.split(points, 0.3)
        split = knot_ops.insert_knot(curve, 0.3, p)
        assert np.allclose(split.points, np.r_[left, right[1:]], atol=1e-14)


@given(curves(), seeds)
def test_clamp_keeps_the_curve(curve, seed):
    clamped = knot_ops.clamp(curve)
    p = curve.degree
    assert np.all(clamped.knots[:p + 1] == 0) and np.all(clamped.knots[-p - 1:] == 1)
    assert_same_curve(curve, clamped, np.random.default_rng(seed))


def homogeneous_pieces(pieces):
    if pieces.weights is None:
        return pieces.points
    weights = pieces.weights[..., None]
    return np.concatenate([pieces.points * weights, weights], axis=-1)


@given(curves(), seeds)
def test_bezier_pieces_reproduce_the_curve(curve, seed):
    rng = np.random.default_rng(seed)
    pieces = knot_ops.bezier_pieces(curve)
    (intervals,) = pieces.intervals
    inside = np.unique(curve.knots[(curve.knots >= 0) & (curve.knots <= 1)])
    assert np.array_equal(np.r_[intervals[:, 0], intervals[-1, 1]], inside)
    assert pieces.points.shape == (len(intervals), curve.degree + 1, curve.points.shape[1])
    hom = homogeneous_pieces(pieces)
    s = rng.uniform(0, 1, 20)
    scale = max(1.0, np.abs(curve.points).max())
    for (lo, hi), piece in zip(intervals, hom):
        values = bezier.evaluate(piece, s)
        if pieces.weights is not None:
            values = values[:, :-1] / values[:, -1:]
        assert np.allclose(values, curve.evaluate(lo + s * (hi - lo)), atol=1e-12 * scale)


@given(curves(), st.integers(1, 3), seeds)
def test_degree_elevation_keeps_the_curve_with_minimal_knots(curve, times, seed):
    up = knot_ops.elevate_degree(curve, times)
    p = curve.degree
    assert up.degree == p + times
    values, counts = np.unique(knot_ops.clamp(curve).knots, return_counts=True)
    counts[[0, -1]] = p + 1  # ends of the clamped curve
    assert np.array_equal(up.knots, np.repeat(values, counts + times))
    assert_same_curve(curve, up, np.random.default_rng(seed))
    if up.weights is not None:
        assert np.all(up.weights > 0)


@given(surfaces(), st.sampled_from([0, 1]), seeds)
def test_surface_operations_keep_the_surface(surface, direction, seed):
    rng = np.random.default_rng(seed)
    p, knots = surface.degree[direction], surface.knots[direction]
    value = rng.uniform(0.01, 0.99)
    times = p - knot_ops.multiplicity(knots, value)
    inserted = knot_ops.insert_knot(surface, value, times, direction)
    assert inserted.shape[direction] == surface.shape[direction] + times
    assert inserted.shape[1 - direction] == surface.shape[1 - direction]
    assert_same_surface(surface, inserted, rng)
    refined = knot_ops.refine_knots(surface, rng.uniform(0, 1, 5), direction)
    assert_same_surface(surface, refined, rng)
    elevated = knot_ops.elevate_degree(surface, 2, direction)
    assert elevated.degree[direction] == p + 2
    assert elevated.degree[1 - direction] == surface.degree[1 - direction]
    assert_same_surface(surface, elevated, rng)
    assert_same_surface(surface, knot_ops.clamp(surface), rng)


@given(surfaces(), seeds)
def test_surface_bezier_patches_reproduce_the_surface(surface, seed):
    rng = np.random.default_rng(seed)
    pieces = knot_ops.bezier_pieces(surface)
    iu, iv = pieces.intervals
    (p, q) = surface.degree
    assert pieces.points.shape == (len(iu), len(iv), p + 1, q + 1, 3)
    hom = homogeneous_pieces(pieces)
    s, r = rng.uniform(0, 1, 10), rng.uniform(0, 1, 10)
    scale = max(1.0, np.abs(surface.points).max())
    for a, (u0, u1) in enumerate(iu):
        for b, (v0, v1) in enumerate(iv):
            values = bezier.evaluate_patch(hom[a, b], s, r)
            if pieces.weights is not None:
                values = values[:, :-1] / values[:, -1:]
            expected = surface.evaluate(u0 + s * (u1 - u0), v0 + r * (v1 - v0))
            assert np.allclose(values, expected, atol=1e-12 * scale)


@given(seeds, st.integers(1, 5), st.integers(1, 5))
def test_merge_knots_gives_common_knot_vectors(seed, p, q):
    rng = np.random.default_rng(seed)
    a = random_curve(rng, p, rng.random() < 0.5, rng.random() < 0.5, dim=3)
    b = random_curve(rng, q, rng.random() < 0.5, rng.random() < 0.5, dim=2)
    a2, b2 = knot_ops.merge_knots(a, b)
    assert a2.degree == b2.degree == max(p, q)
    assert np.array_equal(a2.knots, b2.knots)
    assert_same_curve(a, a2, rng)
    assert_same_curve(b, b2, rng)
    s = random_surface(rng, (p, q), True, False)
    t = random_surface(rng, (q, p), False, True)
    s2, t2 = knot_ops.merge_knots(s, t)
    assert s2.degree == t2.degree == (max(p, q), max(p, q))
    assert all(np.array_equal(x, y) for x, y in zip(s2.knots, t2.knots))
    assert_same_surface(s, s2, rng)
    assert_same_surface(t, t2, rng)


def test_merge_knot_vectors_takes_the_largest_multiplicity():
    merged = knot_ops.merge_knot_vectors([0, 0, 0.5, 1, 1], [0, 0.25, 0.5, 0.5, 1])
    assert np.array_equal(merged, [0, 0, 0.25, 0.5, 0.5, 1, 1])


def test_surface_refinement_works_on_whole_rows():
    """Refining a surface in u equals refining each of its v-columns as a curve."""
    rng = np.random.default_rng(3)
    s = random_surface(rng, (3, 2), True, False)
    new = [0.2, 0.2, 0.7]
    refined = knot_ops.refine_knots(s, new, 0)
    for j in range(s.shape[1]):
        column = BSplineCurve(3, s.knots[0], s.points[:, j], s.weights[:, j])
        expected = knot_ops.refine_knots(column, new)
        assert np.allclose(refined.points[:, j], expected.points, atol=1e-13)
        assert np.allclose(refined.weights[:, j], expected.weights, atol=1e-13)


def test_bad_requests_are_refused():
    curve = BSplineCurve(2, [0, 0, 0, 0.5, 1, 1, 1], np.eye(4, 3))
    surface = BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), np.zeros((2, 2, 3)))
    with pytest.raises(InputError, match="domain"):
        knot_ops.insert_knot(curve, 1.5)
    with pytest.raises(InputError, match="multiplicity"):
        knot_ops.insert_knot(curve, 0.5, 2)  # would reach 3 > degree 2
    with pytest.raises(InputError, match="multiplicity"):
        knot_ops.refine_knots(curve, [0.0])  # the clamped end already has p + 1
    with pytest.raises(InputError, match="direction"):
        knot_ops.refine_knots(surface, [0.5], direction=2)
    with pytest.raises(InputError, match="direction"):
        knot_ops.elevate_degree(curve, 1, direction=1)
    with pytest.raises(InputError, match="times"):
        knot_ops.elevate_degree(curve, -1)
    other = BSplineCurve(2, [0, 0, 0, 2, 2, 2], np.eye(3))
    with pytest.raises(InputError, match="domains differ"):
        knot_ops.merge_knots(curve, other)


@given(surfaces(), st.sampled_from([0, 1]), seeds)
def test_refine_then_remove_gives_back_the_coefficients(surface, direction, seed):
    """Exact knot removal (coarsen_net) undoes a refinement (refine_net), rows at once."""
    rng = np.random.default_rng(seed)
    net = knot_ops.as_net(surface)
    knots, new = net.knots[direction], []
    for _ in range(6):
        value, room = insertable(rng, np.sort(np.r_[knots, new]), net.degrees[direction],
                                 net.degrees[direction] + 1)
        if room:
            new.append(value)
    fine = knot_ops.refine_net(net, new, direction)
    back = knot_ops.coarsen_net(fine, net.knots)
    assert np.allclose(back.coeffs, net.coeffs, atol=1e-12 * np.abs(net.coeffs).max())


@given(surfaces(), st.sampled_from([0, 1]), seeds)
def test_surface_bezier_strips_reproduce_the_surface(surface, direction, seed):
    """Cut in one direction only, each strip is a Bezier curve of control rows (homogeneous)."""
    rng = np.random.default_rng(seed)
    strips = knot_ops.bezier_pieces(surface, direction)
    (intervals,) = strips.intervals
    other = 1 - direction
    p = surface.degree[direction]
    expected_shape = [0, 0, p + 1, 3]
    expected_shape[direction] = len(intervals)
    expected_shape[other] = surface.shape[other]
    assert strips.points.shape == tuple(expected_shape)
    hom = np.moveaxis(homogeneous_pieces(strips), direction, 0)  # (nb, n_other, p + 1, c)
    s, t = rng.uniform(0, 1, 10), rng.uniform(0, 1, 10)
    scale = max(1.0, np.abs(surface.points).max())
    for (lo, hi), strip in zip(intervals, hom):
        rows = bezier.evaluate(np.moveaxis(strip, 1, 0), s)  # (10, n_other, c)
        for i in range(len(s)):  # each row: a curve in the other direction
            row = BSplineCurve(surface.degree[other], surface.knots[other], rows[i])
            values = row.evaluate(t)
            if strips.weights is not None:
                values = values[:, :-1] / values[:, -1:]
            at = lo + s[i] * (hi - lo)
            uv = (np.full_like(t, at), t) if direction == 0 else (t, np.full_like(t, at))
            assert np.allclose(values, surface.evaluate(*uv), atol=1e-12 * scale)
