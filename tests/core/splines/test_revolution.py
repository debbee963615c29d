"""Circles and surfaces of revolution as rational B-splines (core.splines.revolution, NURBS
Book A7.1 and A8.1): the geometric truths of each, on dense samples and for any axis, radius
and angle (hypothesis): arcs on their circle, the angle <-> parameter map exact and its own
inverse, a revolved curve the curve turned by the angle (Rodrigues' rotation), spheres,
cylinders, cones and tori at their exact distances, the sphere's Gaussian curvature 1 / r^2
(core.splines.differential), and the normals S_u x S_v pointing away from the axis."""
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.splines import revolution
from offset_inspector.core.splines.bspline import BSplineCurve
from offset_inspector.core.splines.differential import curvatures

DENSE = 61  # samples a side

finite = st.floats(-10.0, 10.0, allow_nan=False)
vectors = st.tuples(finite, finite, finite).filter(lambda v: np.linalg.norm(v) > 0.1)
radii = st.floats(0.05, 20.0)
starts = st.floats(-7.0, 7.0)
sweeps = st.floats(0.05, 2 * np.pi)


def frame(axis, reference):
    """(x, y, z) as revolution's placements make them (tests build their own: Gram-Schmidt)."""
    z = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.asarray(reference, float) - np.dot(reference, z) * z
    x /= np.linalg.norm(x)
    return x, np.cross(z, x), z


def references(axis):
    """A reference direction not parallel to the axis."""
    z = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.eye(3)[int(np.argmin(np.abs(z)))]


def grid(surface, count=DENSE):
    (u0, u1), (v0, v1) = surface.domain
    u, v = np.meshgrid(np.linspace(u0, u1, count), np.linspace(v0, v1, count), indexing="ij")
    return u.ravel(), v.ravel()


