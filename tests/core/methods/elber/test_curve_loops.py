"""Loop trimming of planar offset curves (Elber & Cohen Sec. 4): local loops from the negative
regions of tau = T . T_d, global loops from the self-intersections of monotone pieces.

The offset approximations here do not come from core/methods/elber/elber.py: they interpolate the
exact
offset C + d N_o (N_o = B_o x T, Eq. 2) at the Greville points of a fine refinement of the
base curve's knots, so they share its parameter and are accurate to ~1e-7.
"""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.methods.elber import curve_loops
from offset_inspector.core.models import primitives
from offset_inspector.core.splines import basis, knot_ops
from offset_inspector.core.splines.bspline import BSplineCurve
from offset_inspector.core.errors import InputError


# ---------------------------------------------------------------- exact offsets and checks

def exact_offset(base, d, t):
    """C(t) + d N_o(t) with N_o = (-y', x') / |C'| (B_o = +z, Eq. 2 / Eq. 11)."""
    ders = base.derivatives(t, 1)
    tangent = ders[1][:, :2]
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], 1) / np.linalg.norm(tangent, axis=1)[:, None]
    return ders[0][:, :2] + d * normal


def interpolated_offset(base, d, per_span=48):
    """The cubic interpolating the exact offset at the Greville points of base's knots refined
    per_span times per span (same parameter as base)."""
    a, b = base.domain
    breaks = np.unique(np.clip(base.knots, a, b))
    steps = np.arange(1, per_span) / per_span
    new = (breaks[:-1, None] + steps[None] * np.diff(breaks)[:, None]).ravel()
    fine = knot_ops.refine_knots(BSplineCurve(base.degree, base.knots, base.points), new)
    nodes = basis.greville(fine.knots, fine.degree)
    matrix = basis.basis_matrix(fine.knots, fine.degree, nodes)[0]
    points = np.linalg.solve(matrix, exact_offset(base, d, nodes))
    return BSplineCurve(fine.degree, fine.knots, points, name="approx")


