"""Triangular Bezier patches: exact maps, derivatives, rational quotient rule, blossoming,
subdivision, degree elevation, trim, validation."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core import offset
from offset_inspector.core.splines import triangular as tri
from offset_inspector.core.errors import InputError
from offset_inspector.core.splines.triangular import TriangularBezier

from ...support import planar_cross

TOL = 1e-12


def random_uv(rng, count, margin=0.0):
    """Uniform random points of the domain triangle (u, v, w >= margin)."""
    a, b = rng.random(count), rng.random(count)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    return margin + (1 - 3 * margin) * a, margin + (1 - 3 * margin) * b


def random_patch(rng, degree, dim=3, rational=True):
    count = tri.point_count(degree)
    weights = rng.uniform(0.3, 3.0, count) if rational else None
    return TriangularBezier.canonical(degree, rng.normal(size=(count, dim)), weights)


def power_eval(power, u, v, du=0, dv=0):
    """d^(du+dv)/du^du dv^dv of sum power[a, b] u^a v^b, written out term by term."""
    out = np.zeros(u.shape + power.shape[2:])
    for a in range(power.shape[0]):
        for b in range(power.shape[1] - a):
            if a < du or b < dv:
                continue
            factor = (np.prod(np.arange(a - du + 1, a + 1)) * np.prod(np.arange(b - dv + 1, b + 1)))
            out += factor * np.multiply.outer(u ** (a - du) * v ** (b - dv), power[a, b])
    return out


def random_power(rng, degree, dim=3):
    power = rng.normal(size=(degree + 1, degree + 1, dim))
    a, b = np.indices((degree + 1, degree + 1))
    power[a + b > degree] = 0
    return power


def example2_patch():
    """Bastl et al. Example 2, a(u, v) = (u, u^2 + v, v^2), in Bernstein form by hand:
    u = u(u+v+w), v = v(u+v+w) give p200 = (1,1,0), p110 = (1/2,1/2,0), p020 = (0,1,1),
    p101 = (1/2,0,0), p011 = (0,1/2,0), p002 = 0 (check with Bastl Eq. 4)."""
    indices = [[2, 0, 0], [1, 1, 0], [0, 2, 0], [1, 0, 1], [0, 1, 1], [0, 0, 2]]
    points = [[1, 1, 0], [0.5, 0.5, 0], [0, 1, 1], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 0]]
    return TriangularBezier(2, indices, points, name="example2")


# ------------------------------------------------------------------ indices and validation

def test_canonical_order_is_designs_and_positions_invert_it():
    assert tri.canonical_indices(2).tolist() == [[2, 0, 0], [1, 1, 0], [0, 2, 0], [1, 0, 1],
                                                 [0, 1, 1], [0, 0, 2]]
    for n in range(8):
        idx = tri.canonical_indices(n)
        assert len(idx) == tri.point_count(n) == (n + 1) * (n + 2) // 2
        assert np.all(idx.sum(axis=1) == n) and np.all(idx >= 0)
        assert tri.canonical_positions(idx, n).tolist() == list(range(len(idx)))


def test_rows_in_any_order_are_stored_canonically():
    rng = np.random.default_rng(1)
    patch = random_patch(rng, 3)
    perm = rng.permutation(patch.count)
    shuffled = TriangularBezier(3, patch.indices[perm], patch.points[perm], patch.weights[perm])
    assert np.array_equal(shuffled.points, patch.points)
    assert np.array_equal(shuffled.weights, patch.weights)
    assert np.array_equal(shuffled.control_point(0, 3, 0), patch.points[3])


@pytest.mark.parametrize("change, field", [
    (dict(indices=[[2, 0, 0], [1, 1, 0], [0, 2, 0], [1, 0, 1], [0, 1, 1]]), "indices"),
    (dict(indices=[[2, 0, 0], [1, 1, 0], [0, 2, 0], [1, 0, 1], [0, 1, 1], [0, 1, 1]]), "indices"),
    (dict(indices=[[2, 0, 0], [1, 1, 0], [0, 2, 0], [1, 0, 1], [0, 1, 1], [0, 0, 3]]), "indices"),
    (dict(indices=[[2, 0, 0], [1, 1, 0], [0, 2, 0], [1, 0, 1], [0, 1, 1], [0.5, 0, 1.5]]),
     "indices"),
    (dict(indices=[[2, 0, 0], [1, 1, 0], [0, 2, 0], [1, 0, 1], [0, 1, 1], [-1, 1, 2]]), "indices"),
    (dict(points=np.zeros((5, 3))), "points"),
    (dict(points=[[0, 0, 0]] * 5 + [[0, 0]]), "points"),
    (dict(points=[[0, 0, 0]] * 5 + [[0, np.nan, 0]]), "points"),
    (dict(weights=[1, 1, 1, 1, 1, 0]), "weights"),
    (dict(weights=[1, 1, 1, 1, 1]), "weights"),
    (dict(weights=[1, 1, 1, 1, 1, np.inf]), "weights"),
    (dict(degree=2.5), "degree"),
    (dict(degree=0, indices=[[0, 0, 0]], points=[[0, 0, 0]]), "degree"),
    (dict(trim={"inequalities": [{"indices": [[1, 0, 0], [0, 1, 0]], "coeffs": [1, 1]}]}),
     "trim.inequalities[0].indices"),
    (dict(trim={"inequalities": [{"indices": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                                  "coeffs": [1, 1]}]}), "trim.inequalities[0].coeffs"),
    (dict(trim={"inequalities": [{"coeffs": [1, 1]}]}), "trim.inequalities[0]"),
])
def test_bad_input_is_refused_naming_entity_and_field(change, field):
    args = dict(degree=2, indices=tri.canonical_indices(2), points=np.zeros((6, 3)), weights=None,
                trim=None)
    args.update(change)
    with pytest.raises(InputError) as err:
        TriangularBezier(args["degree"], args["indices"], args["points"], args["weights"],
                         args["trim"], name="patchX")
    assert "patchX" in str(err.value) and f"'{field}" in str(err.value)


# ------------------------------------------------------------------ exact maps

def test_planar_degree2_triangle_is_the_affine_map():
    a, b, c = np.array([1.0, 2, 0.5]), np.array([-1.0, 0.5, 2]), np.array([0.3, -2, 1])
    idx = tri.canonical_indices(2)
    points = (idx[:, :1] * a + idx[:, 1:2] * b + idx[:, 2:] * c) / 2
    patch = TriangularBezier(2, idx, points)
    u, v = random_uv(np.random.default_rng(2), 200)
    ders = patch.derivatives(u, v, 2)
    expected = np.outer(u, a) + np.outer(v, b) + np.outer(1 - u - v, c)
    np.testing.assert_allclose(ders[0, 0], expected, atol=TOL, rtol=0)
    np.testing.assert_allclose(ders[1, 0], np.broadcast_to(a - c, (200, 3)), atol=TOL, rtol=0)
    np.testing.assert_allclose(ders[0, 1], np.broadcast_to(b - c, (200, 3)), atol=TOL, rtol=0)
    for k, ell in ((2, 0), (1, 1), (0, 2)):
        np.testing.assert_allclose(ders[k, ell], 0, atol=TOL, rtol=0)
    normals, degenerate = patch.normals(u, v)
    n = np.cross(a - c, b - c)
    np.testing.assert_allclose(normals, np.broadcast_to(n / np.linalg.norm(n), (200, 3)),
                               atol=TOL, rtol=0)
    assert not degenerate.any()


def test_bastl_example1_control_points_from_power_form():
    """Bastl et al. Example 1: the power form's Bernstein coefficients are the paper's (30)."""
    power = np.zeros((3, 3, 3))
    x, y, z = power[..., 0], power[..., 1], power[..., 2]
    x[2, 0], x[1, 1], x[1, 0], x[0, 2], x[0, 1], x[0, 0] = (np.array([3, -7, -3, -10, -5, 15])
                                                          / 15)
    y[2, 0], y[1, 1], y[1, 0], y[0, 0] = np.array([3, 2, -8, 5]) / 5
    z[2, 0], z[1, 0], z[1, 1], z[0, 2], z[0, 1], z[0, 0] = (np.array([-24, 27, -7, 11, -8, -3])
                                                          / 15)
    expected = [[1, 0, 0], [1 / 2, 2 / 5, 1 / 5], [0, 1, 0], [9 / 10, 1 / 5, 7 / 10],
                [5 / 6, 1, -7 / 15], [1, 1, -1 / 5]]
    np.testing.assert_allclose(tri.power_to_bernstein(power), expected, atol=1e-15, rtol=0)


def test_bastl_example2_map_and_derivatives():
    patch = example2_patch()
    u, v = random_uv(np.random.default_rng(3), 500)
    ders = patch.derivatives(u, v, 2)
    zero, one = np.zeros_like(u), np.ones_like(u)
    exact = {(0, 0): (u, u * u + v, v * v), (1, 0): (one, 2 * u, zero),
             (0, 1): (zero, one, 2 * v), (2, 0): (zero, 2 * one, zero),
             (1, 1): (zero, zero, zero), (0, 2): (zero, zero, 2 * one)}
    for (k, ell), value in exact.items():
        np.testing.assert_allclose(ders[k, ell], np.column_stack(value), atol=TOL, rtol=0)
    # orientation: a_u x a_v = (4uv, -2v, 1)
    normals, _ = patch.normals(u, v)
    n = np.column_stack([4 * u * v, -2 * v, one])
    np.testing.assert_allclose(normals, n / np.linalg.norm(n, axis=1)[:, None], atol=TOL, rtol=0)
    # the power form conversion agrees with the hand-made control points
    power = np.zeros((3, 3, 3))
    power[1, 0, 0] = power[2, 0, 1] = power[0, 1, 1] = power[0, 2, 2] = 1
    np.testing.assert_allclose(tri.power_to_bernstein(power), patch.points, atol=1e-15, rtol=0)


@given(degree=st.integers(1, 5), seed=st.integers(0, 2**32 - 1))
def test_polynomial_map_and_derivatives_up_to_order3(degree, seed):
    rng = np.random.default_rng(seed)
    power = random_power(rng, degree)
    patch = TriangularBezier.canonical(degree, tri.power_to_bernstein(power))
    u, v = random_uv(rng, 50)
    ders = patch.derivatives(u, v, 3)
    for k in range(4):
        for ell in range(4 - k):
            np.testing.assert_allclose(ders[k, ell], power_eval(power, u, v, k, ell),
                                       atol=1e-11, rtol=0)


@given(degree=st.integers(1, 5))
def test_linear_precision(degree):
    """Control points (i/n, j/n) reproduce (u, v) for every degree: Sum B = 1, Sum i/n B = u."""
    idx = tri.canonical_indices(degree)
    patch = TriangularBezier(degree, idx, idx[:, :2] / degree)
    u, v = random_uv(np.random.default_rng(degree), 100)
    np.testing.assert_allclose(patch.evaluate(u, v), np.column_stack([u, v]), atol=TOL, rtol=0)
    np.testing.assert_allclose(tri.bernstein_values(degree, u, v).sum(axis=1), 1, atol=TOL, rtol=0)


def test_vectorised_shapes():
    patch = random_patch(np.random.default_rng(4), 3)
    u, v = random_uv(np.random.default_rng(5), 12)
    grid_u, grid_v = u.reshape(3, 4), v.reshape(3, 4)
    ders = patch.derivatives(grid_u, grid_v, 2)
    assert ders.shape == (3, 3, 3, 4, 3)
    np.testing.assert_array_equal(ders.reshape(3, 3, 12, 3), patch.derivatives(u, v, 2))
    assert patch.evaluate(0.2, 0.3).shape == (3,)


# ------------------------------------------------------------------ rational patches

def sphere_patch():
    """Inverse stereographic projection (Bastl Eq. 35, pole z = (0, 0, 1)) of a linear triangle
    xi(u, v) in the plane z = 0: x = (2 xi, |xi|^2 - 1) / (1 + |xi|^2), a rational quadratic
    patch on the unit sphere. Returns the patch and the exact map with its derivatives."""
    xa, xb, xc = np.array([0.6, 0.1]), np.array([-0.2, 0.5]), np.array([0.1, -0.4])
    # power form of numerator (2 xi, |xi|^2 - 1) and denominator 1 + |xi|^2, xi = xc + u e1 + v e2
    e1, e2 = xa - xc, xb - xc
    power = np.zeros((3, 3, 4))
    quad = {(0, 0): xc @ xc, (1, 0): 2 * e1 @ xc, (0, 1): 2 * e2 @ xc, (2, 0): e1 @ e1,
            (1, 1): 2 * e1 @ e2, (0, 2): e2 @ e2}
    for (a, b), value in quad.items():
        power[a, b, 2] = value
        power[a, b, 3] = value
    power[0, 0, 2] -= 1
    power[0, 0, 3] += 1
    power[0, 0, :2], power[1, 0, :2], power[0, 1, :2] = 2 * xc, 2 * e1, 2 * e2
    hom = tri.power_to_bernstein(power)
    patch = TriangularBezier.canonical(2, hom[:, :3] / hom[:, 3:], hom[:, 3], name="sphere")

    def exact(u, v):
        num = {kl: power_eval(power, u, v, *kl) for kl in ((0, 0), (1, 0), (0, 1), (2, 0),
                                                           (1, 1), (0, 2))}
        n, d = ({kl: val[:, :3] for kl, val in num.items()},
                {kl: val[:, 3:] for kl, val in num.items()})
        x = n[0, 0] / d[0, 0]
        xu = (n[1, 0] - d[1, 0] * x) / d[0, 0]
        xv = (n[0, 1] - d[0, 1] * x) / d[0, 0]
        xuu = (n[2, 0] - 2 * d[1, 0] * xu - d[2, 0] * x) / d[0, 0]
        xuv = (n[1, 1] - d[1, 0] * xv - d[0, 1] * xu - d[1, 1] * x) / d[0, 0]
        xvv = (n[0, 2] - 2 * d[0, 1] * xv - d[0, 2] * x) / d[0, 0]
        return {(0, 0): x, (1, 0): xu, (0, 1): xv, (2, 0): xuu, (1, 1): xuv, (0, 2): xvv}

    return patch, exact


def test_rational_sphere_patch_is_exact():
    patch, exact = sphere_patch()
    assert patch.rational and np.all(patch.weights > 0)
    u, v = random_uv(np.random.default_rng(6), 300)
    ders = patch.derivatives(u, v, 2)
    np.testing.assert_allclose(np.linalg.norm(ders[0, 0], axis=1), 1, atol=TOL, rtol=0)
    for kl, value in exact(u, v).items():
        np.testing.assert_allclose(ders[kl], value, atol=1e-11, rtol=0)
    normals, degenerate = patch.normals(u, v)
    side = np.einsum("ij,ij->i", normals, ders[0, 0])
    assert not degenerate.any()
    # normal = +- position on a sphere
    np.testing.assert_allclose(np.abs(side), 1, atol=1e-10, rtol=0)
    assert np.all(np.sign(side) == np.sign(side[0]))


@given(degree=st.integers(1, 5), seed=st.integers(0, 2**32 - 1))
def test_rational_quotient_rule_matches_finite_differences(degree, seed):
    rng = np.random.default_rng(seed)
    patch = random_patch(rng, degree)
    u, v = random_uv(rng, 20, margin=0.01)
    h = 1e-5
    ders = patch.derivatives(u, v, 2)

    def d1(uu, vv):
        return patch.derivatives(uu, vv, 1)
    fd_u = (patch.evaluate(u + h, v) - patch.evaluate(u - h, v)) / (2 * h)
    fd_v = (patch.evaluate(u, v + h) - patch.evaluate(u, v - h)) / (2 * h)
    fd_uu_uv = (d1(u + h, v) - d1(u - h, v)) / (2 * h)
    fd_vv = (d1(u, v + h)[0, 1] - d1(u, v - h)[0, 1]) / (2 * h)
    scale = 1 + np.abs(ders).max()
    for got, fd in ((ders[1, 0], fd_u), (ders[0, 1], fd_v), (ders[2, 0], fd_uu_uv[1, 0]),
                    (ders[1, 1], fd_uu_uv[0, 1]), (ders[0, 2], fd_vv)):
        np.testing.assert_allclose(got, fd, atol=1e-7 * scale, rtol=0)


@given(degree=st.integers(1, 5), seed=st.integers(0, 2**32 - 1))
def test_equal_weights_give_the_polynomial_patch(degree, seed):
    rng = np.random.default_rng(seed)
    polynomial = random_patch(rng, degree, rational=False)
    doubled = TriangularBezier.canonical(degree, polynomial.points, np.full(polynomial.count, 2.0))
    assert doubled.rational and not polynomial.rational
    u, v = random_uv(rng, 30)
    np.testing.assert_allclose(doubled.derivatives(u, v, 2), polynomial.derivatives(u, v, 2),
                               atol=1e-12 * (1 + np.abs(polynomial.points).max()), rtol=0)


@given(degree=st.integers(1, 5), seed=st.integers(0, 2**32 - 1))
def test_corners_interpolate_corner_points(degree, seed):
    patch = random_patch(np.random.default_rng(seed), degree)
    n = degree
    corners = patch.evaluate(np.array([1.0, 0, 0]), np.array([0.0, 1, 0]))
    expected = [patch.control_point(n, 0, 0), patch.control_point(0, n, 0),
                patch.control_point(0, 0, n)]
    np.testing.assert_allclose(corners, expected,
                               atol=TOL * (1 + np.abs(patch.points).max()), rtol=0)


# ------------------------------------------------------------------ blossoming and subdivision

def mapped(triangle, s, t):
    triangle = np.asarray(triangle)
    return (s[:, None] * triangle[0] + t[:, None] * triangle[1]
            + (1 - s - t)[:, None] * triangle[2]).T


def assert_piece_reproduces(parent, piece, triangle, rng, orientation=True):
    s, t = random_uv(rng, 40)
    pu, pv = mapped(triangle, s, t)
    scale = 1 + np.abs(parent.points).max()
    np.testing.assert_allclose(piece.evaluate(s, t), parent.evaluate(pu, pv),
                               atol=1e-11 * scale, rtol=0)
    np.testing.assert_allclose(piece.meta["domain_triangle"], triangle, atol=1e-15, rtol=0)
    if orientation:
        np.testing.assert_allclose(piece.normals(s, t)[0], parent.normals(pu, pv)[0],
                                   atol=1e-8, rtol=0)


@given(degree=st.integers(1, 5), seed=st.integers(0, 2**32 - 1))
def test_restriction_to_any_subtriangle_reproduces_the_patch(degree, seed):
    rng = np.random.default_rng(seed)
    parent = random_patch(rng, degree)
    corners = np.column_stack(random_uv(rng, 3))
    area = planar_cross(corners[0] - corners[2], corners[1] - corners[2])
    if area < 0:  # counter-clockwise keeps the orientation
        corners = corners[[1, 0, 2]]
    piece = parent.restrict(corners)
    assert piece.degree == degree and piece.rational
    assert_piece_reproduces(parent, piece, corners, rng, orientation=abs(area) > 1e-3)


@given(degree=st.integers(1, 5), seed=st.integers(0, 2**32 - 1))
def test_split_at_interior_point_gives_three_reproducing_pieces(degree, seed):
    rng = np.random.default_rng(seed)
    parent = random_patch(rng, degree)
    pu, pv = random_uv(rng, 1, margin=0.05)
    point = (pu[0], pv[0])
    pieces = parent.split_at(*point)
    assert len(pieces) == 3
    corners = [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]
    for vertex, piece in enumerate(pieces):
        triangle = np.array(corners)
        triangle[vertex] = point
        assert_piece_reproduces(parent, piece, triangle, rng)
    # the three pieces tile the triangle: their areas add up to 1/2
    areas = [abs(planar_cross(np.subtract(*np.array(p.meta["domain_triangle"])[[0, 2]]),
                              np.subtract(*np.array(p.meta["domain_triangle"])[[1, 2]]))) / 2
             for p in pieces]
    assert sum(areas) == pytest.approx(0.5, abs=1e-14)


@given(degree=st.integers(1, 5), seed=st.integers(0, 2**32 - 1), edge=st.integers(0, 2))
def test_split_edge_gives_two_reproducing_pieces(degree, seed, edge):
    rng = np.random.default_rng(seed)
    parent = random_patch(rng, degree)
    t = rng.uniform(0.05, 0.95)
    point = [(t, 1 - t), (0.0, t), (t, 0.0)][edge]  # on w = 0, u = 0, v = 0
    pieces = parent.split_edge(*point)
    assert len(pieces) == 2
    for piece in pieces:
        assert_piece_reproduces(parent, piece, piece.meta["domain_triangle"], rng)
        triangle = np.array(piece.meta["domain_triangle"])
        assert any(np.allclose(vertex, point) for vertex in triangle)


def test_split_points_are_checked():
    patch = example2_patch()
    with pytest.raises(InputError, match="example2"):
        patch.split_at(0.5, 0.5)
    with pytest.raises(InputError, match="example2"):
        patch.split_edge(0.2, 0.2)
    with pytest.raises(InputError, match="example2"):
        patch.split_edge(1.0, 0.0)  # a corner is not inside an edge


def test_nested_restriction_composes_domain_triangles():
    rng = np.random.default_rng(7)
    parent = random_patch(rng, 3)
    first = parent.split_at(0.3, 0.3)[1]
    second = first.split_at(0.2, 0.5)[0]
    assert_piece_reproduces(parent, second, second.meta["domain_triangle"], rng)


# ------------------------------------------------------------------ degree elevation

@given(degree=st.integers(1, 5), seed=st.integers(0, 2**32 - 1), times=st.integers(1, 3))
def test_degree_elevation_leaves_the_patch_unchanged(degree, seed, times):
    rng = np.random.default_rng(seed)
    patch = random_patch(rng, degree)
    raised = patch.elevate(times)
    assert raised.degree == degree + times and raised.count == tri.point_count(degree + times)
    u, v = random_uv(rng, 40)
    scale = 1 + np.abs(patch.derivatives(u, v, 2)).max()
    np.testing.assert_allclose(raised.derivatives(u, v, 2), patch.derivatives(u, v, 2),
                               atol=1e-11 * scale, rtol=0)


def test_elevated_linear_patch_has_evenly_spaced_points():
    """Degree elevation of the identity map (linear precision) gives the points (i, j)/(n+1)."""
    idx = tri.canonical_indices(1)
    raised = TriangularBezier(1, idx, idx[:, :2].astype(float)).elevate(3)
    np.testing.assert_allclose(raised.points, raised.indices[:, :2] / 4, atol=1e-15, rtol=0)


# ------------------------------------------------------------------ trim

def test_trim_inequalities_give_the_exact_region():
    rng = np.random.default_rng(8)
    # u - v >= 0 (linear: coefficients at the corners) and the disk (u-1/3)^2 + (v-1/3)^2 <= 0.1
    disk = np.zeros((3, 3, 1))
    disk[0, 0], disk[1, 0], disk[0, 1] = 0.1 - 2 / 9, 2 / 3, 2 / 3
    disk[2, 0] = disk[0, 2] = -1
    trim = {"inequalities": [
        {"indices": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "coeffs": [1, -1, 0]},
        {"indices": tri.canonical_indices(2).tolist(),
         "coeffs": tri.power_to_bernstein(disk)[:, 0].tolist()}]}
    patch = TriangularBezier(2, example2_patch().indices, example2_patch().points, trim=trim,
                             name="trimmed")
    u, v = random_uv(rng, 2000)
    expected = (u >= v) & ((u - 1 / 3) ** 2 + (v - 1 / 3) ** 2 <= 0.1)
    assert 100 < expected.sum() < 1900
    np.testing.assert_array_equal(patch.inside(u, v, tolerance=0), expected)
    np.testing.assert_allclose(patch.trim_values(u, v)[0], u - v, atol=TOL, rtol=0)
    outside = np.array([-0.1, 0.6, 0.5]), np.array([0.2, 0.6, -0.01])
    assert not patch.inside(*outside).any()
    assert patch.trim[1].to_json()["indices"] == tri.canonical_indices(2).tolist()


@given(seed=st.integers(0, 2**32 - 1))
def test_trim_follows_restriction_and_elevation(seed):
    rng = np.random.default_rng(seed)
    coeffs = rng.normal(size=tri.point_count(2))
    patch = TriangularBezier.canonical(2, rng.normal(size=(6, 3)),
                                       trim=[(tri.canonical_indices(2), coeffs)])
    piece = patch.split_at(0.3, 0.4)[2]
    s, t = random_uv(rng, 100)
    pu, pv = mapped(piece.meta["domain_triangle"], s, t)
    np.testing.assert_allclose(piece.trim_values(s, t), patch.trim_values(pu, pv),
                               atol=1e-12, rtol=0)
    np.testing.assert_allclose(patch.elevate().trim_values(s, t), patch.trim_values(s, t), rtol=0)
    np.testing.assert_allclose(patch.trim[0].elevate().values(s, t), patch.trim[0].values(s, t),
                               atol=1e-12, rtol=0)


def test_normals_need_3d_points():
    patch = TriangularBezier.canonical(1, np.eye(3)[:, :2])
    with pytest.raises(ValueError):
        patch.normals(0.2, 0.2)


def test_power_form_in_a_higher_degree():
    rng = np.random.default_rng(9)
    power = random_power(rng, 2)
    patch = TriangularBezier.canonical(4, tri.power_to_bernstein(power, degree=4))
    u, v = random_uv(rng, 50)
    np.testing.assert_allclose(patch.evaluate(u, v), power_eval(power, u, v), atol=TOL, rtol=0)
    with pytest.raises(InputError):
        tri.power_to_bernstein(power, degree=1)


@pytest.mark.parametrize("edge", [0, 1, 2])
def test_collapsed_edge_gets_the_limit_normal(edge):
    """All control points of one edge at one point (u = 0, v = 0 or w = 0 edge): a_u x a_v = 0
    along it, the normal there is the limit from inside, and nothing is flagged degenerate."""
    rng = np.random.default_rng(10 + edge)
    degree = 3
    idx = tri.canonical_indices(degree)
    points = rng.normal(size=(len(idx), 3)) * 0.3 + np.column_stack([idx[:, :2] / degree,
                                                                      np.zeros(len(idx))])
    on_edge = idx[:, edge] == 0
    points[on_edge] = points[on_edge][0]
    patch = TriangularBezier(degree, idx, points, rng.uniform(0.5, 2, len(idx)))
    t = np.linspace(0.05, 0.95, 7)
    u, v = [(0 * t, t), (t, 0 * t), (t, 1 - t)][edge]
    su_sv = patch.derivatives(u, v, 1)
    assert np.allclose(np.cross(su_sv[1, 0], su_sv[0, 1]), 0, atol=1e-12)
    normals, degenerate = patch.normals(u, v)
    assert not degenerate.any() and np.all(np.isfinite(normals))
    h = 1e-6
    inner_u, inner_v = u + h * (1 / 3 - u), v + h * (1 / 3 - v)
    np.testing.assert_allclose(normals, patch.normals(inner_u, inner_v)[0], atol=1e-4, rtol=0)


# ---------------------------------------------------------------- the fast versions equal the
# plain ones

def _restrict_one_at_a_time(coeffs, degree, triangle):
    """restrict_coefficients by de Casteljau steps one net at a time (the plain version)."""
    triangle = np.asarray(triangle, dtype=float)
    bary = np.column_stack([triangle[:, 0], triangle[:, 1], 1.0 - triangle.sum(axis=1)])
    net = tri._to_net(coeffs, degree)
    out = np.zeros_like(net)
    net_k = net
    for k in range(degree + 1):
        net_jk = net_k
        for j in range(degree - k + 1):
            point = net_jk
            for _ in range(degree - k - j):
                point = tri._casteljau_step(point, bary[0])
            out[degree - k - j, j] = point[0, 0]
            net_jk = tri._casteljau_step(net_jk, bary[1])
        net_k = tri._casteljau_step(net_k, bary[2])
    return tri._from_net(out, degree)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10 ** 6), st.integers(0, 10), st.sampled_from([(), (1,), (4,)]))
def test_stacked_restriction_equals_one_net_at_a_time(seed, degree, trailing):
    """The stacked de Casteljau steps take the same steps on every net: bit for bit the same
    coefficients, for scalar and vector coefficients and any triangle."""
    rng = np.random.default_rng(seed)
    coeffs = rng.normal(size=(tri.point_count(degree),) + trailing)
    triangle = rng.normal(size=(3, 2))
    assert np.array_equal(tri.restrict_coefficients(coeffs, degree, triangle),
                          _restrict_one_at_a_time(coeffs, degree, triangle))


@pytest.mark.parametrize("degree", [0, 1, 2, 4, 10])
def test_quarter_matrices_restrict_to_the_quarters(degree):
    rng = np.random.default_rng(degree)
    coeffs = rng.normal(size=(tri.point_count(degree), 3))
    for quarter, matrix in zip(tri.QUARTERS, tri.quarter_matrices(degree)):
        assert np.allclose(matrix @ coeffs, tri.restrict_coefficients(coeffs, degree, quarter),
                           rtol=0, atol=1e-14)
        assert np.all(matrix >= 0) and np.allclose(matrix.sum(axis=1), 1.0)
    # the quarters tile the domain, counter-clockwise
    areas = [planar_cross(q[1] - q[0], q[2] - q[0]) / 2 for q in tri.QUARTERS]
    assert np.allclose(areas, 1 / 8)


@pytest.mark.parametrize("degree", [0, 1, 3, 7])
def test_cached_tables_are_read_only_and_match_the_formulas(degree):
    idx = tri.canonical_indices(degree)
    assert tri.canonical_indices(degree) is idx and not idx.flags.writeable
    with pytest.raises(ValueError):
        idx[0, 0] = 5
    expected = [math.factorial(degree) / (math.factorial(i) * math.factorial(j)
                                          * math.factorial(k)) for i, j, k in idx]
    assert np.array_equal(tri.multinomials(degree), expected)
    u, v = np.random.default_rng(degree).uniform(0, 0.5, (2, 7))
    rows = tri.bernstein_values(degree, u, v)
    w = 1 - u - v
    for col, (i, j, k) in enumerate(idx):
        assert np.allclose(rows[:, col], expected[col] * u ** i * v ** j * w ** k, rtol=1e-14)


def test_trim_canonical_checks_its_coefficients():
    fast = tri.TrimPolynomial.canonical(2, np.arange(6.0))
    general = tri.TrimPolynomial(tri.canonical_indices(2), np.arange(6.0))
    assert fast.degree == general.degree == 2
    assert np.array_equal(fast.coeffs, general.coeffs)
    source = np.arange(6.0)
    tri.TrimPolynomial.canonical(2, source).coeffs[0] = 9.0
    assert source[0] == 0.0                                   # a copy, as the constructor's
    for bad in (np.arange(5.0), np.array([0, 1, 2, 3, 4, np.nan]), np.ones((6, 2))):
        with pytest.raises(InputError):
            tri.TrimPolynomial.canonical(2, bad)


# ---------------------------------------------------------------- patches with no offset

@pytest.mark.parametrize("name, points, says", [
    ("point", np.ones((6, 3)), "the surface normal is undefined"),
    ("collinear", [[t, 2 * t, 0] for t in np.linspace(0, 1, 6)], "the surface normal is undefined"),
    # planar, its fourth-row point pulled across: a_u x a_v changes sign over most of it
    ("folded", [[1, 0, 0], [0.5, 0.5, 0], [0, 1, 0], [0.5, 0, 0], [2, 2, 0], [0, 0, 0]],
     "folds over itself"),
])
def test_patches_with_no_offset_are_refused_before_any_work(name, points, says):
    patch = TriangularBezier.canonical(2, np.array(points, float), name=name)
    with pytest.raises(InputError, match=f"{name}: .*{says}"):
        tri.check_normals(patch)
    with pytest.raises(InputError, match=says):
        offset.offset([patch], "exact", 0.1)


@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.4))
def test_regular_quadratic_patches_pass_the_normal_check(seed, bump):
    """A planar triangle lifted by a bounded bump (a graph over the plane: never folded)."""
    rng = np.random.default_rng(seed)
    points = np.array([[1, 0, 0], [0.5, 0.5, 0], [0, 1, 0], [0.5, 0, 0], [0, 0.5, 0],
                       [0, 0, 0]], float)
    points[:, 2] = bump * rng.uniform(-1, 1, 6)
    tri.check_normals(TriangularBezier.canonical(2, points))
