"""Colour scales with a meaning (issue 16): anchored to the tolerances, noise shown as zero,
values beyond a tolerance in one colour, cusp and curvature clamped and counted."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.inspection import color_map, scales
from offset_inspector.core.models import primitives

BOTTOM = color_map.sequential([0.0], 0.0, 1.0)[0]   # the sequential map's zero colour
TOP = color_map.sequential([1.0], 0.0, 1.0)[0]


@pytest.mark.parametrize("angle_tolerance", [1e-2, 1.0])
def test_numerical_noise_of_a_crease_looks_like_zero(angle_tolerance):
    """The pair offsets' 8.1e-14 and the inputs' 5.9e-7 degree creases of issue 16 are noise:
    the bottom colour, as an exact 0 is; a crease a tenth of the tolerance is not."""
    values = np.array([0.0, 1e-13, 8.1e-14, 5.9e-7, 0.1 * angle_tolerance])
    rgba, scale = scales.colour("oi_crease_deg", values, angle_tolerance_deg=angle_tolerance)
    assert scale.kind == "log" and scale.hi == angle_tolerance
    assert 5.9e-7 < scale.floor < 0.1 * angle_tolerance
    np.testing.assert_array_equal(rgba[:4], np.tile(BOTTOM, (4, 1)))
    assert np.abs(rgba[4] - BOTTOM).max() > 0.1
    texts = scale.legend_texts()
    assert texts["low"] == f"<= {scale.floor:.3g}" and "log scale" in texts["title"]


def test_the_crease_floor_is_the_noise_level_or_four_decades_below_the_tolerance():
    assert scales.crease_floor(1.0) == pytest.approx(1e-4)
    assert scales.crease_floor(1e-2) == pytest.approx(1e-6)
    assert scales.crease_floor(1e-3) == scales.CREASE_NOISE_DEG  # never down into the noise
    assert scales.crease_floor(1e-7) == pytest.approx(1e-11)     # a tolerance below the noise


@pytest.mark.parametrize("attribute", ["oi_offset_error", "oi_gap", "oi_crease_deg"])
def test_values_beyond_the_tolerance_get_the_distinct_colour_and_are_counted(attribute):
    tolerance = 0.01
    values = np.array([0.0, 0.5 * tolerance, tolerance, 1.0001 * tolerance, 3.0 * tolerance])
    rgba, scale = scales.colour(attribute, values, tolerance=tolerance,
                                angle_tolerance_deg=tolerance)
    assert (scale.lo, scale.hi, scale.above) == (0.0, tolerance, 2)
    np.testing.assert_array_equal(rgba[3:], np.tile(scales.OVER_COLOR, (2, 1)))
    np.testing.assert_allclose(rgba[2], TOP)  # the tolerance itself: the top of the map
    table = color_map.srgb_to_linear(color_map.SEQUENTIAL)
    assert np.linalg.norm(table - np.asarray(scales.OVER_COLOR[:3]), axis=1).min() > 0.2
    anchor = "angle tolerance" if attribute == "oi_crease_deg" else "tolerance"
    assert scale.legend_texts()["over"] == f"> 0.01: beyond the {anchor} (2)"


def test_the_cusp_scale_is_centred_on_1_and_clamped_to_its_stated_range():
    """The teaspoon's [-0.73, 8016] (a nearly degenerate bowl tip): [-1, 3], the tip counted."""
    values = np.array([-0.73, 0.2, 1.0, 2.5, 8016.0])
    rgba, scale = scales.colour("oi_cusp", values)
    lo, hi = 1.0 - scales.CUSP_HALF_RANGE[1], 1.0 + scales.CUSP_HALF_RANGE[1]
    assert (scale.lo, scale.centre, scale.hi) == (lo, 1.0, hi) == (-1.0, 1.0, 3.0)
    assert (scale.below, scale.above) == (0, 1)
    np.testing.assert_array_equal(rgba[4], scale.colours([hi])[0])
    assert np.allclose(rgba[2, :3], rgba[2, 0])  # the fold d * kappa = 1 is the grey middle
    assert rgba[0, 2] > rgba[0, 0] and rgba[3, 0] > rgba[3, 2]  # blue below, red beyond
    assert scale.legend_texts()["clamped"] == "clamped: 0 below -1, 1 above 3"
    # a surface far from folding still shows [0, 2]: the fold is always on the bar
    small = scales.scale_of("oi_cusp", np.array([0.9, 1.1]))
    assert (small.lo, small.hi) == (0.0, 2.0)


