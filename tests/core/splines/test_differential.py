"""Normals and curvatures from exact derivatives, on shapes whose curvature is known."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.models import primitives
from offset_inspector.core.splines import differential
from offset_inspector.core.splines.bspline import BSplineSurface

GRID = np.linspace(0, 1, 33)


def curvature_on_grid(surface):
    normals, degenerate, ders = surface.normals(GRID, GRID, grid=True)
    return ders, normals, degenerate, differential.curvatures(ders, normals)


@pytest.mark.parametrize("radius", [0.5, 2.0, 40.0])
def test_sphere_curvature_is_one_over_r_squared(radius):
    ders, normals, degenerate, (k, h, kmin, kmax) = curvature_on_grid(primitives.sphere(radius))
    inner = slice(1, -1)  # the poles have a singular parametrisation (checked below)
    assert np.allclose(k[inner], 1 / radius ** 2, rtol=1e-10)
    assert np.allclose(h[inner], -1 / radius, rtol=1e-10)  # outward normal: the surface bends away
    assert np.allclose(kmin[inner], -1 / radius, rtol=1e-6)
    assert np.allclose(kmax[inner], -1 / radius, rtol=1e-6)
    # normals are exact everywhere, poles included (limit normal along the collapsed rows)
    assert not degenerate.any()
    assert np.allclose(normals, ders[0, 0] / radius, atol=1e-12)


def test_cylinder_principal_curvatures():
    _, normals, _, (k, h, kmin, kmax) = curvature_on_grid(primitives.cylinder(1.5, 4.0))
    assert np.allclose(k, 0, atol=1e-12)
    assert np.allclose(h, -1 / 3.0, rtol=1e-10)
    assert np.allclose(kmin, -1 / 1.5, rtol=1e-10)
    assert np.allclose(kmax, 0, atol=1e-10)


def test_torus_gaussian_curvature():
    big, small = 3.0, 1.0
    ders, normals, _, (k, h, kmin, kmax) = curvature_on_grid(primitives.torus(big, small))
    p = ders[0, 0]
    cos_phi = (np.hypot(p[..., 0], p[..., 1]) - big) / small  # angle around the tube
    expected = cos_phi / (small * (big + small * cos_phi))
    assert np.allclose(k, expected, atol=1e-12)
    # one principal curvature is the tube's: -1/small with outward normals
    assert np.allclose(np.minimum(np.abs(kmin + 1 / small), np.abs(kmax + 1 / small)), 0,
                       atol=1e-9)


def test_collapsed_edge_of_a_polynomial_patch_gets_the_limit_normal():
    # a bicubic patch whose v = 1 row is one point (like the teapot's lid top)
    pts = np.zeros((4, 4, 3))
    ang = np.linspace(0, np.pi / 2, 4)
    for i, r in enumerate([1.0, 0.7, 0.3, 0.0]):
        pts[:, i] = np.stack([r * np.cos(ang), r * np.sin(ang), 1 - r * r + 0 * ang], axis=1)
    knots = [0] * 4 + [1] * 4
    s = BSplineSurface((3, 3), (knots, knots), pts)
    normals, degenerate, ders = s.normals(GRID, GRID, grid=True)
    assert not degenerate.any()
    assert np.allclose(np.linalg.norm(normals, axis=-1), 1)
    # the limit at the collapsed row equals the normal just inside it
    near, _, _ = s.normals(GRID, np.array([1 - 1e-7]), grid=True)
    assert np.allclose(normals[:, -1], near[:, 0], atol=1e-5)


def test_a_point_surface_is_degenerate_everywhere():
    s = BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), np.ones((2, 2, 3)))
    normals, degenerate, _ = s.normals(GRID, GRID, grid=True)
    assert degenerate.all() and np.all(np.isfinite(normals))


@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.5, 5.0), st.floats(0.05, 0.45))
def test_torus_normals_point_out_of_the_tube(u, v, major, minor_fraction):
    minor = major * minor_fraction
    normals, degenerate, ders = primitives.torus(major, minor).normals([u], [v])
    point = ders[0, 0][0]
    centre = np.array([point[0], point[1], 0.0]) * major / np.hypot(point[0], point[1])
    assert not degenerate.any()
    np.testing.assert_allclose(normals[0], (point - centre) / minor, atol=1e-12)


def test_collapsed_teapot_edges_have_no_spurious_curvature():
    """The lid top's collapsed row: EG - F^2 vanishes up to rounding there; curvatures are not
    computed from it (0, left to callers that nudge) instead of a rounding artefact ~1e16."""
    from offset_inspector.core.formats import bpt
    from ...conftest import TEAPOT
    lid = bpt.read(TEAPOT)[20]
    t = np.linspace(0, 1, 21)
    normals, degenerate, ders = lid.normals(t, t, grid=True)
    k, h, kmin, kmax = differential.curvatures(ders, normals)
    assert not degenerate.any()
    assert np.all(np.abs(np.stack([k, h, kmin, kmax])) < 1e3)
