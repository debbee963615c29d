"""The Sec. 2 baselines (core/methods/satoh/baselines.py): each result is a bicubic B-spline within
the
tolerance of the exact offset (the distance measured both ways, as for the pair method), and
two G1 surfaces offset one by one show a gap or a crease along their common boundary, measured
like the pair method's (boundary.measure_join)."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core import offset
from offset_inspector.core.formats import bpt
from offset_inspector.core.geometry import boundary, nearest
from offset_inspector.core.methods import fitting
from offset_inspector.core.methods.satoh import baselines
from offset_inspector.core.models import models, primitives
from offset_inspector.core.splines.bezier import elevate
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
from offset_inspector.core.errors import InputError

from ....conftest import TEAPOT
from ...geometry.test_boundary import bicubic, split_at_knot
from .test_pair import independent_distances

ALPHA, GAMMA = 1.7, 0.6


def skewed_g1_pair(rng):
    """Two bicubic Bezier patches joined G1, not C1: across the common row R, the second
    patch's first leg is b_1 - R = alpha (R - a_2) + gamma E / 3 with E the degree-elevated
    derivative of the boundary curve, so S_u(b) = alpha S_u(a) + gamma S_v exactly."""
    grid = np.stack(np.meshgrid(np.arange(4.0), np.arange(4.0), indexing="ij"), -1) * 10
    a = np.concatenate([grid, np.zeros((4, 4, 1))], -1) + rng.normal(size=(4, 4, 3))
    r = a[3]
    e = elevate(3.0 * np.diff(r, axis=0))
    b = np.empty_like(a)
    b[0] = r
    b[1] = r + ALPHA * (r - a[2]) + GAMMA * e / 3.0
    b[2] = b[1] + (b[1] - r) + 0.3 * rng.normal(size=(4, 3))
    b[3] = b[2] + (b[1] - r) + 0.3 * rng.normal(size=(4, 3))
    knots = (bpt.bezier_knots(3), bpt.bezier_knots(3))
    return [BSplineSurface((3, 3), knots, a, name="SkewA"), BSplineSurface((3, 3), knots, b,
                                                                               name="SkewB")]


def teapot_pair():
    patches = {p.name: p for p in bpt.read(TEAPOT)}
    return [patches["teapot.04"], patches["teapot.05"]]


# name: (surfaces, distance, tolerance); the bottle at the paper's setting (Sec. 4); the cut
# bicubic (smallest curvature radius 1.5) offset inwards
PAIRS = {
    "bottle": (models.bottle, 5.0, 0.1),
    "cut": (lambda: split_at_knot(bicubic(np.random.default_rng(2)), 0.4), -0.5, 0.01),
    "teapot": (teapot_pair, 0.3, 0.01),
    "skewed": (lambda: skewed_g1_pair(np.random.default_rng(6)), 2.0, 0.05),
}
CACHE = {}


def run(pair, method):
    if (pair, method) not in CACHE:
        make, distance, tolerance = PAIRS[pair]
        sources = make()
        CACHE[pair, method] = sources, offset.offset(sources, method, distance, tolerance)
    return CACHE[pair, method]


def test_the_skewed_pair_is_g1_and_not_c1():
    a, b = skewed_g1_pair(np.random.default_rng(6))
    cb = boundary.find_common_boundary(a, b)
    assert boundary.check_g1(a, b, cb, 1e-6) < 1e-9
    t = np.linspace(0, 1, 50)
    da, db = a.derivatives(np.ones(50), t, 1), b.derivatives(np.zeros(50), t, 1)
    np.testing.assert_allclose(db[1, 0], ALPHA * da[1, 0] + GAMMA * da[0, 1], rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", baselines.BASELINES)
@pytest.mark.parametrize("pair", list(PAIRS))
def test_results_are_bicubic_and_within_the_measured_tolerance(pair, method):
    sources, results = run(pair, method)
    _, distance, tolerance = PAIRS[pair]
    assert [r.name for r in results] == [f"{s.name}.offset" for s in sources]
    rng = np.random.default_rng(0)
    for source, result in zip(sources, results):
        assert isinstance(result, BSplineSurface) and result.degree == (3, 3)
        assert result.domain == source.domain
        meta = result.meta
        assert (meta["method"], meta["distance"], meta["tolerance"]) == \
            (method, distance, tolerance)
        assert "flags" not in meta, meta["flags"]
        assert 0 < meta["max_error"] <= tolerance
        assert meta["max_error"] == max(meta["max_error_to_offset"], meta["max_error_from_offset"])
        assert meta["error_measure"] == "sampled"
        # measured, not assumed: the exact offset at random parameters is no farther from the
        # result than the reported figure (up to what a grid can miss)
        (u0, u1), (v0, v1) = source.domain
        u, v = rng.uniform(u0, u1, 2000), rng.uniform(v0, v1, 2000)
        exact = fitting.offset_points(source, distance, u, v)
        dist, _ = nearest.distances(result, exact, np.column_stack([u, v]))
        assert 0 < dist.max() <= 1.01 * meta["max_error_from_offset"]
        # and both ways on a grid, independently of the measure
        to_offset, from_offset = independent_distances(source, result, distance)
        assert max(to_offset, from_offset) <= tolerance
        assert to_offset <= 1.01 * meta["max_error_to_offset"]
        assert from_offset <= 1.01 * meta["max_error_from_offset"]


@settings(max_examples=4, deadline=None)
@given(st.floats(0.002, 0.05), st.sampled_from(baselines.BASELINES))
def test_the_teapot_pair_meets_any_tolerance_both_ways_or_says_so(tolerance, method):
    sources = teapot_pair()
    for source, result in zip(sources, offset.offset(sources, method, 0.3, tolerance)):
        to_offset, from_offset = independent_distances(source, result, 0.3)
        if result.meta.get("flags"):
            assert any("tolerance" in flag for flag in result.meta["flags"])
        else:
            measured = max(to_offset, from_offset)
            assert measured <= result.meta["max_error"] * 1.01 <= tolerance * 1.01
            assert result.meta["max_error"] <= tolerance


@pytest.mark.parametrize("method", baselines.BASELINES)
@pytest.mark.parametrize("pair", list(PAIRS))
def test_join_figures_are_measure_join_of_the_two_results(pair, method):
    sources, results = run(pair, method)
    join = boundary.measure_join(*results, boundary.find_common_boundary(*sources))
    for result in results:
        assert result.meta["max_gap"] == join.max_gap
        assert result.meta["max_crease_deg"] == join.max_crease_deg
    assert np.all(np.isfinite(join.gap)) and np.all(np.isfinite(join.crease_deg))


def figures(pair, method):
    sources, results = run(pair, method)
    return results[0].meta["max_gap"] / boundary.model_size(*sources), results[0].meta[
        "max_crease_deg"]


# the pair method's limits (issue 4): gap <= 1e-9 of the model size, crease <= 1e-4 degrees
PAIR_GAP, PAIR_CREASE = 1e-9, 1e-4


@pytest.mark.parametrize("method", ["hoschek", "independent"])
@pytest.mark.parametrize("pair", list(PAIRS))
def test_least_squares_baselines_crease_on_every_pair(pair, method):
    gap, crease = figures(pair, method)
    assert crease > 100 * PAIR_CREASE  # degrees: visible creases


@pytest.mark.parametrize("pair", list(PAIRS))
def test_independent_fits_open_gaps_on_every_pair(pair):
    gap, _ = figures(pair, "independent")
    assert gap > 1e3 * PAIR_GAP


@pytest.mark.parametrize("pair", ["bottle", "cut", "skewed"])
def test_hoschek_opens_a_gap_where_the_grids_differ_along_the_boundary(pair):
    # the two surfaces bend differently, so their adaptive grids differ along the boundary
    sources, results = run(pair, "hoschek")
    assert results[0].knots[1].tolist() != results[1].knots[1].tolist()
    gap, _ = figures(pair, "hoschek")
    assert gap > 1e3 * PAIR_GAP


def test_hoschek_on_equal_grids_has_no_gap_but_a_crease():
    # one patch each on the teapot pair: the same edge cubic on both sides, cross tangents
    # fitted apart
    gap, crease = figures("teapot", "hoschek")
    assert gap < PAIR_GAP and crease > 0.1


def test_farouki_creases_where_the_cross_derivatives_turn_along_the_boundary():
    # equal divisions along the boundary give no gap, but the Hermite cross derivatives of the
    # two offsets are not proportional (gamma != 0 and a curvature jump): a crease
    gap, crease = figures("skewed", "farouki")  # different divisions: a gap and a crease
    assert gap > 1e3 * PAIR_GAP and crease > 0.01
    gap, crease = figures("bottle", "farouki")
    assert gap < PAIR_GAP and crease > 1e-5
    # the cut bicubic (C2 across the cut): the right part's 4 x 6 cells lie 0.0119 from the
    # exact offset (result -> offset, at its edge v = 0; 0.0074 the other way), beyond the
    # tolerance 0.01, so it is fitted again finer, on the left part's divisions along the
    # boundary: Hermite data of one exact offset at the same nodes, neither gap nor crease
    gap, crease = figures("cut", "farouki")
    assert gap < PAIR_GAP and crease < 1e-6


def test_a_fold_is_reported_with_its_region():
    sphere = primitives.sphere(2.0)
    assert baselines.cusp_flags(sphere, 1.5) == []
    (flag,) = baselines.cusp_flags(sphere, -2.5)  # inward beyond the radius: the offset folds
    assert flag.startswith("cusps: the offset of sphere by -2.5 folds where d * curvature >= 1")


def test_bad_input_is_refused():
    body, _ = models.bottle()
    with pytest.raises(InputError, match="option\\(s\\) fit not supported"):
        offset.offset([body], "farouki", 1.0, 0.1, fit="polygon")
    curve = BSplineCurve(3, bpt.bezier_knots(3), np.eye(4, 3))
    with pytest.raises(InputError, match="curve is a bspline_curve, it offsets B-spline surfaces"):
        offset.offset([curve], "hoschek", 1.0, 0.1)


def c1_defect(surface, direction):
    """Largest |(P_{k+1} - P_k) / h_next - (P_k - P_{k-1}) / h_prev| / max |P_k - P_{k-1}| / h
    over the interior triple knots of a bicubic B-spline in one direction (zero: C1 there)."""
    knots = surface.knots[direction]
    net = np.moveaxis(surface.points, direction, 0)
    breaks = np.unique(knots)
    defects = [0.0]
    for value in breaks[1:-1]:
        k = int(np.searchsorted(knots, value, "left")) - 1  # the shared row of two patches
        before, after = value - breaks[breaks < value][-1], breaks[breaks > value][0] - value
        left, right = (net[k] - net[k - 1]) / before, (net[k + 1] - net[k]) / after
        defects.append(np.abs(right - left).max() / np.abs(left).max())
    return max(defects)


@pytest.mark.parametrize("method", ["farouki", "hoschek"])
@pytest.mark.parametrize("pair", list(PAIRS))
def test_patch_baselines_are_c1_inside_each_surface(pair, method):
    for result in run(pair, method)[1]:
        for direction in (0, 1):
            assert c1_defect(result, direction) < 1e-9


@pytest.mark.parametrize("pair", list(PAIRS))
def test_independent_fits_have_simple_knots(pair):
    for result in run(pair, "independent")[1]:
        for knots in result.knots:
            inner = knots[4:-4]
            assert len(np.unique(inner)) == len(inner)
