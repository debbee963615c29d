"""Rational B-spline evaluation: exact shapes, finite differences, grid = scattered, validation."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.models import primitives
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
from offset_inspector.core.errors import InputError

from ... import support


def random_surface(seed, rational=True):
    rng = np.random.default_rng(seed)
    return support.random_surface(rng, rng.integers(1, 6, size=2), rational, extra=5)


def test_circle_is_exact():
    c = primitives.circle(2.5, center=(1, -2, 3))
    t = np.linspace(0, 1, 1001)
    d = c.derivatives(t, 2)
    rel = d[0] - [1, -2, 3]
    assert np.allclose(np.linalg.norm(rel, axis=1), 2.5, atol=1e-14)
    assert np.allclose(rel[:, 2], 0)
    kappa = np.linalg.norm(np.cross(d[1], d[2]), axis=1) / np.linalg.norm(d[1], axis=1) ** 3
    assert np.allclose(kappa, 1 / 2.5, atol=1e-12)


@given(st.integers(0, 10_000))
def test_surface_derivatives_match_finite_differences(seed):
    s = random_surface(seed)
    rng = np.random.default_rng(seed + 1)
    inner_u, inner_v = np.unique(s.knots[0]), np.unique(s.knots[1])
    u, v = rng.uniform(0.02, 0.98, 30), rng.uniform(0.02, 0.98, 30)
    keep = ((np.min(np.abs(u[:, None] - inner_u), 1) > 2e-3)
            & (np.min(np.abs(v[:, None] - inner_v), 1) > 2e-3))
    support.assert_derivatives_match_finite_differences(s, u[keep], v[keep])


@given(st.integers(0, 10_000), st.booleans())
def test_grid_and_scattered_evaluation_agree(seed, rational):
    s = random_surface(seed, rational)
    rng = np.random.default_rng(seed)
    u, v = np.sort(rng.uniform(0, 1, 7)), np.sort(rng.uniform(0, 1, 5))
    u[0], v[-1] = 0.0, 1.0  # domain ends included
    grid = s.derivatives(u, v, 2, grid=True)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    scattered = s.derivatives(uu.ravel(), vv.ravel(), 2).reshape(grid.shape)
    assert np.allclose(grid, scattered, atol=1e-10 * (1 + np.abs(grid).max()))


@given(st.integers(0, 10_000))
def test_uniform_weights_do_not_change_the_surface(seed):
    s = random_surface(seed, rational=False)
    scaled = BSplineSurface(s.degree, s.knots, s.points, np.full(s.shape, 2.75))
    u = np.linspace(0, 1, 9)
    assert np.allclose(scaled.derivatives(u, u, 2, grid=True), s.derivatives(u, u, 2, grid=True),
                       atol=1e-11 * (1 + np.abs(s.points).max()))


def test_scattered_evaluation_in_chunks_matches(monkeypatch):
    from offset_inspector.core.splines import bspline
    s = random_surface(3)
    u, v = np.random.default_rng(0).uniform(0, 1, (2, 1000))
    whole = s.derivatives(u, v, 1)
    monkeypatch.setattr(bspline, "SCATTER_CHUNK", 64)
    assert np.array_equal(s.derivatives(u, v, 1), whole)


def test_torus_points_lie_on_the_torus():
    t = primitives.torus(3.0, 0.75)
    u = np.linspace(0, 1, 41)
    p = t.evaluate(u, u, grid=True)
    rho = np.hypot(p[..., 0], p[..., 1])
    assert np.allclose((rho - 3.0) ** 2 + p[..., 2] ** 2, 0.75 ** 2, atol=1e-13)


@pytest.mark.parametrize("field, change, message", [
    ("knots", lambda d: d.update(knots=([0, 0, 0.7, 0.5, 1], d["knots"][1])), "decreasing"),
    ("knots", lambda d: d.update(knots=([0, 0, 1, 1], d["knots"][1])), "expected 5"),
    ("weights", lambda d: d.update(weights=-np.ones((3, 2))), "positive"),
    ("weights", lambda d: d.update(weights=np.ones((2, 3))), "shape"),
    ("points", lambda d: d["points"].__setitem__((1, 1, 2), np.nan), "NaN"),
    ("points", lambda d: d.update(points=np.zeros((3, 2, 2))), "grid of 3D points"),
    ("degree", lambda d: d.update(degree=(0, 1)), "at least 1"),
])
def test_surface_validation_names_entity_and_field(field, change, message):
    data = dict(degree=(1, 1), knots=([0, 0, 0.5, 1, 1], [0, 0, 1, 1]),
                points=np.zeros((3, 2, 3)), weights=None)
    change(data)
    with pytest.raises(InputError, match=message) as err:
        BSplineSurface(name="lid", **data)
    assert str(err.value).startswith("lid:") and field in str(err.value)


def test_curve_validation():
    with pytest.raises(InputError, match="spout: field 'knots' has decreasing knots"):
        BSplineCurve(1, [0, 0, 1, 0.5, 1], np.zeros((3, 3)), name="spout")
    with pytest.raises(InputError, match="infinite"):
        BSplineCurve(1, [0, 0, 1, np.inf], np.zeros((2, 3)), name="spout")


def test_a_grid_too_large_for_dense_basis_matrices_is_evaluated_the_same(monkeypatch):
    """Issue 18: a 20000 x 4 net on a grid of its 20000 Greville nodes needs a 20000 x 20000
    dense basis matrix (3.2 GB); past DENSE_BASIS_BUDGET the grid is evaluated as scattered
    points instead: the same derivatives."""
    from offset_inspector.core.splines import bspline
    rng = np.random.default_rng(5)
    surface = support.random_surface(rng, (3, 2), True)
    u, v = np.linspace(0, 1, 37), np.linspace(0, 1, 23)
    dense = surface.derivatives(u, v, 2, grid=True)
    monkeypatch.setattr(bspline, "DENSE_BASIS_BUDGET", 10)

    def no_dense_matrix(*args, **kwargs):
        raise AssertionError("a dense basis matrix past the budget")
    monkeypatch.setattr(bspline.basis, "basis_matrix", no_dense_matrix)
    assert np.allclose(surface.derivatives(u, v, 2, grid=True), dense, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("scale", [1e-200, 1e-300, 1.0, 1e200, 1e300])
def test_the_bounding_box_diagonal_of_any_scale(scale):
    """Issue 18: coordinates scaled by 1e-200 read a diagonal of 0 (the squares underflow), so
    no relative rule (tolerance, absurd distance) could judge the model."""
    from offset_inspector.core.splines.bspline import bounding_box_diagonal
    curve = BSplineCurve(1, [0, 0, 1, 1], np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 12.0]]) * scale)
    assert bounding_box_diagonal(curve) == pytest.approx(13.0 * scale, rel=1e-12)


@given(st.integers(0, 2**32 - 1))
def test_a_swapped_surface_is_the_same_surface_with_the_other_normal(seed):
    rng = np.random.default_rng(seed)
    surface = support.random_surface(rng, (int(rng.integers(1, 4)), int(rng.integers(1, 4))),
                                     bool(rng.integers(2)))
    swapped = surface.swapped()
    (u0, u1), (v0, v1) = surface.domain
    u, v = rng.uniform(u0, u1, 50), rng.uniform(v0, v1, 50)
    assert np.allclose(swapped.evaluate(v, u), surface.evaluate(u, v), rtol=0, atol=1e-12)
    mine, bad, _ = surface.normals(u, v)
    theirs, bad_too, _ = swapped.normals(v, u)
    good = ~(bad | bad_too)
    assert np.allclose(theirs[good], -mine[good], atol=1e-9)
