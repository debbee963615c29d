"""The pair method (Satoh et al.): two C1 bicubic offsets with no gap and no crease along the
common boundary, within the tolerance of the exact offset: the distance measured both ways
(result -> offset and offset -> result) on a dense grid, here independently of
core.methods.fitting's measure, or flagged. The closed forms of its steps: test_becker.py,
test_constraints.py."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.formats import bpt
from offset_inspector.core.geometry import boundary, nearest
from offset_inspector.core.methods.satoh import pair, refinement
from offset_inspector.core.models import models
from offset_inspector.core.splines import knot_ops
from offset_inspector.core.splines.bspline import BSplineSurface
from offset_inspector.core.errors import InputError

from ....conftest import TEAPOT

DENSE = 61  # per direction: the independent dense check of the distance to the exact offset


# ---------------------------------------------------------------- the G1 pairs

def wavy_net(nu, nv, size=80.0, seed=1):
    rng = np.random.default_rng(seed)
    u = np.linspace(0, 1, nu)[:, None] + np.zeros((1, nv))
    v = np.linspace(0, 1, nv)[None, :] + np.zeros((nu, 1))
    z = 6 * np.sin(2.5 * u) * np.cos(2 * v) + rng.uniform(-1.5, 1.5, (nu, nv))
    return np.stack([size * u, 0.6 * size * v, z], axis=2)


def split_pair():
    """A bicubic B-spline cut in two at its knot u = 0.4 (knot raised to multiplicity 3)."""
    ku = np.array([0, 0, 0, 0, 0.4, 0.7, 1, 1, 1, 1.0])
    kv = np.array([0, 0, 0, 0, 0.5, 1, 1, 1, 1.0])
    whole = knot_ops.insert_knot(BSplineSurface((3, 3), (ku, kv), wavy_net(6, 5)), 0.4, 2, 0)
    ku = whole.knots[0]
    left = BSplineSurface((3, 3), (np.r_[ku[:7], 0.4], kv), whole.points[:4], name="Left")
    right = BSplineSurface((3, 3), (np.r_[0.4, ku[4:]], kv), whole.points[3:], name="Right")
    return left, right


def scaled_pair(ratio=2.0):
    """Two Bezier patches joined G1, not C1: B's first leg is `ratio` times A's last leg."""
    a = wavy_net(4, 4, seed=2)
    b = np.empty_like(a)
    b[0] = a[3]
    b[1] = a[3] + ratio * (a[3] - a[2])
    b[2] = b[1] + np.array([25.0, 0, 2.0])
    b[3] = b[2] + np.array([20.0, 0, -3.0])
    b[2, :, 1] += np.array([0, 1.0, -1.0, 0.5])
    k = np.array([0, 0, 0, 0, 1, 1, 1, 1.0])
    return BSplineSurface((3, 3), (k, k), a, name="A"), BSplineSurface((3, 3), (k, k), b, name="B")


def teapot_pair(i, j):
    patches = bpt.read(TEAPOT)
    return patches[i], patches[j]


# ---------------------------------------------------------------- what every result must show

def exact_offset(surface, distance, u, v):
    normals, _, ders = surface.normals(u, v)
    return ders[0, 0] + distance * normals


def independent_distances(source, result, distance, n=DENSE):
    """Both directions on an n x n grid, by other means than the measure under test (which
    takes nearest.distances with the distance, the exact offset's feet): offset -> result by
    the nearest points on the result (nearest.distances); result -> offset through the base: the
    nearest point of the
    offset O to a point P is S + d N at the nearest point of S to P (O's normal there is S's,
    P - O along it), so |P - (S + d N)| at P's nearest point of S (Newton on S) bounds P's
    distance from O, and is it wherever that point is inside the domain."""
    (u0, u1), (v0, v1) = source.domain
    gu, gv = (a.ravel() for a in np.meshgrid(np.linspace(u0, u1, n), np.linspace(v0, v1, n),
                                             indexing="ij"))
    exact = exact_offset(source, distance, gu, gv)
    start = np.column_stack([gu, gv])
    from_offset, _ = nearest.distances(result, exact, start)
    points = result.evaluate(gu, gv)
    feet = nearest.footpoints(source, points, start)
    to_offset = np.linalg.norm(points - exact_offset(source, distance, *feet.T), axis=1)
    return to_offset.max(), from_offset.max()


def check_result(sources, results, distance, tolerance):
    a, b = sources
    size = boundary.model_size(a, b)
    for source, result in zip(sources, results):
        assert result.degree == (3, 3) and not result.rational
        assert result.meta["method"] == "pair" and result.meta["source"] == [source.name]
        for axis in (0, 1):  # C1: every interior knot at most double
            knots = result.knots[axis]
            inner = knots[4:-4]
            assert np.all(knots[:4] == knots[0]) and np.all(knots[-4:] == knots[-1])
            values, counts = np.unique(inner, return_counts=True)
            assert np.all(counts <= 2), counts
            assert result.domain[axis] == pytest.approx(source.domain[axis], abs=1e-14)
        # dense grid, independent of the fitting samples and of the measure: both ways
        to_offset, from_offset = independent_distances(source, result, distance)
        meta = result.meta
        assert max(to_offset, from_offset) <= tolerance, (source.name, to_offset, from_offset)
        assert meta["max_error"] <= tolerance and meta["flags"] == []
        assert meta["max_error"] == max(meta["max_error_to_offset"], meta["max_error_from_offset"])
        assert meta["error_measure"] == "sampled"
        # the measure (101 x 101 + knots, zoomed at its peaks) misses no more than the
        # independent 61 x 61 grid finds
        assert to_offset <= 1.01 * meta["max_error_to_offset"] + 1e-12 * size
        assert from_offset <= 1.01 * meta["max_error_from_offset"] + 1e-12 * size
    join = boundary.measure_join(results[0], results[1], boundary.find_common_boundary(a, b),
                                 samples=500)
    assert join.max_gap <= 1e-9 * size, join.max_gap
    assert join.max_crease_deg <= 1e-4, join.max_crease_deg
    assert results[0].meta["max_gap"] <= 1e-9 * size
    assert results[0].meta["max_crease_deg"] <= 1e-4
    return join


@pytest.mark.parametrize("distance", [5.0, -5.0])
def test_split_bspline_inward_and_outward(distance):
    sources = split_pair()
    results = pair.offset_entities(list(sources), distance, 0.1, 1.0)
    check_result(sources, results, distance, 0.1)


@pytest.mark.parametrize("distance", [8.0, -8.0])
def test_g1_not_c1_bezier_pair(distance):
    sources = scaled_pair(2.0)
    results = pair.offset_entities(list(sources), distance, 0.1, 1.0)
    check_result(sources, results, distance, 0.1)
    # the offsets are G1 but not C1 either: cross-boundary derivatives differ in length
    a, b = results
    t = np.linspace(0, 1, 7)
    da = a.derivatives(np.ones_like(t), t, 1)[1, 0]
    db = b.derivatives(np.zeros_like(t), t, 1)[1, 0]
    assert np.max(np.abs(np.linalg.norm(db, axis=1) / np.linalg.norm(da, axis=1) - 1)) > 0.1


def test_edges_in_other_directions_and_reversed():
    """B's boundary on its edge v = 0, running against A's u = 1 edge: the results keep each
    source's own parameters."""
    a, b = scaled_pair(1.5)
    turned = BSplineSurface(b.degree, b.knots, b.points.transpose(1, 0, 2)[::-1], name="Turned")
    found = boundary.find_common_boundary(a, turned)
    assert (found.edge_a, found.edge_b, found.reversed) == ((0, 1), (1, 0), True)
    results = pair.offset_entities([a, turned], 6.0, 0.1, 1.0)
    check_result((a, turned), results, 6.0, 0.1)


def test_nearly_g1_sources_give_g1_offsets():
    """Sources G1 only within the angle tolerance (a 0.34 degree crease): the offsets share the
    mean boundary curves and join G1 all the same, within the tolerance of both exact offsets."""
    a, b = scaled_pair(2.0)
    points = b.points.copy()
    points[1, :, 2] += 0.006 * np.linalg.norm(points[1] - points[0], axis=1)
    bent = BSplineSurface(b.degree, b.knots, points, name="Bent")
    assert 0.3 < boundary.check_g1(a, bent, boundary.find_common_boundary(a, bent), 1.0) < 0.4
    results = pair.offset_entities([a, bent], 8.0, 0.1, 1.0)
    check_result((a, bent), results, 8.0, 0.1)


@pytest.mark.parametrize("patches, distance", [((4, 5), 0.3), ((4, 5), -0.3), ((0, 4), 0.3)])
def test_teapot_neighbours(patches, distance):
    sources = teapot_pair(*patches)
    results = pair.offset_entities(list(sources), distance, 0.01, 1.0)
    check_result(sources, results, distance, 0.01)


def test_bottle_paper_setting():
    sources = models.bottle()
    results = pair.offset_entities(sources, 5.0, 0.1, 1.0)
    check_result(sources, results, 5.0, 0.1)
    for result in results:  # the closed boundary: C1 across the seam v = 0 = 1 too
        assert result.meta["closed_boundary"]
        u = np.linspace(0, 1, 9)
        start = result.derivatives(u, np.zeros_like(u), 1)
        end = result.derivatives(u, np.ones_like(u), 1)
        np.testing.assert_allclose(start[0, 0], end[0, 0], rtol=0, atol=1e-12 * 80)
        np.testing.assert_allclose(start[0, 1], end[0, 1], rtol=0, atol=1e-9 * 80)


def g1_bezier_pair(rng, seed, ratio):
    """Two bicubic Bezier patches A, B joined G1 (not C1: B's first row steps `ratio` times
    A's last) along A's last row; B's outer rows drawn from rng."""
    a = wavy_net(4, 4, seed=seed)
    b = np.empty_like(a)
    b[0], b[1] = a[3], a[3] + ratio * (a[3] - a[2])
    b[2] = b[1] + np.array([25.0, 0, 0]) + rng.uniform(-2, 2, (4, 3))
    b[3] = b[2] + np.array([20.0, 0, 0]) + rng.uniform(-2, 2, (4, 3))
    knots = np.array([0, 0, 0, 0, 1, 1, 1, 1.0])
    return (BSplineSurface((3, 3), (knots, knots), a, name="A"),
            BSplineSurface((3, 3), (knots, knots), b, name="B"))


@settings(max_examples=5)
@given(st.integers(0, 10 ** 6), st.floats(0.5, 3.0), st.floats(2.0, 8.0), st.booleans())
def test_random_g1_pairs(seed, ratio, distance, inward):
    sources = g1_bezier_pair(np.random.default_rng(seed), seed, ratio)
    distance = -distance if inward else distance
    try:
        results = pair.offset_entities(list(sources), distance, 0.1, 1.0)
    except InputError as err:
        assert "cusps" in str(err)
        return
    check_result(sources, results, distance, 0.1)


# ---------------------------------------------------------------- refusals

def test_cusping_distance_is_reported_with_its_region():
    with pytest.raises(InputError, match=r"cusps on Body.*parameter box u in \[0\.\d+"):
        pair.offset_entities(models.bottle(), -5.0, 0.1, 1.0)


def test_refuses_other_input():
    a, b = scaled_pair()
    with pytest.raises(InputError, match="exactly two B-spline surfaces"):
        pair.offset_entities([a], 1.0, 0.1)
    with pytest.raises(InputError, match="does not take the option"):
        pair.offset_entities([a, b], 1.0, 0.1, grid=(3, 3))
    far = BSplineSurface(b.degree, b.knots, b.points + np.array([0, 0, 10.0]), name="Far")
    with pytest.raises(InputError, match="do not touch"):
        pair.offset_entities([a, far], 1.0, 0.1)
    creased = b.points.copy()
    creased[1, :, 2] += 10.0
    bent = BSplineSurface(b.degree, b.knots, creased, name="Bent")
    with pytest.raises(InputError, match="not G1 along their common boundary"):
        pair.offset_entities([a, bent], 1.0, 0.1)


# ---------------------------------------------------------------- the dense check, both ways

def drawn_pair(seed):
    """A random G1 (not C1) pair of Bezier patches and a distance, drawn from the seed."""
    rng = np.random.default_rng(seed)
    ratio, distance = rng.uniform(0.5, 3), rng.uniform(2, 8) * rng.choice([-1, 1])
    return g1_bezier_pair(rng, seed, ratio), float(distance)


def test_where_the_dense_check_misses_the_patches_are_bisected(monkeypatch):
    """Drawn pair 26 at tolerance 0.01 passes every fitting sample and check grid point after
    2 rounds, but the dense both-ways check misses: one dense refinement (Step 2's bisection
    of the patches holding the missing samples) brings both results within the tolerance."""
    sources, distance = drawn_pair(26)
    results = pair.offset_entities(list(sources), distance, 0.01, 1.0)
    assert results[0].meta["dense_refinements"] == 1
    check_result(sources, results, distance, 0.01)
    # without the dense refinements the miss is flagged, with the measured figure
    monkeypatch.setattr(refinement, "MAX_DENSE_REFINEMENTS", 0)
    flagged = pair.offset_entities(list(sources), distance, 0.01, 1.0)
    missed = [r for r in flagged if r.meta["max_error"] > 0.01]
    assert missed and all(r.meta["flags"] == [
        f"tolerance not reached on the dense check grid (both ways): max_error "
        f"{r.meta['max_error']:.3g} > 0.01 after 0 dense refinements"] for r in missed)


@settings(max_examples=4, deadline=None)
@given(st.floats(0.002, 0.05), st.sampled_from([((4, 5), 0.3), ((4, 5), -0.3), ((0, 4), 0.3)]))
def test_teapot_pairs_meet_any_tolerance_both_ways_or_say_so(tolerance, case):
    patches, distance = case
    sources = teapot_pair(*patches)
    results = pair.offset_entities(list(sources), distance, tolerance, 1.0)
    for source, result in zip(sources, results):
        to_offset, from_offset = independent_distances(source, result, distance)
        if result.meta["flags"]:
            assert result.meta["max_error"] > tolerance
        else:
            assert max(to_offset, from_offset) <= tolerance
            assert result.meta["max_error"] <= tolerance


def test_the_same_surface_twice_is_refused():
    """Issue 18: a surface and a copy of itself share every edge with the same normals but
    overlap (crease 180 degrees between consistently oriented normals); pair used to return
    two offsets with max_crease_deg 180 and no flag."""
    (a, _), distance = drawn_pair(3)
    copy = BSplineSurface(a.degree, a.knots, a.points.copy(), name="A copy")
    with pytest.raises(InputError, match="same side of their common boundary"):
        pair.offset_entities([a, copy], distance, 0.01, 1.0)
