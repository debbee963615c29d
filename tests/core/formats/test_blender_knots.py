"""Blender's knot modes: the vectors of calcknots, the validity rules, the sample parameters.

The oracles here are independent: a line-by-line transliteration of Blender's `calcknots`
loop, the rules of `nurb_check_valid` / `check_valid_num_and_order` written as Blender states
them, Blender's own span-count formula (`calc_nonzero_knot_spans`), and geometric truths of the
engine splines built on the vectors (end interpolation, periodicity, piecewise Bezier).
Agreement with Blender itself is tests/blender/test_convert.py.
"""
import itertools

import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.formats.blender_knots import KnotMode, find_mode, fit_direction
from offset_inspector.core.splines.bspline import BSplineCurve

FLAGS = list(itertools.product([False, True], repeat=3))  # (endpoint, bezier, cyclic)


def calcknots_loop(pnts, order, endpoint, bezier, cyclic):
    """curve.cc `calcknots`, statement by statement."""
    repeat_inner = order - 1 if bezier else 1
    head = (order - (1 if cyclic else 0)) if endpoint else (min(2, repeat_inner) if bezier else 1)
    tail = 2 * order - 1 if cyclic else (order if endpoint else 0)
    knot_count = pnts + order + (order - 1 if cyclic else 0)
    knots = [0.0] * knot_count
    r, current = head, 0.0
    offset = 1 if endpoint and cyclic else 0
    if offset:
        knots[0] = current
        current += 1.0
    for i in range(offset, knot_count - tail):
        knots[i] = current
        r -= 1
        if r == 0:
            current += 1.0
            r = repeat_inner
    tail_index = knot_count - tail
    for i in range(tail):
        knots[tail_index + i] = current + (knots[i] - knots[0])
    return np.array(knots)


def blender_valid(pnts, order, endpoint, bezier, cyclic, curve_object):
    """nurb_check_valid (SURFACE) / check_valid_num_and_order (CURVE objects), as written."""
    if pnts <= 1 or pnts < order:
        return False
    if not bezier:
        return True
    if curve_object:
        if not endpoint and pnts <= order:
            return False
        return not cyclic or pnts % (order - 1) == 0
    if cyclic:
        return pnts % (order - 1) == 0
    return endpoint or pnts > order


def blender_span_count(pnts, order, endpoint, bezier, cyclic):
    """curve_nurbs.cc `calc_nonzero_knot_spans`: Blender's count of a CURVE's sampled spans."""
    repeat_inner = order - 1 if bezier else 1
    before = order + int(bezier and not endpoint and order > 2)
    after = order - 1 + (order - 2 if cyclic and endpoint and not bezier else 0)
    total = pnts + order + (order - 1 if cyclic else 0)
    return (total - before - after + repeat_inner - 1) // repeat_inner


ALL_MODES = [KnotMode(n, o, *f) for n in range(1, 16) for o in range(2, 9) for f in FLAGS]
VALID = [m for m in ALL_MODES if m.problem() is None]


def test_knots_are_calcknots():
    for m in ALL_MODES:
        expected = calcknots_loop(m.count, m.order, m.endpoint, m.bezier, m.cyclic)
        np.testing.assert_array_equal(m.knots(), expected, err_msg=str(m))


def test_known_vectors():
    assert KnotMode(6, 4, endpoint=True).knots().tolist() == [0, 0, 0, 0, 1, 2, 3, 3, 3, 3]
    assert KnotMode(4, 3).knots().tolist() == [0, 1, 2, 3, 4, 5, 6]
    assert KnotMode(7, 4, True, True).knots().tolist() == [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 2]
    assert KnotMode(5, 4, bezier=True).knots().tolist() == [0, 0, 1, 1, 1, 2, 2, 2, 3]
    assert KnotMode(3, 2, cyclic=True).knots().tolist() == [0, 1, 2, 3, 4, 5]
    assert KnotMode(4, 4, endpoint=True, cyclic=True).knots().tolist() == \
        [0, 1, 1, 1, 2, 3, 3, 3, 4, 5, 5]


