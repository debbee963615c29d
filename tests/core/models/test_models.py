"""The embedded models: the G1 (not C1) bottle and the exact NURBS torus."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.models import models
from offset_inspector.core.splines import differential

V = np.linspace(0.0, 1.0, 97)


@pytest.fixture(scope="module")
def bottle():
    return models.bottle()


def boundary_derivatives(bottle):
    body, shoulder = bottle
    ones, zeros = np.ones_like(V), np.zeros_like(V)
    return body.derivatives(ones, V, 2), shoulder.derivatives(zeros, V, 2)


def angle_between(a, b):
    """Angle of unit vectors by atan2(|a x b|, a . b): accurate near 0, unlike arccos."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.einsum("...i,...i", a, b))


def test_bottle_is_two_bicubic_surfaces(bottle):
    assert [s.name for s in bottle] == ["Body", "Shoulder"]
    assert all(s.degree == (3, 3) and not s.rational for s in bottle)


def test_common_boundary_coincides_exactly(bottle):
    body, shoulder = bottle
    np.testing.assert_array_equal(body.points[-1], shoulder.points[0])
    np.testing.assert_array_equal(body.knots[1], shoulder.knots[1])
    db, ds = boundary_derivatives(bottle)
    np.testing.assert_allclose(db[0, 0], ds[0, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(db[0, 0][:, 2], 50.0, rtol=0, atol=1e-12)


def test_normals_agree_along_the_boundary_g1(bottle):
    db, ds = boundary_derivatives(bottle)
    nb, bad_b = differential.unit_normals(db)
    ns, bad_s = differential.unit_normals(ds)
    assert not bad_b.any() and not bad_s.any()
    assert angle_between(nb, ns).max() < 1e-9


def test_cross_boundary_derivatives_are_parallel_but_not_equal_not_c1(bottle):
    db, ds = boundary_derivatives(bottle)
    su_body, su_shoulder = db[1, 0], ds[1, 0]
    ratio = np.linalg.norm(su_shoulder, axis=1) / np.linalg.norm(su_body, axis=1)
    np.testing.assert_allclose(ratio, models.SHOULDER_TANGENT_RATIO, rtol=1e-12)
    assert angle_between(su_body / np.linalg.norm(su_body, axis=1)[:, None],
                         su_shoulder / np.linalg.norm(su_shoulder, axis=1)[:, None]).max() < 1e-9
    assert np.linalg.norm(su_shoulder - su_body, axis=1).min() > 0.1 * np.linalg.norm(
        su_body, axis=1).max()


def test_bottle_is_about_80_tall_and_closed_at_the_bottom(bottle):
    u = np.linspace(0.0, 1.0, 101)
    points = np.concatenate([s.evaluate(u, V, grid=True).reshape(-1, 3) for s in bottle])
    assert points[:, 2].min() == pytest.approx(0.0, abs=1e-12)
    assert points[:, 2].max() == pytest.approx(80.0, abs=1e-9)
    np.testing.assert_allclose(bottle[0].evaluate(np.zeros_like(V), V), 0.0, atol=1e-12)
    radius = np.hypot(points[:, 0], points[:, 1])
    assert 14.0 < radius.max() < 17.0


@given(st.floats(0.05, 0.95), st.floats(0.0, 1.0))
def test_bottle_normals_point_outwards(u, v):
    for surface in models.bottle():
        ders = surface.derivatives([u], [v], 1)
        normal, _ = differential.unit_normals(ders)
        radial = ders[0, 0][0] * (1.0, 1.0, 0.0)
        assert normal[0] @ radial > 0.0


def test_bottle_is_closed_around(bottle):
    for surface in bottle:
        u = np.linspace(0.0, 1.0, 31)
        start = surface.derivatives(u, np.zeros_like(u), 2)
        end = surface.derivatives(u, np.ones_like(u), 2)
        scale = np.abs(start[0, 0]).max()
        for k, ell in ((0, 0), (0, 1), (0, 2), (1, 0)):  # periodic in v: C2 across the seam
            np.testing.assert_allclose(start[k, ell], end[k, ell], rtol=0, atol=1e-10 * scale)


def test_section_stays_close_to_a_circle(bottle):
    points = bottle[0].evaluate(np.full_like(V, 0.5), V)
    radius = np.hypot(points[:, 0], points[:, 1])
    assert np.ptp(radius) < 2e-3 * radius.mean()
