"""Exact offsets of the triangles at a collapsed pole of a C1 quadratic spline (core/exact_poles):
the wedge on the pole edge (a cylinder: its normal depends on one affine parameter, offset
through Euler's substitution like the parabolic cylinder) and the triangles with a singular
corner at the pole (Algorithms 1-3 around a corner triangle whose cover holds the corner's arc
of limit normals). Every piece point is at exactly |d| from its base point along the triangle's
own normal on the side asked, every offset point is covered, no piece without area; the whole
collapsed sphere offsets on the right side."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core import exact_offset as eo
from offset_inspector.core import exact_poles as ep
from offset_inspector.core import primitives, quadratic_spline as qs
from offset_inspector.core.triangular import TriangularBezier, bernstein_values

from .test_exact_offset import assert_covers, assert_exact, lattice, size_of

# Triangles of the collapsed 4 x 4 spline (quadratic_spline.approximate, poles kept collapsed)
# of Blender 5.0's NURBS sphere (radius 2, its poles at u = u0, u1; a_u x a_v points inwards):
# cell (0, 0)'s bottom (0) and top (2) triangles touch the pole u = u0 at a corner, its left
# one (3) has its edge on it; 13 is cell (3, 0)'s right triangle, on the pole u = u1.
SPHERE_POLE_0 = [[-1.1102230246251565e-16, 2.7755575615628914e-16, -1.9999999999999987],
                 [-0.7905994943256595, -1.0803925976077267e-08, -2.024094877805133],
                 [-1.415554752752424, -1.7885221026414655e-08, -1.4017770831070737],
                 [-0.3952997471628299, -5.401962988038633e-09, -2.012047438902564],
                 [-1.057518178931161, -0.6825794239642016, -1.715726924974081],
                 [-0.5276726982643244, -0.5337173238196476, -1.8648402375946118]]
SPHERE_POLE_2 = [[0.015160228469899784, -1.365158836057435, -1.4055892990638439],
                 [0.004345564805024682, -0.7697104473501873, -2.027907100430291],
                 [-4.996003610813204e-16, -6.938893903907228e-16, -1.9999999999999984],
                 [-0.6600456493658189, -1.0674346422373324, -1.7176330362866599],
                 [0.0021727824025121745, -0.38485522367509367, -2.013953550215143],
                 [-0.5276726982643244, -0.5337173238196476, -1.8648402375946118]]
SPHERE_POLE_3 = [[-4.996003610813204e-16, -6.938893903907228e-16, -1.9999999999999984],
                 [-3.3306690738754696e-16, 0.0, -1.9999999999999953],
                 [-1.1102230246251565e-16, 2.7755575615628914e-16, -1.9999999999999987],
                 [0.0021727824025121745, -0.38485522367509367, -2.013953550215143],
                 [-0.3952997471628299, -5.401962988038633e-09, -2.012047438902564],
                 [-0.5276726982643244, -0.5337173238196476, -1.8648402375946118]]
SPHERE_POLE_13 = [[-3.469446951953614e-16, 8.012861536109737e-17, 1.999999999999998],
                  [-2.498001805406602e-16, 9.731018238778332e-17, 1.999999999999999],
                  [-1.3877787807814457e-17, 1.1102230246251565e-16, 1.9999999999999998],
                  [-0.39529974716282973, -5.401962777834821e-09, 2.0120474389025644],
                  [0.0021727824025121155, -0.38485522367509395, 2.013953550215145],
                  [-0.5276726982643244, -0.5337173238196475, 1.864840237594612]]


def assert_covers_one_parameter(patch, pieces, distance, steps=40):
    """Every a + d N of the patch (its collapsed edge's samples moved 1e-4 inwards: the normal
    there is a limit) is a point of some piece inside its trim (the inverse of the
    construction's maps, exact_poles.one_parameter_parameters)."""
    u, v = lattice(steps)
    m = eo._normal_polynomial(eo.power_coefficients(patch))(u, v)
    edge = np.linalg.norm(m, axis=1) < 1e-9 * np.linalg.norm(m, axis=1).max()
    u[edge] += 1e-4 * (1 / 3 - u[edge])
    v[edge] += 1e-4 * (1 / 3 - v[edge])
    normals, _ = patch.normals(u, v)
    exact = patch.evaluate(u, v) + distance * normals
    found = np.zeros(len(u), bool)
    for piece in pieces:
        s, t = ep.one_parameter_parameters(piece, u, v)
        close = np.linalg.norm(piece.evaluate(s, t) - exact, axis=1) < 1e-9 * size_of(patch)
        found |= piece.inside(s, t, tolerance=1e-9) & close
    assert found.all(), f"{(~found).sum()} of {len(u)} offset points not covered"


def patch_of(points, name):
    return TriangularBezier.canonical(2, points, name=name)


# ------------------------------------------------------------------ the wedge

def test_a_wedge_s_normal_is_its_pole_coordinate_times_a_linear_normal_of_r():
    """The left triangle's normal is m = w m'(s + t) (w = 1 - s - t vanishes on the pole edge),
    m' linear in r = s + t alone: checked on the triangle's own a_u x a_v, independently of
    the factorisation one_parameter_normal finds (whose profile is (1, 1) / sqrt(2))."""
    patch = patch_of(SPHERE_POLE_3, "wedge")
    a = eo.power_coefficients(patch)
    s, t = lattice(12)
    inside = s + t < 1 - 1e-9
    m = eo._normal_polynomial(a)(s[inside], t[inside]) / (1 - s - t)[inside, None]
    r = (s + t)[inside]
    fit = np.linalg.lstsq(np.column_stack([np.ones_like(r), r]), m, rcond=None)
    assert np.abs(np.column_stack([np.ones_like(r), r]) @ fit[0] - m).max() < 1e-9 * np.abs(m).max()
    alpha, beta, m0, m1, factor = ep.one_parameter_normal(a)
    np.testing.assert_allclose(np.abs([alpha, beta]), np.sqrt(0.5), atol=1e-9)
    np.testing.assert_allclose(factor, [-1, -1, 1])


@pytest.mark.parametrize("distance", [0.5, -0.5])
@pytest.mark.parametrize("points", [SPHERE_POLE_3, SPHERE_POLE_13], ids=["u0", "u1"])
def test_blender_sphere_pole_wedges_offset_exactly(points, distance):
    patch = patch_of(points, "wedge")
    pieces = eo.offset_patch(patch, distance)
    assert pieces and all(p.degree == 6 and p.meta["gauss_image"] == "arc"
                          and not p.meta.get("flags") for p in pieces)
    assert_exact(patch, pieces, distance)
    assert_covers_one_parameter(patch, pieces, distance)


def random_wedge(rng):
    """Q = P + w (A s + B t + C w) with random P, A, B, C: the pole edge w = 0 collapsed. Its
    normal is w m'(r), m'(r) = (A - B) x ((1 - 2 r) B - 2 (1 - r) C), r = s + t; drawn again
    until m' turns by 20 degrees at least over 0 <= r <= 1 and |m'| stays above 0.2 of its
    largest value (as at a pole: Blender's wedges turn by about 90 degrees. A nearly planar
    wedge's Euler parameterisation covers a tiny arc of its conic with large coefficients,
    and one with |m'| nearly 0 (a profile of tiny radius) loses digits: 4e-9 of the size)."""
    r = np.linspace(0.0, 1.0, 33)[:, None]
    while True:
        p, a, b, c = rng.normal(size=(4, 3))
        m = np.cross(a - b, (1 - 2 * r) * b - 2 * (1 - r) * c)
        size = np.linalg.norm(m, axis=1)
        if (m[0] @ m[-1] < np.cos(np.radians(20)) * size[0] * size[-1]
                and size.min() > 0.2 * size.max()):
            break
    s, t = lattice(2)
    w = 1 - s - t
    values = p + w[:, None] * (s[:, None] * a + t[:, None] * b + w[:, None] * c)
    points = np.linalg.solve(bernstein_values(2, s, t), values)
    return patch_of(points, "random wedge")


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10 ** 6), st.sampled_from([1, -1]), st.floats(0.05, 0.5))
def test_random_wedges_offset_exactly_and_completely(seed, sign, share):
    patch = random_wedge(np.random.default_rng(seed))
    distance = sign * share * size_of(patch)
    pieces = eo.offset_patch(patch, distance)
    assert pieces and all(p.meta["gauss_image"] == "arc" for p in pieces)
    assert_exact(patch, pieces, distance, steps=40)
    assert_covers_one_parameter(patch, pieces, distance, steps=30)


