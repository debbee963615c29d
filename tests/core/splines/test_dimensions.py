"""Splines of any dimension k: one evaluator for points (..., k), so a k-D spline is its
components side by side (each a 1-D spline with the same weights), a spline of k < 3 is the 3-D
surface of its points padded with zeros, and its derivatives match finite differences; the
geometric figures (normals, curvatures) exist in 3-D only and say so."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.splines import differential, knot_ops
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface, TensorSpline

from ... import support

seeds = st.integers(0, 2**32 - 1)
dims = st.integers(1, 4)
ORDER = 2


def random_tensor(seed, dim, rational):
    rng = np.random.default_rng(seed)
    return support.random_surface(rng, rng.integers(1, 5, size=2), rational, extra=4, dim=dim)


def random_curve(seed, dim, rational):
    rng = np.random.default_rng(seed)
    return support.random_curve(rng, int(rng.integers(1, 6)), rational, dim=dim)


def parameters(seed, count=25):
    rng = np.random.default_rng(seed)
    return np.r_[0.0, 1.0, rng.uniform(0, 1, count)], np.r_[1.0, 0.0, rng.uniform(0, 1, count)]


def with_points(spline, points):
    """The spline with other points (same degree, knots, weights): BSplineSurface for 3-D."""
    if isinstance(spline, BSplineCurve):
        return BSplineCurve(spline.degree, spline.knots, points, spline.weights)
    kind = BSplineSurface if points.shape[-1] == 3 else TensorSpline
    return kind(spline.degree, spline.knots, points, spline.weights)


def all_derivatives(spline, u, v, grid=False):
    if isinstance(spline, BSplineCurve):
        return spline.derivatives(u, ORDER)
    return spline.derivatives(u, v, ORDER, grid)


def scale_of(values):
    return 1e-12 * (1.0 + np.abs(values).max())


@given(seeds, dims, st.booleans(), st.booleans(), st.booleans())
def test_a_k_d_spline_is_its_components_evaluated_separately(seed, dim, rational, curve, grid):
    spline = (random_curve if curve else random_tensor)(seed, dim, rational)
    u, v = parameters(seed)
    whole = all_derivatives(spline, u, v, grid)
    assert whole.shape[-1] == dim == spline.dim
    for c in range(dim):
        part = all_derivatives(with_points(spline, spline.points[..., c:c + 1]), u, v, grid)
        assert np.allclose(part[..., 0], whole[..., c], rtol=0, atol=scale_of(whole))


@given(seeds, dims, st.booleans(), st.booleans())
def test_a_k_d_spline_is_the_3_d_spline_of_its_points_padded_with_zeros(seed, dim, rational,
                                                                        curve):
    """k < 3: padded to 3-D with zeros, the first k coordinates are the k-D spline's and the
    rest are exactly 0; k = 4: its first three coordinates are the 3-D spline of theirs."""
    spline = (random_curve if curve else random_tensor)(seed, dim, rational)
    u, v = parameters(seed)
    whole = all_derivatives(spline, u, v)
    points = spline.points[..., :3]
    points = np.concatenate([points, np.zeros(points.shape[:-1] + (3 - points.shape[-1],))], -1)
    solid = with_points(spline, points)
    assert isinstance(solid, BSplineCurve if curve else BSplineSurface)
    in_3d = all_derivatives(solid, u, v)
    shared = min(dim, 3)
    assert np.allclose(in_3d[..., :shared], whole[..., :shared], rtol=0, atol=scale_of(whole))
    assert np.all(in_3d[..., shared:] == 0.0)


@given(seeds, dims, st.booleans())
def test_k_d_derivatives_match_finite_differences(seed, dim, rational):
    """Central differences of the value and of the first derivatives, at parameters away from
    the knots (where a derivative may jump)."""
    spline = random_tensor(seed, dim, rational)
    rng = np.random.default_rng(seed + 1)
    u, v = rng.uniform(0.02, 0.98, (2, 40))
    keep = ((np.min(np.abs(u[:, None] - np.unique(spline.knots[0])), 1) > 2e-3)
            & (np.min(np.abs(v[:, None] - np.unique(spline.knots[1])), 1) > 2e-3))
    support.assert_derivatives_match_finite_differences(spline, u[keep], v[keep])


@given(seeds, dims, st.booleans())
def test_knot_operations_keep_a_k_d_spline_and_its_type(seed, dim, rational):
    spline = random_tensor(seed, dim, rational)
    u, v = parameters(seed)
    for changed in (knot_ops.refine_knots(spline, [0.3, 0.3, 0.61], 1),
                    knot_ops.elevate_degree(spline, 1, 0), knot_ops.clamp(spline),
                    spline.swapped().swapped()):
        assert type(changed) is type(spline) and changed.dim == dim
        assert (changed.weights is None) == (spline.weights is None)
        assert np.allclose(changed.evaluate(u, v), spline.evaluate(u, v), rtol=0,
                           atol=1e-11 * (1 + np.abs(spline.points).max()))


@pytest.mark.parametrize("dim", [1, 2, 4])
def test_normals_and_curvatures_need_3_d_points(dim):
    spline = random_tensor(7, dim, True)
    with pytest.raises(InputError, match=f"normals need 3-D points.*{dim}-D"):
        spline.normals([0.5], [0.5])
    ders = spline.derivatives([0.5], [0.5], 2)
    for figure in (differential.unit_normals, differential.curvatures,
                   differential.normal_derivatives):
        with pytest.raises(ValueError, match=f"3-D, got {dim}-D"):
            figure(ders)


def test_a_surface_is_3_d_and_a_tensor_spline_any_k():
    knots = ([0, 0, 1, 1], [0, 0, 1, 1])
    with pytest.raises(InputError, match="grid of 3D points"):
        BSplineSurface((1, 1), knots, np.zeros((2, 2, 2)))
    with pytest.raises(InputError, match="k >= 1"):
        TensorSpline((1, 1), knots, np.zeros((2, 2, 0)))
    with pytest.raises(InputError, match="points of equal dimension"):
        BSplineCurve(1, knots[0], np.zeros((2, 0)))
    assert TensorSpline((1, 1), knots, np.zeros((2, 2, 5))).dim == 5


@given(seeds, dims, st.booleans())
def test_a_homogeneous_net_evaluates_to_the_rational_spline(seed, dim, curve):
    """knot_ops.polynomial_spline(as_net(S)) is S's homogeneous spline (w P, w): its first k
    coordinates over its last are S (NURBS Book Eq. 4.2)."""
    spline = (random_curve if curve else random_tensor)(seed, dim, True)
    u, v = parameters(seed)
    homogeneous = knot_ops.polynomial_spline(knot_ops.as_net(spline))
    assert homogeneous.weights is None and homogeneous.dim == dim + 1
    values = homogeneous.evaluate(u) if curve else homogeneous.evaluate(u, v)
    expected = spline.evaluate(u) if curve else spline.evaluate(u, v)
    assert np.allclose(values[..., :dim] / values[..., dim:], expected, rtol=0,
                       atol=1e-11 * (1 + np.abs(spline.points).max()))