def test_validity_rules_and_messages():
    for m in ALL_MODES:
        for curve_object in (False, True):
            valid = blender_valid(m.count, m.order, m.endpoint, m.bezier, m.cyclic, curve_object)
            assert (m.problem(curve_object=curve_object) is None) == valid, (m, curve_object)
    assert KnotMode(3, 4).problem() == "Must have more control points than Order"
    assert KnotMode(1, 2).problem() == "At least two points required"
    assert KnotMode(4, 4, bezier=True).problem() == "1 more point(s) needed for Bézier"
    assert KnotMode(7, 4, bezier=True, cyclic=True).problem("V") == \
        "2 more V row(s) needed for Bézier"
    # The one case where SURFACE and CURVE objects disagree: cyclic Bezier, order 2, 2 points.
    assert KnotMode(2, 2, bezier=True, cyclic=True).problem() is None
    assert KnotMode(2, 2, bezier=True, cyclic=True).problem(curve_object=True) is not None
    assert KnotMode(5, 1).problem() is not None


def test_every_valid_mode_is_a_spline_on_a_nonempty_domain():
    for m in VALID:
        knots = m.knots()
        assert len(knots) == m.unwrapped_count + m.order
        assert np.all(np.diff(knots) >= 0)
        lo, hi = m.domain()
        assert lo < hi and (lo, hi) == (knots[m.degree], knots[m.unwrapped_count])
        BSplineCurve(m.degree, knots, np.zeros((m.unwrapped_count, 3)))  # validates


def random_curve(mode, seed):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(mode.count, 3))
    weights = rng.uniform(0.5, 2.0, mode.count)
    wrap = mode.wrap_indices()
    return BSplineCurve(mode.degree, mode.knots(), points[wrap], weights[wrap]), points


def test_endpoint_modes_interpolate_the_end_points():
    for m in VALID:
        # Endpoint Bezier reaches the last point only with whole segments, count = k(p) + 1
        whole = not m.bezier or (m.count - 1) % m.degree == 0
        if m.endpoint and not m.cyclic and whole:
            curve, points = random_curve(m, m.count * 10 + m.order)
            ends = curve.evaluate(np.array(m.domain()))
            assert np.allclose(ends, points[[0, -1]], atol=1e-12), m


def test_endpoint_bezier_passes_through_every_segment_end():
    for order in range(2, 7):
        for segments in range(1, 4):
            m = KnotMode(segments * (order - 1) + 1, order, endpoint=True, bezier=True)
            curve, points = random_curve(m, order * 7 + segments)
            at = curve.evaluate(np.unique(m.knots()))
            assert np.allclose(at, points[::order - 1], atol=1e-12), m


def test_cyclic_modes_close_up():
    for m in VALID:
        if not m.cyclic:
            continue
        curve, _ = random_curve(m, m.count * 13 + m.order)
        ders = curve.derivatives(np.array(m.domain()), 1)
        assert np.allclose(ders[0, 0], ders[0, 1], atol=1e-12), m
        if not m.bezier and not m.endpoint and m.degree >= 2:
            # uniform periodic: C^(p-1) across the seam
            assert np.allclose(ders[1, 0], ders[1, 1], atol=1e-10), m


def test_wrap_repeats_the_first_points():
    m = KnotMode(5, 4, cyclic=True)
    assert m.wrap_indices().tolist() == [0, 1, 2, 3, 4, 0, 1, 2]
    assert KnotMode(5, 4).wrap_indices().tolist() == [0, 1, 2, 3, 4]


@pytest.mark.parametrize("resolution", [1, 3])
def test_surface_and_legacy_curve_parameters(resolution):
    for m in VALID:
        lo, hi = m.domain()
        for params, samples in ((m.surface_parameters(resolution), m.count * resolution),
                                (m.legacy_curve_parameters(resolution),
                                 resolution * (m.count if m.cyclic else m.count - 1))):
            assert len(params) == samples
            assert params[0] == lo
            steps = np.diff(params)
            assert np.allclose(steps, steps[0] if len(steps) else 0, rtol=0, atol=1e-12)
            if samples > 1:
                last = hi - steps[0] if m.cyclic else hi
                assert abs(params[-1] - last) < 1e-12, m