# ------------------------------------------------------------------ the singular corner

def test_a_corner_triangle_s_normal_vanishes_at_the_corner_only_and_blows_it_up_into_an_arc():
    """Triangle 0 touches the pole at T0 = (s, t) = (1, 0): a_u x a_v = 0 there and nowhere
    else; Q - P does not vanish along the pole's line u = u0 (it grows as its square, so m does
    not factor), and the normals' limits at T0 fill an arc (a first-order zero of m whose
    Jacobian has rank 2), which the reparameterisation (36) maps back onto T0."""
    patch = patch_of(SPHERE_POLE_0, "corner")
    a = eo.power_coefficients(patch)
    normal = eo._normal_polynomial(a)
    assert ep.singular_corner(a) == 0
    s, t = lattice(40)
    size = np.linalg.norm(normal(s, t), axis=1)
    assert np.all(size[(s < 1) | (t > 0)] > 1e-6 * size.max())
    # the pole's line u = u0 in the triangle's (s, t): T0 and (s, t) = (1, 0) + h (1, 1)
    h = np.array([0.1, 0.2, 0.4])
    along = patch.evaluate(1 + h, h) - patch.points[0]
    np.testing.assert_allclose(np.linalg.norm(along, axis=1) / h ** 2,
                               np.linalg.norm(along[0]) / h[0] ** 2, rtol=1e-9)
    arc = ep.corner_arc(a, 0, 9)
    spread = np.degrees(np.arccos(np.clip(arc @ arc[0], -1, 1))).max()
    assert 0.5 < spread < 10
    u, v = eo.reparameterisation(a, arc)
    np.testing.assert_allclose(np.column_stack([u, v]), [[1.0, 0.0]] * 9, atol=1e-9)