def test_rounding_of_a_constant_curvature_is_not_counted_as_clamped():
    """A sphere's K in float32 (Blender's attributes): 1/4 give or take 1e-7, nothing clamped."""
    rng = np.random.default_rng(3)
    values = (0.25 * (1.0 + 1e-7 * rng.standard_normal(500))).astype(np.float32)
    scale = scales.scale_of("oi_gauss", values)
    assert scale.hi == pytest.approx(0.25, rel=1e-6) and (scale.below, scale.above) == (0, 0)
    assert scale.legend_texts()["clamped"] is None


def test_every_shown_attribute_has_a_scale():
    from offset_inspector.core.inspection import diagnostics
    shown = {name for names in diagnostics.ATTRIBUTES.values() for name in names}
    assert shown == set(scales.MEASURES)


def test_curvature_outliers_are_clamped_and_counted():
    rng = np.random.default_rng(7)
    values = np.concatenate([rng.uniform(-1.0, 1.0, 980), [5e3, -4e3, 7e4] * 4, np.zeros(8)])
    rgba, scale = scales.colour("oi_gauss", values)
    assert scale.centre == 0.0 and scale.lo == -scale.hi
    assert 0.9 < scale.hi < 1.0  # the 98th percentile of |K|, not the outliers' 7e4
    beyond = np.abs(values) > scale.hi
    assert scale.below + scale.above == beyond.sum() <= 0.02 * len(values) + 1
    assert scale.above == np.sum(values > scale.hi)
    ends = scale.colours([scale.lo, scale.hi])
    np.testing.assert_array_equal(rgba[values > scale.hi], np.tile(ends[1], (scale.above, 1)))
    assert f"{scale.above} above" in scale.legend_texts()["clamped"]


ATTRIBUTES = sorted(scales.MEASURES)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(ATTRIBUTES),
       st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=40),
       st.floats(1e-9, 1e3), st.floats(1e-9, 90.0))
def test_colours_follow_the_values_monotonically(attribute, values, tolerance, angle):
    """Along the sorted values the bar position never goes back, and for the sequential scales
    the luminance never falls until the distinct colour of the values beyond the tolerance."""
    values = np.sort(np.abs(values) if attribute in ("oi_offset_error", "oi_gap",
                                                     "oi_crease_deg") else np.asarray(values))
    scale = scales.scale_of(attribute, values, tolerance, angle)
    position = scale.position(values)
    assert np.all(np.diff(position) >= 0) and position.min() >= 0 and position.max() <= 1
    if scale.over_color is not None:
        within = values <= scale.hi
        luminance = scale.colours(values[within])[:, :3] @ [0.2126, 0.7152, 0.0722]
        assert np.all(np.diff(luminance) >= -1e-12)
        assert np.array_equal(scale.colours(values[~within]),
                              np.tile(scale.over_color, ((~within).sum(), 1)))
        assert scale.above == (~within).sum()


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(ATTRIBUTES), st.floats(1e-6, 1e2))
def test_the_bar_runs_from_the_bottom_to_the_top_colour(attribute, tolerance):
    scale = scales.scale_of(attribute, np.array([-2.0, 0.5, 3.0]), tolerance, tolerance)
    position = scale.position(scale.bar(9))
    np.testing.assert_allclose(position, np.linspace(0.0, 1.0, 9), atol=1e-12)


def test_a_scale_survives_json():
    _, scale = scales.colour("oi_crease_deg", np.array([0.0, 3.0]), angle_tolerance_deg=1.0)
    assert scales.Scale.from_json(scale.to_json()) == scale


