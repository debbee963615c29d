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

from offset_inspector.core.methods.bastl import exact_offset as eo
from offset_inspector.core.methods.bastl.power_form import (parabolic_lines, parabolic_polynomial,
                                                            power_coefficients, reparameterisation)
from offset_inspector.core.methods.bastl.subdivision import _line_values
from offset_inspector.core.methods.bastl.normals import _normal_polynomial
from offset_inspector.core.methods.bastl import exact_poles as ep
from offset_inspector.core.methods.bastl import quadratic_spline as qs
from offset_inspector.core.models import primitives
from offset_inspector.core.splines.triangular import TriangularBezier, bernstein_values

from ....support import blender_sphere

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


# Pole corner triangles of Blender's sphere on the 10 x 24 spline its default tolerance asks
# for at d = 0.5 (quadratic_spline.approximate(sphere, tolerance, distance=0.5)): cell (0, 0)'s
# bottom triangle 0 and cell (0, 3)'s top triangle 122 at the pole u = u0, cell (9, 0)'s bottom
# triangle 36 at u = u1. A parabolic line crosses the two edges at the singular corner 1 % of
# their length from it; the strip between it and a smaller corner triangle went into slivers
# along the line with no cover of positive weights (0: 197 pieces in 19 s, all flagged).
FINE_POLE_0 = [[2.7755575615628914e-17, 1.3877787807814457e-17, -2.0000000000000013],
               [-0.2855684304482428, 2.498001805406602e-16, -2.00225342778564],
               [-0.5877567752627244, 6.591949208711867e-17, -1.9114020478258935],
               [-0.14278421522412155, 1.942890293094024e-16, -2.0011267138928206],
               [-0.4368873243478215, -0.03486540421245424, -1.9568856050351073],
               [-0.28762749299939366, -0.034855834068854265, -1.9790233053133959]]
FINE_POLE_36 = [[-0.5877567752627246, 1.572150158755535e-16, 1.911402047825896],
                [-0.2855684304482433, 3.257492483768938e-16, 2.0022534277856425],
                [-1.958069123508821e-16, -2.8338266265285067e-16, 1.999999999999999],
                [-0.4368873243478217, -0.03486540421245417, 1.9568856050351076],
                [-0.14278421522412182, -3.01723805725598e-17, 2.0011267138928224],
                [-0.2876274929993937, -0.034855834068854306, 1.9790233053133959]]
FINE_POLE_122 = [[-0.2874650730950152, -0.5127172906332425, -1.9114580763273443],
                 [-0.1396514119297932, -0.24899482167923095, -2.0023007348180637],
                 [5.689893001203927e-16, 1.5265566588595902e-16, -2.0000000000000013],
                 [-0.2486717518736143, -0.36126193507594945, -1.9568770848376689],
                 [-0.06982570596489626, -0.1244974108396154, -2.001150367409032],
                 [-0.1747827298043385, -0.23109060736542925, -1.9790158341626634]]


def assert_covers_one_parameter(patch, pieces, distance, steps=40):
    """Every a + d N of the patch (its collapsed edge's samples moved 1e-4 inwards: the normal
    there is a limit) is a point of some piece inside its trim (the inverse of the
    construction's maps, exact_poles.one_parameter_parameters)."""
    u, v = lattice(steps)
    m = _normal_polynomial(power_coefficients(patch))(u, v)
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
    a = power_coefficients(patch)
    s, t = lattice(12)
    inside = s + t < 1 - 1e-9
    m = _normal_polynomial(a)(s[inside], t[inside]) / (1 - s - t)[inside, None]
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
    a = power_coefficients(patch)
    normal = _normal_polynomial(a)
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
    u, v = reparameterisation(a, arc)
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
    assert ep.singular_corner(power_coefficients(patch)) == 0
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


def assert_corner_offset(patch, distance):
    """Few pieces, no flags (no part left out), exact, and every offset point covered but the
    singular corner's own sample (its offset is the arc P + d b)."""
    corner = ep.singular_corner(power_coefficients(patch))
    assert corner is not None
    pieces = eo.offset_patch(patch, distance)
    assert 1 <= len(pieces) <= 4 and not any(p.meta.get("flags") for p in pieces)
    assert_exact(patch, pieces, distance, steps=40)
    assert_covers(patch, pieces, distance, steps=30, leave_out=[ep.CORNERS[corner]])
    return corner, pieces


@pytest.mark.parametrize("distance", [0.5, -0.5])
@pytest.mark.parametrize("points", [FINE_POLE_0, FINE_POLE_36, FINE_POLE_122],
                         ids=["0", "36", "122"])
def test_a_parabolic_line_next_to_the_corner_bounds_the_corner_triangle(points, distance):
    """A parabolic line that parts the corner from the other two: the corner triangle reaches
    it (its far edge on the line: one normal there, an angle cover, Case 2), no sliver left
    between them; the rest is Algorithm 1's."""
    patch = patch_of(points, "corner")
    a = power_coefficients(patch)
    corner = ep.singular_corner(a)
    lines = [line for line in parabolic_lines(parabolic_polynomial(a))
             if abs(_line_values(line, ep.CORNERS[corner][None])[0]) > 1e-6]
    line = ep.separating_line(lines, corner)
    small, _ = ep.corner_triangles(lines, corner, on=line)
    far = [n for n in range(3) if n != corner]
    np.testing.assert_allclose(_line_values(line, small[far]), 0, atol=1e-12)
    _, pieces = assert_corner_offset(patch, distance)
    corner_pieces = [p for p in pieces if p.meta["subpatch"] == 0]
    assert corner_pieces and all(p.meta["cover"]["kind"] == "angle" for p in corner_pieces)


@pytest.mark.parametrize("distance", [0.5, -0.5])
@pytest.mark.parametrize("surface", ["blender", "engine"])
@pytest.mark.parametrize("grid", [(6, 6), (8, 8)], ids=["6x6", "8x8"])
def test_pole_corner_triangles_of_finer_grids_offset_in_few_pieces(grid, surface, distance):
    """Blender's sphere and primitives.sphere(2.0) at 6 x 6 and 8 x 8: the four corner
    triangles of the first cell column (cells (0, 0) and (m - 1, 0), bottom and top)."""
    sphere = blender_sphere() if surface == "blender" else primitives.sphere(2.0)
    triangles = qs.approximate(sphere, grid)
    m = grid[0]
    for number in (0, 2, 4 * (m - 1), 4 * (m - 1) + 2):
        assert_corner_offset(triangles[number], distance)