@pytest.mark.parametrize("distance", [0.5, -0.5])
@pytest.mark.parametrize("points", [SPHERE_POLE_0, SPHERE_POLE_2], ids=["bottom", "top"])
def test_blender_sphere_pole_corner_triangles_offset_exactly(points, distance):
    patch = patch_of(points, "corner")
    pieces = eo.offset_patch(patch, distance)
    assert pieces
    assert_exact(patch, pieces, distance, steps=40)
    assert_covers(patch, pieces, distance, steps=30)


def random_corner(rng):
    """Blender's triangle 0 with its far control points moved at random (5 % of its size),
    its corner's neighbours p_110, p_101 moved along their common direction from the pole,
    in a random frame: the corner stays singular (the gradient there of rank one)."""
    points = np.array(SPHERE_POLE_0)
    size = size_of(patch_of(points, "corner"))
    pole = points[0]
    direction = points[1] - pole
    points[1] = pole + direction * rng.uniform(0.8, 1.2)
    points[3] = pole + direction * 0.5 * rng.uniform(0.8, 1.2)
    points[[2, 4, 5]] += rng.normal(scale=0.05 * size, size=(3, 3))
    rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return patch_of((points - pole) @ rotation.T + rng.normal(size=3), "random corner")


@settings(max_examples=4, deadline=None)
@given(st.integers(0, 10 ** 6), st.sampled_from([0.5, -0.5]))
def test_random_corner_triangles_offset_exactly_and_completely(seed, distance):
    patch = random_corner(np.random.default_rng(seed))
    assert ep.singular_corner(eo.power_coefficients(patch)) == 0
    pieces = eo.offset_patch(patch, distance)
    assert_exact(patch, pieces, distance, steps=40)
    assert_covers(patch, pieces, distance, steps=30)


# ------------------------------------------------------------------ the whole collapsed sphere

def sampled_radii(pieces, steps=20):
    s, t = lattice(steps)
    return np.concatenate([np.linalg.norm(p.evaluate(s[p.inside(s, t)], t[p.inside(s, t)]),
                                          axis=1) for p in pieces])


@pytest.mark.parametrize("distance", [0.5, -0.5])
def test_the_collapsed_engine_sphere_offsets_to_radius_2_plus_d(distance):
    """primitives.sphere(2.0) (outward normals) through its collapsed 3 x 4 spline: every
    triangle's exact offset is made, and its points lie at radius 2 + d within the spline's
    own offset deviation (quadratic_spline.offset_deviations: |Q + d n_Q - (S + d n_S)| at the
    same parameters, sampled; 1.5 x for the samples between), no bulbs at the poles."""
    triangles = qs.approximate(primitives.sphere(2.0), (3, 4), distance=distance)
    deviation = max(t.meta["offset_deviation"] for t in triangles)
    for triangle in triangles:
        pieces = eo.offset_patch(triangle, distance)
        radii = sampled_radii(pieces)
        assert len(radii) and np.abs(radii - (2 + distance)).max() <= 1.5 * deviation
