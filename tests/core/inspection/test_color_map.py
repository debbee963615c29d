"""Colour maps: ends, monotone lightness, the diverging centre, clamping, NaN, bad ranges."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.inspection import color_map
from offset_inspector.core.errors import InputError

REC709 = np.array([0.2126, 0.7152, 0.0722])  # relative luminance of linear RGB


def luminance(rgba):
    return rgba[..., :3] @ REC709


@pytest.mark.parametrize("name", sorted(color_map.TABLES))
def test_ends_are_the_table_ends_in_linear_light(name):
    table = color_map.TABLES[name]
    rgba = color_map.apply([-3.0, 2.0, 7.0, 12.0], 2.0, 7.0, name)
    np.testing.assert_allclose(rgba[:2, :3], color_map.srgb_to_linear(table[0]) * [[1], [1]],
                               atol=1e-15)
    np.testing.assert_allclose(rgba[2:, :3], color_map.srgb_to_linear(table[-1]) * [[1], [1]],
                               atol=1e-15)
    np.testing.assert_array_equal(rgba[:, 3], 1.0)


def test_stops_are_hit_exactly():
    table = color_map.SEQUENTIAL
    t = np.arange(len(table)) / (len(table) - 1)
    np.testing.assert_allclose(color_map.sequential(t, 0, 1)[:, :3],
                               color_map.srgb_to_linear(table), atol=1e-14)


def test_sequential_lightness_rises_monotonically():
    lum = luminance(color_map.sequential(np.linspace(-1.0, 1.0, 2001), -1.0, 1.0))
    assert np.all(np.diff(lum) > 0)


def test_diverging_is_lightest_at_the_centre_and_darkens_to_both_ends():
    t = np.linspace(0.0, 1.0, 2001)
    lum = luminance(color_map.diverging(t, 0.0, 1.0))
    assert np.argmax(lum) == 1000
    assert np.all(np.diff(lum[:1001]) > 0) and np.all(np.diff(lum[1000:]) < 0)
    np.testing.assert_allclose(color_map.diverging([0.5], 0, 1)[0, :3],
                               color_map.srgb_to_linear(color_map.DIVERGING[4]), atol=1e-15)


@given(st.floats(-10, -0.1), st.floats(0.1, 10), st.floats(0.0, 1.0))
def test_diverging_centre_is_grey_and_each_side_is_scaled_alone(lo, hi, s):
    grey = color_map.srgb_to_linear(color_map.DIVERGING[4])
    np.testing.assert_allclose(color_map.diverging([0.0], lo, hi, centre=0.0)[0, :3], grey,
                               atol=1e-15)
    left = color_map.diverging([lo * s], lo, hi, centre=0.0)
    right = color_map.diverging([hi * s], lo, hi, centre=0.0)
    np.testing.assert_allclose(left, color_map.diverging([0.5 - 0.5 * s], 0, 1), atol=1e-12)
    np.testing.assert_allclose(right, color_map.diverging([0.5 + 0.5 * s], 0, 1), atol=1e-12)


@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=40), st.floats(-100, 100),
       st.floats(0.0, 100))
def test_values_map_into_the_unit_cube_and_clamp(values, lo, width):
    rgba = color_map.sequential(values, lo, lo + width)
    assert rgba.shape == (len(values), 4)
    assert np.all((rgba >= 0) & (rgba <= 1))
    clamped = color_map.sequential(np.clip(values, lo, lo + width), lo, lo + width)
    np.testing.assert_array_equal(rgba, clamped)


def test_shape_is_kept_nan_is_grey_and_constant_range_is_the_middle():
    values = np.array([[0.0, np.nan], [1.0, 3.0]])
    rgba = color_map.sequential(values, 0.0, 2.0)
    assert rgba.shape == (2, 2, 4)
    np.testing.assert_array_equal(rgba[0, 1], color_map.NAN_COLOR)
    constant = color_map.sequential([5.0, 5.0], 5.0, 5.0)
    np.testing.assert_allclose(constant, color_map.sequential([0.5, 0.5], 0.0, 1.0))


def test_srgb_decoding_matches_the_standard_at_known_points():
    np.testing.assert_allclose(color_map.srgb_to_linear([0.0, 0.04045, 0.5, 1.0]),
                               [0.0, 0.04045 / 12.92, 0.21404114048223255, 1.0], rtol=1e-12)


@pytest.mark.parametrize("lo, hi", [(1.0, 0.0), (0.0, np.inf), (np.nan, 1.0)])
def test_bad_ranges_are_refused(lo, hi):
    with pytest.raises(InputError, match="colour map"):
        color_map.sequential([0.5], lo, hi)


def test_centre_outside_the_range_is_refused():
    with pytest.raises(InputError, match="centre"):
        color_map.diverging([0.5], 0.0, 1.0, centre=2.0)