def rotation(axis, angles):
    """Rotation matrices about the unit axis (Rodrigues' formula), one per angle."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = np.asarray(angles)[:, None, None]
    return np.eye(3) + np.sin(a) * cross + (1 - np.cos(a)) * cross @ cross


def test_a7_1_piece_counts_and_refused_sweeps():
    assert [revolution.arc_pieces(s) for s in (0.3, np.pi / 2, 2.0, np.pi, 4.0, 5.0,
                                               2 * np.pi)] == [1, 1, 2, 2, 3, 4, 4]
    for bad in (0.0, -1.0, 7.0):
        with pytest.raises(InputError, match="sweep"):
            revolution.arc_pieces(bad)


@given(st.tuples(finite, finite, finite), vectors, radii, starts, sweeps)
def test_an_arc_lies_on_its_circle_and_its_angle_map_is_exact(centre, normal, radius, start,
                                                              sweep):
    x, y, _ = frame(normal, references(normal))
    arc = revolution.arc(centre, x, y, radius, start, sweep)
    assert arc.domain == pytest.approx((start, start + sweep), abs=1e-15 * (1 + abs(start)))
    size = radius + np.linalg.norm(centre)
    angles = np.linspace(start, start + sweep, 401)
    exact = centre + radius * (np.cos(angles)[:, None] * x + np.sin(angles)[:, None] * y)
    points = arc.evaluate(revolution.angle_parameter(angles, start, sweep))
    assert np.abs(points - exact).max() <= 1e-13 * size
    # the inverse map: back to the angles; monotone increasing
    t = np.linspace(*arc.domain, 401)
    back = revolution.parameter_angle(t, start, sweep)
    assert np.abs(revolution.angle_parameter(back, start, sweep) - t).max() <= 1e-13 * (
        1 + abs(start) + sweep)
    assert np.all(np.diff(back) > 0) and np.all(np.diff(revolution.angle_parameter(
        angles, start, sweep)) > 0)
    # the rate is the map's derivative (central differences; O(step) at the joins, where the
    # second derivative jumps)
    step = 1e-6 * sweep
    inner = angles[1:-1]
    rate = (revolution.angle_parameter(inner + step, start, sweep)
            - revolution.angle_parameter(inner - step, start, sweep)) / (2 * step)
    assert np.allclose(revolution.angle_parameter_rate(inner, start, sweep), rate, rtol=1e-5)


@given(vectors, st.tuples(finite, finite, finite), sweeps, starts,
       st.lists(st.tuples(finite, finite, finite), min_size=4, max_size=7),
       st.floats(0.3, 3.0))
def test_a_revolved_curve_is_the_curve_turned_by_the_angle(axis, point, sweep, start, net,
                                                           weight):
    """A8.1 on a rational cubic generatrix: S(u, v) is C(v) turned about the axis by the angle
    parameter_angle(u), for every v (the generatrix itself at the angle 0)."""
    net = np.array(net)
    count = len(net)
    knots = np.r_[[0.0] * 4, np.linspace(0, 1, count - 2)[1:-1], [1.0] * 4]
    weights = np.ones(count)
    weights[1] = weight
    generatrix = BSplineCurve(3, knots, net, weights)
    surface = revolution.revolve(generatrix, point, axis, sweep, start)
    u, v = grid(surface, 25)
    angles = revolution.parameter_angle(u, start, sweep)
    curve = generatrix.evaluate(v)
    turned = np.einsum("mij,mj->mi", rotation(axis, angles), curve - point) + point
    size = np.abs(net).max() + np.linalg.norm(point)
    assert np.abs(surface.evaluate(u, v) - turned).max() <= 1e-12 * size


@given(st.tuples(finite, finite, finite), vectors, radii, starts, sweeps,
       st.floats(-np.pi / 2, np.pi / 2), st.floats(0.05, 1.0))
def test_a_sphere_is_at_its_radius_with_curvature_one_over_r_squared(centre, axis, radius,
                                                                     start, sweep, low, span):
    high = min(low + span * np.pi, np.pi / 2)
    if high - low < 0.05:
        low = high - 0.05
    sphere = revolution.sphere(centre, axis, references(axis), radius, (start, start + sweep),
                               (low, high))
    size = radius + np.linalg.norm(centre)
    u, v = grid(sphere)
    points = sphere.evaluate(u, v)
    assert np.abs(np.linalg.norm(points - centre, axis=1) - radius).max() <= 1e-12 * size
    # the ISO 10303-42 parameterisation through the angle maps
    x, y, z = frame(axis, references(axis))
    a = revolution.parameter_angle(u, start, sweep)
    b = revolution.parameter_angle(v, low, high - low)
    exact = centre + radius * (np.cos(b)[:, None] * (np.cos(a)[:, None] * x
                                                    + np.sin(a)[:, None] * y)
                               + np.sin(b)[:, None] * z)
    assert np.abs(points - exact).max() <= 1e-12 * size
    # away from the poles: K = 1 / r^2, H = -1 / r (the normal points outwards), umbilic
    regular = np.abs(b) < np.pi / 2 - 0.05
    ders = sphere.derivatives(u[regular], v[regular], 2)
    normals, degenerate, _ = sphere.normals(u[regular], v[regular], ders=ders)
    assert not degenerate.any()
    gauss, mean, kmin, kmax = curvatures(ders, normals)
    # (second derivatives of points at |centre| >> radius lose digits: 1e-7)
    assert np.allclose(gauss * radius ** 2, 1.0, rtol=0, atol=1e-7)
    assert np.allclose(mean * radius, -1.0, rtol=0, atol=1e-7)
    assert np.allclose(kmin, kmax, rtol=0, atol=1e-6 / radius)
    outward = (points[regular] - centre) / radius
    assert np.allclose(normals, outward, atol=1e-9)


@given(st.tuples(finite, finite, finite), vectors, radii, st.floats(0.1, 0.9), starts, sweeps,
       starts, sweeps)
def test_a_torus_is_at_its_minor_radius_from_its_core_circle(centre, axis, major, ratio, start,
                                                             sweep, low, span):
    minor = ratio * major
    torus = revolution.torus(centre, axis, references(axis), major, minor,
                             (start, start + sweep), (low, low + span))
    x, y, z = frame(axis, references(axis))
    u, v = grid(torus)
    points = torus.evaluate(u, v)
    relative = points - centre
    height = relative @ z
    across = np.linalg.norm(relative - np.outer(height, z), axis=1)
    # distance from the core circle (radius major, in the plane through centre across z)
    assert np.abs(np.hypot(across - major, height) - minor).max() <= 1e-12 * (
        major + np.linalg.norm(centre))
    normals, degenerate, _ = torus.normals(u, v)
    core = centre + major * (relative - np.outer(height, z)) / across[:, None]
    assert not degenerate.any()
    assert np.allclose(normals, (points - core) / minor, atol=1e-9)


@given(st.tuples(finite, finite, finite), vectors, radii, st.floats(-1.2, 1.2), starts, sweeps,
       st.floats(-5.0, 5.0), st.floats(0.1, 5.0))
def test_cylinders_and_cones_keep_their_angle_and_height(origin, axis, radius, semi_angle,
                                                         start, sweep, low, length):
    high = low + length
    if radius + min(low, high) * np.tan(semi_angle) <= 0.01 or \
            radius + max(low, high) * np.tan(semi_angle) <= 0.01:
        semi_angle = 0.0  # a cone crossing its apex: the cylinder instead
    cone = revolution.cone(origin, axis, references(axis), radius, semi_angle,
                           (start, start + sweep), (low, high))
    cylinder = revolution.cylinder(origin, axis, references(axis), radius,
                                   (start, start + sweep), (low, high))
    x, y, z = frame(axis, references(axis))
    size = radius + np.linalg.norm(origin) + abs(low) + abs(high)
    for surface, angle in ((cone, semi_angle), (cylinder, 0.0)):
        u, v = grid(surface)
        relative = surface.evaluate(u, v) - origin
        height = relative @ z
        across = np.linalg.norm(relative - np.outer(height, z), axis=1)
        assert np.abs(height - v).max() <= 1e-12 * size  # v is the height itself
        assert np.abs(across - (radius + v * np.tan(angle))).max() <= 1e-12 * size
        # the angle round the axis is parameter_angle(u)
        a = revolution.parameter_angle(u, start, sweep)
        direction = relative - np.outer(height, z)
        assert np.allclose(np.arctan2(direction @ y, direction @ x),
                           np.arctan2(np.sin(a), np.cos(a)), atol=1e-9)
        normals, _, _ = surface.normals(u, v)
        away = direction / across[:, None]
        # S_u x S_v leans away from the axis: its component along the radial direction is cos
        assert np.allclose(np.einsum("ij,ij->i", normals, away), np.cos(angle), atol=1e-9)


def test_a_plane_patch_is_parameterised_by_the_plane_s_coordinates():
    x, y, z = frame((1.0, 2.0, 2.0), (1.0, 0.0, 0.0))
    patch = revolution.plane_patch((1.0, -2.0, 0.5), x, y, (-1.0, 3.0), (0.5, 2.0))
    assert patch.domain == ((-1.0, 3.0), (0.5, 2.0))
    u, v = grid(patch, 9)
    assert np.allclose(patch.evaluate(u, v), (1.0, -2.0, 0.5) + np.outer(u, x) + np.outer(v, y),
                       rtol=0, atol=1e-14)
    normals, _, _ = patch.normals(u, v)
    assert np.allclose(normals, z, atol=1e-15)