def nearest_distances(points, cloud):
    """Distance from each point to its nearest point of the cloud (chunked brute force)."""
    out = [np.linalg.norm(block[:, None] - cloud[None], axis=2).min(axis=1)
           for block in np.array_split(points, max(1, len(points) // 100))]
    return np.concatenate(out)


def dense_clearance(base, d, points, coarse=2500, fine=40):
    """min_s |P - C(s)| - |d|: the nearest of `coarse` samples of the base curve, then
    `fine` samples on the two coarse steps around it."""
    a, b = base.domain
    t = np.linspace(a, b, coarse)
    curve = base.evaluate(t)[:, :2]
    best = np.concatenate([np.linalg.norm(block[:, None] - curve[None], axis=2).argmin(axis=1)
                           for block in np.array_split(points, max(1, len(points) // 100))])
    step = (b - a) / (coarse - 1)
    local = np.clip(t[best][:, None] + np.linspace(-step, step, fine)[None], a, b)
    near = base.evaluate(local.ravel())[:, :2].reshape(len(points), fine, 2)
    return np.linalg.norm(near - points[:, None], axis=2).min(axis=1) - abs(d)


def piece_points(piece, count=2500):
    return piece.evaluate(np.linspace(*piece.domain, count))[:, :2]


def base_parameters(piece, count=600):
    """(chain parameters, base parameters) sampled along a trimmed piece (meta intervals)."""
    record = piece.meta["trimmed"]
    chain, based = [], []
    for (s, e), shift in zip(record["intervals"], record["shifts"]):
        t = np.linspace(s, e, max(2, int(count * (e - s) / (piece.domain[1] - piece.domain[0]))))
        chain.append(t + shift)
        based.append(t)
    return np.concatenate(chain), np.concatenate(based)


def valley(width, depth):
    """A cubic with one curvature peak at the bottom of a valley (bending towards +N_o)."""
    points = [(-2, 0), (-width, 0), (0, -depth), (width, 0), (2, 0)]
    return BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], points, name="valley")


def max_curvature(curve, samples=4001):
    ders = curve.derivatives(np.linspace(*curve.domain, samples), 2)
    cross = ders[1][:, 0] * ders[2][:, 1] - ders[1][:, 1] * ders[2][:, 0]
    return float((np.abs(cross) / np.linalg.norm(ders[1], axis=1) ** 3).max())


def check_trimmed(base, d, pieces, tolerance, near):
    """No trimmed point is closer than |d| - tolerance to the base curve, and every point of
    the exact offset at least |d| - tolerance away lies within `near` of a trimmed point."""
    trimmed = np.concatenate([piece_points(p) for p in pieces])
    assert dense_clearance(base, d, trimmed).min() >= -tolerance
    exact = exact_offset(base, d, np.linspace(*base.domain, 2001))
    keep = exact[dense_clearance(base, d, exact) >= -tolerance]
    assert len(keep) > 0
    assert nearest_distances(keep, trimmed).max() <= near


def check_pieces_are_approx(pieces, approx):
    """Each piece is approx on its base-parameter intervals (sub-curves by knot insertion)."""
    for piece in pieces:
        chain, based = base_parameters(piece)
        assert np.allclose(piece.evaluate(chain), approx.evaluate(based), rtol=0, atol=1e-9)


# ---------------------------------------------------------------- local loops

@settings(max_examples=5)
@given(st.floats(0.25, 0.7), st.floats(0.6, 1.6), st.floats(1.3, 3.0))
def test_curvature_peak_offset_beyond_one_over_kappa_is_trimmed(width, depth, factor):
    base = valley(width, depth)
    d = min(factor / max_curvature(base), 1.2)
    approx = interpolated_offset(base, d)
    tolerance = 1e-4
    pieces = curve_loops.trim(base, approx, d, tolerance)
    record = pieces[0].meta["trimmed"]
    assert len(record["local_loops"]) == 1  # one curvature peak, one cusp pair (Fig. 5)
    assert len(pieces) == 1 and len(record["intervals"]) == 2  # before and after, joined
    check_trimmed(base, d, pieces, tolerance, near=0.02)
    check_pieces_are_approx(pieces, approx)
    assert [hit["paper_rule_agrees"] for hit in record["intersections"]] == [True]
    end_first = pieces[0].evaluate(record["intervals"][1][0] + record["shifts"][1])
    assert np.allclose(end_first, approx.evaluate(record["intervals"][0][1]), rtol=0, atol=1e-9)


@pytest.mark.parametrize("tolerance", [1e-3, 1e-4])
def test_the_elber_method_end_to_end_trims_the_curvature_peak(tolerance):
    """The issue's check through core.offset (elber's approximation, then trim): no point
    closer than |d| - tolerance, no valid part of the exact offset missed."""
    from offset_inspector.core import offset

    base = valley(0.4, 1.2)
    d = 2.0 / max_curvature(base)
    pieces = offset.offset([base], "elber", d, tolerance)
    assert len(pieces) == 1 and len(pieces[0].meta["trimmed"]["local_loops"]) == 1
    check_trimmed(base, d, pieces, tolerance, near=0.02)


def test_tau_regions_match_dense_sampling():
    base = valley(0.4, 1.2)
    d = 2.0 / max_curvature(base)
    approx = interpolated_offset(base, d)
    tau = curve_loops.tau_spline(base, approx)
    t = np.linspace(*base.domain, 20001)
    sampled = np.einsum("ij,ij->i", base.derivatives(t, 1)[1], approx.derivatives(t, 1)[1])
    assert np.allclose(tau.evaluate(t)[:, 0], sampled, rtol=0, atol=1e-9 * abs(sampled).max())
    regions = curve_loops.negative_regions(tau)
    inside = np.zeros(len(t), dtype=bool)
    for lo, hi in regions:
        inside |= (t >= lo) & (t <= hi)
    step = t[1] - t[0]
    near_boundary = np.zeros(len(t), dtype=bool)
    for value in np.ravel(regions):
        near_boundary |= np.abs(t - value) <= 2 * step
    assert len(regions) == 1
    assert np.array_equal(inside[~near_boundary], (sampled < 0)[~near_boundary])
    assert np.allclose(tau.evaluate(np.ravel(regions))[:, 0], 0, rtol=0,
                       atol=1e-10 * abs(sampled).max())


@settings(max_examples=25)
@given(st.integers(0, 2 ** 32 - 1))
def test_spline_roots_are_the_sign_changes(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 12))
    knots = np.r_[[0.0] * 4, np.sort(rng.uniform(0, 1, n - 4)), [1.0] * 4]
    f = BSplineCurve(3, knots, rng.normal(size=(n, 1)))
    roots = curve_loops.spline_roots(f)
    t = np.linspace(0, 1, 40001)
    values = f.evaluate(t)[:, 0]
    changes = np.flatnonzero(np.sign(values[1:]) != np.sign(values[:-1]))
    scale = np.abs(f.points).max()
    assert np.all(np.abs(f.evaluate(roots)[:, 0]) <= 1e-9 * scale)
    for index in changes:  # every sampled sign change holds a root
        assert np.any((roots >= t[index] - 1e-12) & (roots <= t[index + 1] + 1e-12))


# ---------------------------------------------------------------- global loops

def slot(half_width=0.3, depth=1.5):
    """A flat line with a narrow U-shaped slot: two close parallel walls (a global loop for
    an upward offset wider than the slot)."""
    w, h = half_width, depth
    points = [(-3, 0), (-2, 0), (-1, 0), (-w, 0), (-w, -h / 3), (-w, -2 * h / 3), (-w, -h),
              (0, -h - w), (w, -h), (w, -2 * h / 3), (w, -h / 3), (w, 0), (1, 0), (2, 0), (3, 0)]
    n = len(points)
    knots = np.r_[[0.0] * 3, np.linspace(0, 1, n - 2), [1.0] * 3]
    return BSplineCurve(3, knots, points, name="slot")


def test_a_global_loop_is_purged():
    base = slot()
    d = 0.5
    approx = interpolated_offset(base, d, per_span=24)
    tolerance = 1e-4
    pieces = curve_loops.trim(base, approx, d, tolerance)
    assert len(pieces) == 1
    record = pieces[0].meta["trimmed"]
    assert len(record["intersections"]) >= 1 and len(record["intervals"]) == 2
    (_, t1), (t2, _) = record["intervals"]
    # the purged loop holds the whole slot: the base curve dips below y = 0 only inside it
    inside = np.linspace(t1, t2, 200)
    outside = np.r_[np.linspace(0, t1, 200), np.linspace(t2, 1, 200)]
    assert base.evaluate(inside)[:, 1].min() < -1.5
    assert base.evaluate(outside)[:, 1].min() > -0.5
    # the loop's sign in the paper (Fig. 8): T(t1) . N_o(t2) < 0, the loop is purged
    assert any(hit["paper_sign"] < 0 and hit["loop_purged"] for hit in record["intersections"])
    assert all(hit["paper_rule_agrees"] for hit in record["intersections"])
    check_trimmed(base, d, pieces, tolerance, near=0.02)
    check_pieces_are_approx(pieces, approx)
    assert piece_points(pieces[0])[:, 1].min() > 0.2  # nothing of the offset dips into the slot


@settings(max_examples=3)
@given(st.floats(0.15, 0.5), st.floats(0.5, 2.0), st.floats(0.05, 1.0), st.sampled_from([-1, 1]))
def test_slots_of_any_size_offset_either_way_keep_only_valid_parts(half_width, depth, d, side):
    base = slot(half_width, depth)
    approx = interpolated_offset(base, side * d, per_span=24)
    pieces = curve_loops.trim(base, approx, side * d, 1e-4)
    check_trimmed(base, side * d, pieces, 1e-4, near=0.02)
    # the paper's rule (Fig. 8): sign(d) T(t1) . N_o(t2) < 0 exactly where the loop was purged
    assert all(hit["paper_rule_agrees"] for hit in pieces[0].meta["trimmed"]["intersections"])
    check_pieces_are_approx(pieces, approx)


# ---------------------------------------------------------------- nothing to trim

@pytest.mark.parametrize("d", [0.2, -0.2])
def test_a_curve_without_loops_comes_back_unchanged(d):
    base = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [(0, 0), (1, 0.5), (2, 0.5), (3, 0)])
    approx = interpolated_offset(base, d, per_span=8)
    pieces = curve_loops.trim(base, approx, d, 1e-4)
    assert len(pieces) == 1
    assert np.array_equal(pieces[0].knots, approx.knots)
    assert np.array_equal(pieces[0].points, approx.points)
    assert pieces[0].meta["trimmed"]["intervals"] == [[0.0, 1.0]]


def test_rational_circle_offsets():
    """Inward by 0.5: no loop, unchanged. Inward by 1.5 (beyond the radius): the whole offset
    runs backwards (tau < 0 everywhere) and nothing is left."""
    base = primitives.circle(1.0)
    inner = primitives.circle(0.5)
    pieces = curve_loops.trim(base, inner, 0.5, 1e-6)
    assert len(pieces) == 1 and np.array_equal(pieces[0].points, inner.points)
    assert pieces[0].meta["trimmed"]["closed"]
    flipped = BSplineCurve(2, inner.knots, -inner.points, inner.weights)  # radius -0.5
    assert curve_loops.trim(base, flipped, 1.5, 1e-6) == []


def test_a_closed_rational_ellipse_loses_its_swallowtails_across_the_seam():
    """The ellipse (2 cos, sin) offset inwards by 0.7 > 1 / kappa_max = 0.5: swallowtails at
    both ends of the major axis, one straddling the seam t = 0 = 1; what is left is one closed
    curve joined at its two intersection points and closed at the seam."""
    circle = primitives.circle()
    ellipse = BSplineCurve(2, circle.knots, circle.points[:, :2] * [2, 1], circle.weights,
                           name="ellipse")
    approx = interpolated_offset(ellipse, 0.7, per_span=60)
    pieces = curve_loops.trim(ellipse, approx, 0.7, 1e-4)
    assert len(pieces) == 1
    record = pieces[0].meta["trimmed"]
    assert record["closed"] and len(record["intervals"]) == 2
    assert len(record["local_loops"]) == 3  # around t = 0 (both ends of the domain), t = 0.5
    start, end = pieces[0].evaluate(np.array(pieces[0].domain))
    assert np.allclose(start, end, rtol=0, atol=1e-12)
    check_trimmed(ellipse, 0.7, pieces, 1e-4, near=0.02)
    assert all(hit["paper_rule_agrees"] for hit in record["intersections"])
    check_pieces_are_approx(pieces, approx)


def test_variable_distance_uses_its_values():
    """A ramp d(t) on a straight line: no loops, the clearance test measures |d(t)|."""
    base = BSplineCurve(1, [0, 0, 1, 1], [(0, 0), (4, 0)])
    ramp = lambda t: 0.1 + 0.4 * t  # noqa: E731
    t = np.linspace(0, 1, 9)
    approx = BSplineCurve(1, np.r_[0, t, 1], np.stack([4 * t, ramp(t)], 1))
    pieces = curve_loops.trim(base, approx, ramp, 1e-6)
    assert len(pieces) == 1 and np.array_equal(pieces[0].points, approx.points)
    # with a constant 0.5 the same curve comes closer than the distance everywhere: purged
    assert curve_loops.trim(base, approx, 0.5, 1e-6) == []


# ---------------------------------------------------------------- planes

def rotation(alpha, beta):
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, cb, -sb], [0, sb, cb]])
    return rx @ rz