@pytest.mark.parametrize("anchor", [None, 0.0, -1.0, float("nan"), float("inf")])
def test_a_scale_without_its_anchor_is_refused(anchor):
    with pytest.raises(InputError, match="oi_gap: its colour scale needs a positive finite "
                                         "tolerance"):
        scales.scale_of("oi_gap", np.array([0.1]), tolerance=anchor)
    with pytest.raises(InputError, match="angle tolerance"):
        scales.scale_of("oi_crease_deg", np.array([0.1]), angle_tolerance_deg=anchor)
    with pytest.raises(InputError, match="no colour scale for 'oi_shine'"):
        scales.scale_of("oi_shine", np.array([0.1]))


def test_tolerances_are_the_offsets_own_else_the_defaults():
    from offset_inspector.core.splines.bspline import default_tolerance
    base = primitives.sphere(1.0, name="ball")
    offset = primitives.sphere(1.2, name="ball.offset")
    offset.meta.update(tolerance=0.004, angle_tolerance=0.5)
    assert scales.tolerances_of([base, offset], 1.0) == (0.004, 0.5)
    assert scales.tolerances_of([base], 1.0) == (default_tolerance(base), 1.0)


# ---------------------------------------------------------------- the worst value a picture shows

@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=40), st.data())
def test_the_worst_value_is_the_far_end_of_its_scale(values, data):
    """Among the counted values: the largest error / gap / crease / cusp, the lowest draft, the
    curvature largest in magnitude; None for zebra or when nothing counts."""
    values = np.array(values)
    where = np.array(data.draw(st.lists(st.booleans(), min_size=len(values),
                                        max_size=len(values))))
    expected = {"oi_gap": values, "oi_crease_deg": values, "oi_cusp": values,
                "oi_offset_error": values, "oi_draft_deg": -values, "oi_mean": np.abs(values),
                "oi_gauss": np.abs(values)}
    for attribute, badness in expected.items():
        index = scales.worst_index(attribute, values, where)
        if not where.any():
            assert index is None
            continue
        assert where[index] and badness[index] == badness[where].max()
    assert scales.worst_index("oi_zebra", values) is None
    assert scales.worst_index("oi_gap", values) == int(np.argmax(values))  # every value counts


def test_the_worst_value_ignores_nan_and_refuses_an_unknown_attribute():
    assert scales.worst_index("oi_gap", [np.nan, 1.0, np.nan]) == 1
    assert scales.worst_index("oi_gap", [np.nan]) is None
    with pytest.raises(InputError, match="no colour scale"):
        scales.worst_index("oi_nothing", [1.0])


def test_the_cusp_scale_of_an_offset_with_loops_shows_them_in_the_loop_colour():
    """Issue 13: the CUSP/LOOP legend: a cusp scale made with oi_loop counts the loop vertices
    (those that count, inside the trims), paints them in LOOP_COLOR over the cusp map and says
    so in its legend; without oi_loop, or on another attribute, there is no LOOP entry."""
    cusp = np.array([0.2, 0.9, 1.4, 2.0, 0.5])
    loop = np.array([False, False, True, True, True])
    trimmed = np.array([False, False, False, False, True])  # the last: outside the trims
    parts = [([], {"oi_cusp": cusp, scales.LOOP: loop, "oi_trimmed": trimmed})]
    scale = scales.shared_scale("oi_cusp", parts, 1.0)
    assert scale.looped == 2
    rgba = scale.colours(cusp, loop)
    np.testing.assert_array_equal(rgba[loop], np.tile(scales.LOOP_COLOR, (3, 1)))
    np.testing.assert_array_equal(rgba[~loop], scale.colours(cusp[~loop]))
    assert not np.any(np.all(np.isclose(scale.colours(np.linspace(-1, 3, 201)),
                                        scales.LOOP_COLOR), axis=1))  # not a colour of the map
    texts = scale.legend_texts()
    assert texts["loop"].startswith("loop:") and "(2)" in texts["loop"]
    assert texts["loop"] in scale.summary()
    assert scales.Scale.from_json(scale.to_json()) == scale
    plain = scales.shared_scale("oi_cusp", [([], {"oi_cusp": cusp})], 1.0)
    assert plain.looped is None and plain.legend_texts()["loop"] is None
    np.testing.assert_array_equal(plain.colours(cusp, loop), plain.colours(cusp))
    error = scales.scale_of("oi_offset_error", cusp, tolerance=1.0, loop=loop)
    assert error.looped is None
