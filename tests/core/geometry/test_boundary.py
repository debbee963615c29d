"""Common boundary of two surfaces: edges found, parameters matched, G1 checked, gap and crease
measured (core/geometry/boundary.py)."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.formats import bpt
from offset_inspector.core.geometry import boundary
from offset_inspector.core.models import models
from offset_inspector.core.splines import knot_ops
from offset_inspector.core.splines.bspline import BSplineSurface
from offset_inspector.core.errors import InputError

from ...conftest import TEAPOT
from ...support import random_surface


def split_at_knot(surface, value, direction=0):
    """The two pieces of a surface cut at an interior knot: the knot raised to full
    multiplicity p + 1 by insertion (A5.4), then the control net cut between the pieces."""
    p = surface.degree[direction]
    knots = surface.knots[direction]
    have = knot_ops.multiplicity(knots, value)
    full = knot_ops.refine_knots(surface, [value] * (p + 1 - have), direction)
    knots = full.knots[direction]
    first = int(np.searchsorted(knots, value, "left"))  # the first copy of the knot
    points = np.moveaxis(full.points, direction, 0)
    pieces = []
    for rows, kv in ((slice(0, first), knots[:first + p + 1]), (slice(first, None), knots[first:])):
        all_knots = list(full.knots)
        all_knots[direction] = kv
        pieces.append(BSplineSurface(full.degree, all_knots,
                                     np.moveaxis(points[rows], 0, direction)))
    pieces[0].name, pieces[1].name = "Left", "Right"
    return pieces


def reverse_both(surface, name="Reversed"):
    """The same surface with u and v both reversed (the normal S_u x S_v keeps its side)."""
    (u0, u1), (v0, v1) = surface.domain
    ku, kv = surface.knots
    return BSplineSurface(surface.degree, ((u0 + u1) - ku[::-1], (v0 + v1) - kv[::-1]),
                          surface.points[::-1, ::-1], name=name)


def bicubic(rng):
    knots = np.r_[0, 0, 0, 0, 0.4, 0.7, 1, 1, 1, 1]
    return BSplineSurface((3, 3), (knots, knots), rng.normal(size=(6, 6, 3)) + np.stack(
        np.meshgrid(np.arange(6.0), np.arange(6.0), [0.0], indexing="ij"), -1)[..., 0, :] * 3)


def plane_patch(corner, along_x, along_y, name):
    """A flat bicubic Bezier patch corner + s along_x + t along_y, s, t in [0, 1]."""
    s = np.linspace(0, 1, 4)
    points = corner + s[:, None, None] * along_x + s[None, :, None] * along_y
    return BSplineSurface((3, 3), (bpt.bezier_knots(3), bpt.bezier_knots(3)), points, name=name)


def kinked_pair(angle_deg, lift=0.0):
    """Plane z = 0 on x in [0, 1] and a plane turned by angle_deg about the line x = 1, z = 0
    (lifted by `lift` along z): a C0 join with a crease of exactly angle_deg, a gap of `lift`."""
    a = plane_patch(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 2.0, 0]), "Flat")
    turn = np.radians(angle_deg)
    b = plane_patch(np.array([1.0, 0, lift]), np.array([np.cos(turn), 0, np.sin(turn)]),
                    np.array([0, 2.0, 0]), "Turned")
    return a, b


def matched_points(a, b, cb):
    pa = boundary.edge_derivatives(a, cb.edge_a, cb.samples_a)[0]
    pb = boundary.edge_derivatives(b, cb.edge_b, cb.samples_b)[0]
    return pa, pb


def test_bottle_body_u1_meets_shoulder_u0_g1():
    body, shoulder = models.bottle()
    cb = boundary.find_common_boundary(body, shoulder)
    assert (cb.edge_a, cb.edge_b, cb.reversed) == ((0, 1), (0, 0), False)
    np.testing.assert_allclose(cb.samples_b, cb.samples_a, rtol=0, atol=1e-12)
    pa, pb = matched_points(body, shoulder, cb)
    np.testing.assert_allclose(pa[:, 2], 50.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-12)
    assert boundary.check_g1(body, shoulder, cb, 1e-6) < 1e-9
    join = boundary.measure_join(body, shoulder, cb)
    assert join.gap.shape == (400,) and join.crease_deg.shape == (400,)
    assert join.max_gap < 1e-12 * boundary.model_size(body, shoulder)
    assert join.max_crease_deg < 1e-9
    np.testing.assert_allclose(join.params_a[:, 0], 1.0, rtol=0, atol=0)
    np.testing.assert_allclose(join.params_b[:, 0], 0.0, rtol=0, atol=0)


@settings(max_examples=12)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0, 1]))
def test_a_bspline_cut_at_a_knot_joins_itself_exactly(seed, direction):
    rng = np.random.default_rng(seed)
    whole = bicubic(rng)
    left, right = split_at_knot(whole, 0.4, direction)
    # the pieces are the whole surface: check at random parameters
    t = rng.uniform(0, 1, 50)
    for piece, lo, hi in ((left, 0, 0.4), (right, 0.4, 1)):
        s = lo + (hi - lo) * t
        uv = (s, t) if direction == 0 else (t, s)
        np.testing.assert_allclose(piece.evaluate(*uv), whole.evaluate(*uv), rtol=0, atol=1e-12)
    cb = boundary.find_common_boundary(left, right)
    assert (cb.edge_a, cb.edge_b, cb.reversed) == ((direction, 1), (direction, 0), False)
    np.testing.assert_allclose(cb.samples_b, cb.samples_a, rtol=0, atol=1e-9)
    pa, pb = matched_points(left, right, cb)
    np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-12)
    assert boundary.check_g1(left, right, cb, 1e-6) < 1e-7
    join = boundary.measure_join(left, right, cb, samples=300)
    assert join.max_gap < 1e-11 and join.max_crease_deg < 1e-7


def test_two_adjacent_teapot_patches():
    patches = {p.name: p for p in bpt.read(TEAPOT)}
    a, b = patches["teapot.04"], patches["teapot.05"]
    cb = boundary.find_common_boundary(a, b)
    assert (cb.edge_a, cb.edge_b, cb.reversed) == ((0, 1), (0, 0), False)
    pa, pb = matched_points(a, b, cb)
    np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-12)
    assert boundary.check_g1(a, b, cb, 1e-6) < 1e-9
    # body and bottom meet with the edge running the other way on the bottom patch
    c, d = patches["teapot.08"], patches["teapot.31"]
    cb = boundary.find_common_boundary(c, d)
    assert (cb.edge_a, cb.edge_b, cb.reversed) == ((1, 1), (1, 1), True)
    pa, pb = matched_points(c, d, cb)
    np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cb.samples_b, 1.0 - cb.samples_a, rtol=0, atol=1e-9)


def test_reversed_orientation_maps_t_to_its_mirror():
    left, right = split_at_knot(bicubic(np.random.default_rng(3)), 0.4)
    flipped = reverse_both(right)
    cb = boundary.find_common_boundary(left, flipped)
    assert (cb.edge_a, cb.edge_b, cb.reversed) == ((0, 1), (0, 1), True)
    np.testing.assert_allclose(cb.samples_b, 1.0 - cb.samples_a, rtol=0, atol=1e-9)
    pa, pb = matched_points(left, flipped, cb)
    np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-12)
    assert boundary.check_g1(left, flipped, cb, 1e-6) < 1e-7
    join = boundary.measure_join(left, flipped, cb)
    assert join.max_gap < 1e-11 and join.max_crease_deg < 1e-7
    # seen from the other side: the same matching, b's samples increasing
    back = cb.swapped()
    assert (back.edge_a, back.edge_b, back.reversed) == ((0, 1), (0, 1), True)
    assert np.all(np.diff(back.samples_a) > 0)
    np.testing.assert_allclose(back.samples_b, 1.0 - back.samples_a, rtol=0, atol=1e-9)
    assert boundary.measure_join(flipped, left, back).max_gap < 1e-11


def test_different_knot_vectors_and_domains_along_the_edge():
    left, right = split_at_knot(bicubic(np.random.default_rng(4)), 0.4)
    refined = knot_ops.refine_knots(right, [0.13, 0.5, 0.5, 0.91], direction=1)
    ku, kv = refined.knots
    stretched = BSplineSurface(refined.degree, (ku, 2.0 * kv), refined.points, name="Stretched")
    cb = boundary.find_common_boundary(left, stretched)
    assert (cb.edge_a, cb.edge_b, cb.reversed) == ((0, 1), (0, 0), False)
    assert cb.domain_b == (0.0, 2.0)
    np.testing.assert_allclose(cb.samples_b, 2.0 * cb.samples_a, rtol=0, atol=1e-9)
    pa, pb = matched_points(left, stretched, cb)
    np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-12)
    join = boundary.measure_join(left, stretched, cb)
    np.testing.assert_allclose(join.params_b[:, 1], 2.0 * join.params_a[:, 1], rtol=0, atol=1e-9)
    assert join.max_gap < 1e-11


def test_surfaces_that_do_not_touch_are_refused_with_the_closest_edges():
    a, b = kinked_pair(0.0, lift=0.25)
    with pytest.raises(InputError, match=r"surfaces Flat and Turned do not touch: the closest "
                                         r"edges are Flat u=1 and Turned u=0 at distance 0\.25"):
        boundary.find_common_boundary(a, b)
    # within a looser tolerance they do
    assert boundary.find_common_boundary(a, b, tolerance=0.3).max_distance == pytest.approx(0.25)


def test_a_c0_join_is_refused_by_check_g1_and_its_crease_measured():
    a, b = kinked_pair(30.0)
    cb = boundary.find_common_boundary(a, b)
    assert (cb.edge_a, cb.edge_b) == ((0, 1), (0, 0))
    with pytest.raises(InputError, match=r"Flat and Turned are not G1 along their common "
                                         r"boundary: normals differ by 30 degrees at \(1, "):
        boundary.check_g1(a, b, cb, 1.0)
    join = boundary.measure_join(a, b, cb, samples=250)
    np.testing.assert_allclose(join.crease_deg, 30.0, rtol=0, atol=1e-10)
    assert join.max_gap < 1e-14


@pytest.mark.parametrize("angle", [30.0, 120.0, 150.0])
@pytest.mark.parametrize("flip", [False, True])
def test_the_crease_is_the_fold_whatever_the_orientation_and_the_same_as_painted(angle, flip):
    """The turned plane folded by `angle` (beyond 90: back over the flat one); flipped: its v
    reversed, so its normal points the other way. The crease is the fold either way, and
    the method figures (measure_join) and the painted oi_crease_deg agree."""
    from offset_inspector.core.inspection import diagnostics
    a, b = kinked_pair(angle)
    if flip:
        (v0, v1) = b.domain[1]
        b = BSplineSurface(b.degree, (b.knots[0], (v0 + v1) - b.knots[1][::-1]),
                           b.points[:, ::-1], name="Turned")
    cb = boundary.find_common_boundary(a, b)
    join = boundary.measure_join(a, b, cb, samples=50)
    np.testing.assert_allclose(join.crease_deg, angle, rtol=0, atol=1e-9)
    inspection = diagnostics.inspection_mesh([a, b])
    painted = diagnostics.inspect("CREASE", inspection)["oi_crease_deg"]
    assert painted.max() == pytest.approx(angle, abs=1e-9)


def test_a_lifted_edge_has_exactly_its_gap():
    a, b = kinked_pair(20.0)
    cb = boundary.find_common_boundary(a, b)
    lifted_a, lifted_b = kinked_pair(20.0, lift=1e-3)
    join = boundary.measure_join(lifted_a, lifted_b, cb)
    np.testing.assert_allclose(join.gap, 1e-3, rtol=1e-9, atol=0)
    assert join.max_gap == pytest.approx(1e-3, rel=1e-9)
    np.testing.assert_allclose(join.crease_deg, 20.0, rtol=0, atol=1e-10)


def test_opposite_orientations_are_refused_with_a_hint():
    a, b = kinked_pair(0.0)
    ku, kv = b.knots
    mirrored = BSplineSurface(b.degree, (ku, 1.0 - kv[::-1]), b.points[:, ::-1], name="Mirrored")
    cb = boundary.find_common_boundary(a, mirrored)
    assert cb.reversed
    with pytest.raises(InputError, match="normals differ by 180 degrees.*opposite sides"):
        boundary.check_g1(a, mirrored, cb, 1.0)


@pytest.mark.parametrize("angle", [30.0, 121.0, 150.0])
def test_a_real_crease_is_refused_as_a_crease_not_an_orientation(angle):
    """Issue 16: a 121 degree fold between consistently oriented planes has normals 121 degrees
    apart (beyond 90), and check_g1 told the user to reverse one surface's orientation, which
    leaves a 59 degree crease. A real crease is named as such, with its angle; only a join
    whose consistently oriented normals agree is an orientation to reverse."""
    a, b = kinked_pair(angle)
    cb = boundary.find_common_boundary(a, b)
    with pytest.raises(InputError) as refused:
        boundary.check_g1(a, b, cb, 1.0)
    message = str(refused.value)
    assert f"a crease of {angle:.4g} degrees" in message and "G1" in message
    assert "reverse" not in message
    (v0, v1), (ku, kv) = b.domain[1], b.knots
    flipped = BSplineSurface(b.degree, (ku, (v0 + v1) - kv[::-1]), b.points[:, ::-1],
                             name="Turned")
    cb = boundary.find_common_boundary(a, flipped)
    with pytest.raises(InputError) as refused:
        boundary.check_g1(a, flipped, cb, 1.0)
    if angle < 90:  # reversed, its normals are 180 - angle apart: still a crease of `angle`
        assert f"still meet at a crease of {angle:.4g} degrees" in str(refused.value)
    else:  # reversed, its normals are 180 - angle < 90 apart: a crease, no orientation hint
        assert "reverse" not in str(refused.value)


def test_a_random_surface_far_away_is_refused():
    rng = np.random.default_rng(7)
    a = random_surface(rng, (3, 3), False)
    b = BSplineSurface((3, 3), a.knots, a.points + 100.0, name="Far")
    with pytest.raises(InputError, match="do not touch"):
        boundary.find_common_boundary(a, b)


def test_measure_join_follows_results_onto_other_domains_and_counts_both_sides():
    a, b = kinked_pair(10.0)
    cb = boundary.find_common_boundary(a, b)
    # a result on another domain along the edge: the matching is rescaled onto it
    ku, kv = b.knots
    rescaled = BSplineSurface(b.degree, (ku, 3.0 * kv), b.points, name="Rescaled")
    join = boundary.measure_join(a, rescaled, cb)
    assert join.max_gap < 1e-14
    np.testing.assert_allclose(join.params_b[:, 1], 3.0 * join.params_a[:, 1], rtol=0, atol=1e-12)
    # b's edge longer than a's by 0.5 at one end: only b -> a sees the gap
    longer = BSplineSurface(b.degree, b.knots, b.points * [1.0, 1.25, 1.0], name="Longer")
    join = boundary.measure_join(a, longer, cb)
    assert join.gap.max() < 1e-12
    assert join.max_gap == pytest.approx(0.5, rel=1e-9)


def test_a_closed_boundary_running_the_other_way():
    body, shoulder = models.bottle()
    flipped = reverse_both(shoulder, "Flipped")  # the seam stays at v = 0 = 1
    cb = boundary.find_common_boundary(body, flipped)
    assert (cb.edge_a, cb.edge_b, cb.reversed) == ((0, 1), (0, 1), True)
    np.testing.assert_allclose(cb.samples_b, 1.0 - cb.samples_a, rtol=0, atol=1e-9)
    assert boundary.check_g1(body, flipped, cb, 1e-6) < 1e-9
    join = boundary.measure_join(body, flipped, cb)
    assert join.max_gap < 1e-12 * boundary.model_size(body, flipped)


def test_closed_boundaries_with_their_seams_apart_are_refused():
    body, shoulder = models.bottle()
    distinct = shoulder.points[:, :models.SECTION_POINTS]
    rolled = np.roll(distinct, 2, axis=1)  # the same closed surface, its seam turned by 1/4
    points = np.concatenate([rolled, rolled[:, :3]], axis=1)
    turned = BSplineSurface(shoulder.degree, shoulder.knots, points, name="Turned")
    np.testing.assert_allclose(turned.evaluate([0.3], [0.25]), shoulder.evaluate([0.3], [0.0]),
                               rtol=0, atol=1e-12)
    with pytest.raises(InputError, match="Body u=1 and Turned u=0 coincide as point sets but "
                                         "their end points differ"):
        boundary.find_common_boundary(body, turned)


def test_g1_joins_of_the_teapot_are_every_pair_check_g1_accepts():
    """g1_joins (the batch's choice of pairs for the pair method) against the search over all
    pairs: the same pairs, and every common boundary counted."""
    patches = bpt.read(TEAPOT)
    joins, found = boundary.g1_joins(patches, 1.0)
    every, accepted = 0, []
    for i in range(len(patches)):
        for j in range(i + 1, len(patches)):
            try:
                common = boundary.common_boundary_or_none(patches[i], patches[j])
            except InputError:
                continue
            if common is None:
                continue
            every += 1
            try:
                boundary.check_g1(patches[i], patches[j], common, 1.0)
            except InputError:
                continue
            accepted.append((i, j))
    assert [(i, j) for i, j, _ in joins] == accepted and found == every
    assert accepted  # the teapot's patches join smoothly


@settings(max_examples=15)
@given(st.integers(0, 2 ** 32 - 1), st.sampled_from([0.4, 0.7]),
       st.floats(5.0, 150.0))
def test_g1_joins_finds_a_split_surface_and_not_a_crease(seed, knot, angle):
    """A bicubic surface cut at an interior knot joins C1, so G1; a kinked pair of planes meets
    at a crease of `angle` degrees: a common boundary, no G1 join."""
    left, right = split_at_knot(bicubic(np.random.default_rng(seed)), knot)
    flat, turned = kinked_pair(angle)
    turned = BSplineSurface(turned.degree, turned.knots, turned.points + [0, 0, 50.0],
                            name="Turned")  # far from the split pieces
    flat = BSplineSurface(flat.degree, flat.knots, flat.points + [0, 0, 50.0], name="Flat")
    joins, found = boundary.g1_joins([flat, left, turned, right], 1.0)
    assert [(i, j) for i, j, _ in joins] == [(1, 3)] and found == 2