@settings(max_examples=4)
@given(st.floats(-3, 3), st.floats(-1.2, 1.2))
def test_any_plane_trims_like_the_xy_plane(alpha, beta):
    base = valley(0.4, 1.2)
    d = 2.0 / max_curvature(base)
    approx = interpolated_offset(base, d)
    flat = curve_loops.trim(base, approx, d, 1e-4)
    matrix, shift = rotation(alpha, beta), np.array([1.0, -2.0, 3.0])

    def lift(curve):
        points = np.c_[curve.points, np.zeros(curve.count)] @ matrix.T + shift
        return BSplineCurve(curve.degree, curve.knots, points, name=curve.name)

    planar, normal = curve_loops.is_planar(lift(base))
    assert planar and np.allclose(normal, matrix[:, 2], rtol=0, atol=1e-12)
    lifted = curve_loops.trim(lift(base), lift(approx), d, 1e-4)
    assert len(lifted) == len(flat)
    for a, b in zip(flat, lifted):
        assert np.allclose(a.meta["trimmed"]["intervals"], b.meta["trimmed"]["intervals"],
                           rtol=0, atol=1e-9)
        assert np.allclose(lift(a).points, b.points, rtol=0, atol=1e-9)


def test_planarity_check_and_refusal():
    planar, normal = curve_loops.is_planar(valley(0.4, 1.0))
    assert planar and np.array_equal(normal, [0, 0, 1])
    line = BSplineCurve(1, [0, 0, 1, 1], [(0, 0, 0), (1, 1, 0)])
    assert curve_loops.is_planar(line) == (True, pytest.approx(np.array([0, 0, 1.0])))
    twisted = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1],
                           [(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 0.01)], name="twisted")
    assert not curve_loops.is_planar(twisted)[0]
    assert curve_loops.is_planar(twisted, tol=0.01)[0]
    message = curve_loops.not_planar_message(twisted)
    assert message.startswith("twisted: the curve is not planar")
    with pytest.raises(InputError, match="twisted: the curve is not planar"):
        curve_loops.trim(twisted, twisted, 0.1)