@pytest.mark.parametrize("resolution", [1, 4])
def test_curve_parameters_follow_the_spans(resolution):
    for m in VALID:
        if m.problem(curve_object=True) is not None:
            continue
        params = m.curve_parameters(resolution)
        expected = resolution * blender_span_count(m.count, m.order, m.endpoint, m.bezier,
                                                   m.cyclic) + (not m.cyclic)
        assert len(params) == expected, m
        assert np.all(np.diff(params) > 0)
        lo, hi = m.domain()
        assert params[0] == lo and params[-1] <= hi
        # every distinct knot inside the domain is a sample
        inner = np.unique(m.knots()[(m.knots() >= lo) & (m.knots() < hi)])
        assert np.all(np.isin(inner, params)), m


@given(st.sampled_from(VALID), st.floats(0.01, 100), st.floats(-50, 50))
def test_find_mode_recovers_an_affinely_mapped_mode(mode, scale, shift):
    knots = scale * mode.knots() + shift
    found = find_mode(knots, mode.degree, mode.count, mode.cyclic)
    assert found is not None
    fmode, fscale, fshift = found
    assert (fmode.count, fmode.order, fmode.cyclic) == (mode.count, mode.order, mode.cyclic)
    # possibly another mode with the same inner knots (order 2: uniform = endpoint = Bezier)
    assert np.allclose(fscale * fmode.knots()[1:-1] + fshift, knots[1:-1], rtol=0,
                       atol=1e-9 * max(1.0, abs(knots).max()))


@given(st.sampled_from([m for m in VALID if m.unwrapped_count > m.order]),
       st.integers(0, 10_000))
def test_general_knots_have_no_mode(mode, seed):
    rng = np.random.default_rng(seed)
    knots = mode.knots()
    inner = np.arange(mode.order, mode.unwrapped_count)
    bumped = knots.copy()
    k = rng.choice(inner)
    room = min(knots[k] - knots[k - 1], knots[k + 1] - knots[k])
    if room == 0:
        return  # a repeated knot cannot move without reordering
    bumped[k] += rng.choice([-1, 1]) * room * rng.uniform(0.1, 0.9)
    assert find_mode(bumped, mode.degree, mode.count, mode.cyclic) is None


def test_fit_direction_detects_the_periodic_wrap():
    rng = np.random.default_rng(3)
    m = KnotMode(6, 4, cyclic=True)
    net = rng.normal(size=(6, 5, 4))[m.wrap_indices()]
    found = fit_direction(m.knots() / 10, m.degree, net, axis=0)
    assert found is not None and found[0].cyclic and found[0].count == 6
    # the same knots without the wrapped points: uniform knots fit an open mode
    net[-1] += 1
    found = fit_direction(m.knots(), m.degree, net, axis=0)
    assert found is not None and not found[0].cyclic and found[0].count == 9
    # along axis 1
    found = fit_direction(m.knots(), m.degree, np.swapaxes(rng.normal(size=(6, 5, 4))
                                                           [m.wrap_indices()], 0, 1), axis=1)
    assert found is not None and found[0].cyclic


@pytest.mark.parametrize("resolution", [1, 2, 4])
def test_curve_objects_before_50_sample_the_legacy_way(resolution):
    """4.2 / 4.5 sample a CURVE object's NURBS spline like a one-row surface spline; at
    resolution 1 a cyclic one is drawn as its control polygon and a single sample of an open
    one is a point off the curve; 5.0 samples every knot span and draws the curve."""
    for m in VALID:
        if m.problem(curve_object=True) is not None:
            continue
        for version in ((4, 2, 23), (4, 5, 18)):
            np.testing.assert_array_equal(m.curve_parameters(resolution, version),
                                          m.legacy_curve_parameters(resolution))
            expected = ("polygon" if m.cyclic and resolution == 1 else
                        "point" if not m.cyclic and resolution * (m.count - 1) == 1 else "curve")
            assert m.curve_drawing(resolution, version) == expected, m
        np.testing.assert_array_equal(m.curve_parameters(resolution, (5, 0, 1)),
                                      m.curve_parameters(resolution))
        assert m.curve_drawing(resolution, (5, 0, 1)) == "curve"
