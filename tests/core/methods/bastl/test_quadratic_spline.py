"""The C1 quadratic spline space on the criss-cross triangulation (ZP basis) and the surface
approximation of Bastl et al., Section 5 (Eq. 41, Example 3)."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.methods.bastl import quadratic_spline as qs
from offset_inspector.core.models import primitives
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
from offset_inspector.core.splines.triangular import lattice_points
from offset_inspector.core.errors import InputError

from ....support import blender_sphere, blender_torus

TOL = 1e-12
grids = st.tuples(st.integers(1, 6), st.integers(1, 6))
rectangles = st.tuples(st.floats(-5, 5), st.floats(0.1, 10), st.floats(-5, 5), st.floats(0.1, 10))


def space_on(grid, rect):
    u0, du, v0, dv = rect
    return qs.CrissCrossSpline(grid, ((u0, u0 + du), (v0, v0 + dv)))


def random_local_points(rng, count):
    """Barycentric (s, t) inside the unit triangle, corners and edges included."""
    s, t = rng.random(count), rng.random(count)
    flip = s + t > 1
    s[flip], t[flip] = 1 - s[flip], 1 - t[flip]
    return np.r_[s, 1.0, 0.0, 0.0, 0.5], np.r_[t, 0.0, 1.0, 0.0, 0.5]


# ---------------------------------------------------------------- C1 checker

def uv_jets(patches, s, t):
    """Value and (u, v) gradient of every patch at its local (s, t): ((P, N, 3), (P, N, 2, 3)).
    Chain rule: [a_s; a_t] = E [a_u; a_v] with E's rows T0 - T2 and T1 - T2."""
    values, gradients = [], []
    for patch, ps, pt in zip(patches, s, t):
        ders = patch.derivatives(ps, pt, 1)
        tri = np.asarray(patch.meta["domain_triangle"])
        edges = np.array([tri[0] - tri[2], tri[1] - tri[2]])
        local = np.stack([ders[1, 0], ders[0, 1]], axis=1)             # (N, 2, 3)
        values.append(ders[0, 0])
        gradients.append(np.linalg.solve(edges, local))
    return np.array(values), np.array(gradients)


def interior_edges(patches):
    """[(patch a, patch b, the shared edge's two (u, v) end points)] for every interior edge."""
    seen, pairs = {}, []
    for index, patch in enumerate(patches):
        tri = np.asarray(patch.meta["domain_triangle"])
        for a, b in ((0, 1), (1, 2), (2, 0)):
            key = tuple(sorted((tuple(np.round(tri[a], 9)), tuple(np.round(tri[b], 9)))))
            if key in seen:
                pairs.append((seen.pop(key), index, tri[[a, b]]))
            else:
                seen[key] = index
    return pairs


def local_coordinates(patch, points):
    tri = np.asarray(patch.meta["domain_triangle"])
    edges = np.column_stack([tri[0] - tri[2], tri[1] - tri[2]])
    st_ = np.linalg.solve(edges, (points - tri[2]).T)
    return st_[0], st_[1]


def c1_jumps(patches):
    """Largest jump of value and of (u, v) gradient across the interior edges, sampled at 5
    points of each edge, relative to the largest control point."""
    fractions = np.linspace(0, 1, 5)[:, None]
    left, right, s_left, t_left, s_right, t_right = [], [], [], [], [], []
    for a, b, ends in interior_edges(patches):
        points = ends[0] + fractions * (ends[1] - ends[0])
        for patch, s_out, t_out in ((patches[a], s_left, t_left), (patches[b], s_right, t_right)):
            s, t = local_coordinates(patch, points)
            s_out.append(s)
            t_out.append(t)
        left.append(patches[a])
        right.append(patches[b])
    value_a, grad_a = uv_jets(left, s_left, t_left)
    value_b, grad_b = uv_jets(right, s_right, t_right)
    scale = max(np.abs(p.points).max() for p in patches)
    return np.abs(value_a - value_b).max() / scale, np.abs(grad_a - grad_b).max() / scale


# ---------------------------------------------------------------- the space and its basis

@given(grids)
def test_the_zp_elements_span_a_space_of_dimension_m_plus_2_times_n_plus_2_minus_1(grid):
    space = qs.CrissCrossSpline(grid)
    m, n = grid
    ordinates = space.element_ordinates().reshape(-1, space.element_count)
    assert space.element_count == (m + 2) * (n + 2)
    assert np.all(np.abs(ordinates).sum(axis=0) > 0)  # every element meets the domain
    assert np.linalg.matrix_rank(ordinates) == space.dimension == (m + 2) * (n + 2) - 1
    # The one relation: sum (-1)^(a+b) ZP_ab = 0, exactly (the ordinates are dyadic).
    assert np.all(ordinates @ space.element_dependency() == 0)
    # Without the dropped element the rest is a basis: full column rank.
    assert np.linalg.matrix_rank(ordinates[:, :space.dimension]) == space.dimension


@given(grids)
def test_the_zp_elements_are_a_partition_of_unity(grid):
    space = qs.CrissCrossSpline(grid)
    ordinates = space.ordinates(np.ones((space.element_count, 1)))
    assert np.all(ordinates == 1.0)


@settings(max_examples=12, deadline=None)
@given(grids, rectangles, st.integers(0, 2 ** 32 - 1))
def test_random_splines_are_c1_across_every_interior_edge(grid, rect, seed):
    space = space_on(grid, rect)
    coefficients = np.random.default_rng(seed).normal(size=(space.dimension, 3))
    value_jump, gradient_jump = c1_jumps(space.patches(coefficients))
    assert value_jump < TOL and gradient_jump < TOL


def test_the_c1_check_sees_a_jump_and_a_kink():
    """The checker above is not blind: a vertex ordinate moved in one triangle breaks C0; an
    edge ordinate moved in both triangles of that edge keeps C0 and breaks C1."""
    space = qs.CrissCrossSpline((2, 2))
    coefficients = np.random.default_rng(1).normal(size=(space.dimension, 3))
    patches = space.patches(coefficients)
    patches[5].points[5] += 0.1  # p_002 at the centre of cell (1, 0), shared by 4 triangles
    assert c1_jumps(patches)[0] > 1e-3
    patches = space.patches(coefficients)
    # Triangle 5 (cell (1, 0), right) and 4 (bottom) share the half-diagonal T0-T2 of 5,
    # which is T1-T2 of 4: its middle ordinates are p_101 of 5 and p_011 of 4.
    assert np.allclose(patches[5].meta["domain_triangle"][0], patches[4].meta["domain_triangle"][1])
    patches[5].points[3] += 0.1
    patches[4].points[4] += 0.1
    value_jump, gradient_jump = c1_jumps(patches)
    assert value_jump < TOL and gradient_jump > 1e-3


@settings(max_examples=25, deadline=None)
@given(grids, rectangles, st.integers(0, 2 ** 32 - 1))
def test_quadratic_polynomials_are_reproduced_exactly_by_the_least_squares_fit(grid, rect,
                                                                                seed):
    rng = np.random.default_rng(seed)
    space = space_on(grid, rect)
    power = rng.normal(size=(6, 3))  # 1, u, v, u^2, uv, v^2 -> R^3

    def quadratic(u, v):
        return np.column_stack([np.ones_like(u), u, v, u * u, u * v, v * v]) @ power

    u, v = space.quadrature_points()
    patches = space.patches(space.fit(u, v, quadratic(u, v)))
    s, t = random_local_points(rng, 6)
    scale = np.abs(quadratic(u, v)).max()
    for patch in patches:
        uv = np.column_stack([s, t, 1 - s - t]) @ np.asarray(patch.meta["domain_triangle"])
        assert np.abs(patch.evaluate(s, t) - quadratic(uv[:, 0], uv[:, 1])).max() < TOL * scale


@settings(max_examples=20, deadline=None)
@given(grids, rectangles, st.integers(0, 2 ** 32 - 1))
def test_the_basis_matrix_evaluates_the_patches(grid, rect, seed):
    """locate + basis_matrix (the vectorised assembly) agree with the patches' own Bernstein
    evaluation at random points of every triangle, edges and corners included."""
    rng = np.random.default_rng(seed)
    space = space_on(grid, rect)
    coefficients = rng.normal(size=(space.dimension, 2))
    patches = space.patches(coefficients)
    s, t = random_local_points(rng, 5)
    bary = np.column_stack([s, t, 1 - s - t])
    uv = np.einsum("nk,tkd->tnd", bary, space.triangles()).reshape(-1, 2)
    expected = np.concatenate([p.evaluate(s, t) for p in patches])
    got = space.basis_matrix(uv[:, 0], uv[:, 1]) @ coefficients
    assert np.abs(got - expected).max() < TOL * np.abs(expected).max()


@settings(max_examples=10, deadline=None)
@given(grids, rectangles, st.integers(0, 2 ** 32 - 1))
def test_the_normal_equations_solve_the_dense_least_squares_problem(grid, rect, seed):
    """fit (normal equations assembled from 9 x 9 local products, in chunks) = lstsq on the
    dense basis matrix, for scattered samples and random data."""
    rng = np.random.default_rng(seed)
    space = space_on(grid, rect)
    u, v = space.quadrature_points(3)
    values = rng.normal(size=(len(u), 3))
    dense = np.linalg.lstsq(space.basis_matrix(u, v), values, rcond=None)[0]
    assert np.abs(space.fit(u, v, values) - dense).max() < 1e-9 * np.abs(dense).max()


def test_triangles_are_numbered_cell_by_cell_u_fastest_counter_clockwise():
    space = qs.CrissCrossSpline((3, 2), ((0, 3), (0, 2)))
    tris = space.triangles()
    assert space.triangle_count == len(tris) == 24
    assert np.allclose(tris[4 * (1 * 3 + 2) + 0], [[2, 1], [3, 1], [2.5, 1.5]])  # cell (2, 1)
    assert np.allclose(tris[4 * (0 * 3 + 1) + 3], [[1, 1], [1, 0], [1.5, 0.5]])  # cell (1, 0)
    e0, e1 = tris[:, 0] - tris[:, 2], tris[:, 1] - tris[:, 2]
    assert np.allclose(e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0], 0.5)  # CCW, equal areas
    assert space.cells[4 * 5 + 2].tolist() == [2, 1]


# ---------------------------------------------------------------- Example 3 (Bastl Section 5)

@pytest.fixture(scope="module")
def example3():
    surface = qs.example3_surface()
    return surface, qs.approximate(surface, (3, 3))


def test_example3_surface_is_the_cosine_graph(example3):
    surface, _ = example3
    u, v = np.random.default_rng(3).uniform(-1.5, 1.5, (2, 200))
    points = surface.evaluate(u, v)
    assert np.abs(points[:, :2] - np.column_stack([u, v])).max() < TOL
    assert np.abs(points[:, 2] - qs.cosine_graph(u, v)).max() < 1e-4


def test_example3_gives_36_triangles_in_a_24_dimensional_space(example3):
    surface, patches = example3
    assert qs.CrissCrossSpline((3, 3), surface.domain).dimension == 24
    assert len(patches) == 36
    assert [p.meta["triangle"] for p in patches] == list(range(36))
    assert {p.meta["role"] for p in patches} == {"approximation"}
    assert [p.meta["cell"] for p in patches[::4]] == [[i, j] for j in range(3) for i in range(3)]
    assert all(p.degree == 2 and not p.rational for p in patches)
    value_jump, gradient_jump = c1_jumps(patches)
    assert value_jump < TOL and gradient_jump < TOL
    # The graph is oriented like S_u x S_v = +z.
    normals = np.concatenate([p.normals(np.full(3, 1 / 3), np.full(3, 1 / 3))[0] for p in patches])
    assert np.all(normals[:, 2] > 0)


def test_example3_max_distance_error_is_about_2_percent_of_the_bounding_box(example3):
    """Paper: 2.1 %. Measured here: 2.15 % (geometric, nearest points); the vertical error
    |z - f| is 2.30 %, the same band the papers' README gives for a plain least-squares fit."""
    surface, patches = example3
    diameter = qs.bounding_box_diameter(surface)
    assert diameter == pytest.approx(np.sqrt(19), rel=1e-4)  # 3 x 3 x 1, sampled
    relative = qs.relative_distance_error(surface, patches)
    assert 0.019 <= relative <= 0.023
    assert max(p.meta["max_error"] for p in patches) == pytest.approx(relative * diameter,
                                                                      rel=1e-9)
    # Geometric distance <= vertical distance, sampled more densely than the error figure.
    s, t = np.meshgrid(np.linspace(0, 1, 25), np.linspace(0, 1, 25))
    keep = s + t <= 1
    s, t = s[keep], t[keep]
    vertical = 0.0
    for patch in patches:
        uv = np.column_stack([s, t, 1 - s - t]) @ np.asarray(patch.meta["domain_triangle"])
        points = patch.evaluate(s, t)
        assert np.abs(points[:, :2] - uv).max() < TOL  # u and v are reproduced exactly
        vertical = max(vertical, np.abs(points[:, 2] - qs.cosine_graph(uv[:, 0], uv[:, 1])).max())
    assert relative * diameter <= vertical + 1e-4
    assert 0.021 <= vertical / diameter <= 0.025


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.integers(2, 3))
def test_the_surfaces_own_box_is_within_its_control_nets_box(seed, degree):
    """bounding_box_diameter (the surface's own box, sampled) <= bounding_box_diagonal (the
    control points' box): the surface lies in the convex hull of its control points; and it
    reaches the net's box where the net's extreme points are on the surface (its corners)."""
    from offset_inspector.core.splines.bspline import bounding_box_diagonal
    rng = np.random.default_rng(seed)
    count = degree + 2
    knots = np.r_[[0.0] * degree, np.linspace(0, 1, count - degree + 1), [1.0] * degree]
    points = rng.normal(size=(count, count, 3))
    surface = BSplineSurface((degree, degree), (knots, knots), points)
    assert qs.bounding_box_diameter(surface) <= bounding_box_diagonal(surface) * (1 + 1e-12)
    # the net's extremes at two corners (which the clamped surface interpolates)
    low, high = points.reshape(-1, 3).min(axis=0) - 1.0, points.reshape(-1, 3).max(axis=0) + 1.0
    points[0, 0], points[-1, -1] = low, high
    surface = BSplineSurface((degree, degree), (knots, knots), points)
    assert qs.bounding_box_diameter(surface) == pytest.approx(bounding_box_diagonal(surface),
                                                               rel=1e-12)


def test_the_distance_error_is_the_brute_force_nearest_distance(example3):
    surface, patches = example3
    worst = max(patches, key=lambda p: p.meta["max_error"])
    points = worst.evaluate(*lattice_points(qs.ERROR_RESOLUTION))
    grid = np.linspace(-1.5, 1.5, 401)
    dense = surface.evaluate(grid, grid, grid=True).reshape(-1, 3)
    brute = max(np.linalg.norm(dense - p, axis=1).min() for p in points)
    assert worst.meta["max_error"] <= brute + 1e-12
    assert worst.meta["max_error"] >= brute - 1e-4  # the grid is 3/400 apart


# ---------------------------------------------------------------- options and bad input

def test_a_tolerance_the_approximation_misses_is_flagged(example3):
    surface, _ = example3
    strict = qs.approximate(surface, (3, 3), tolerance=1e-3)
    assert all("tolerance not reached" in p.meta["flags"][0] for p in strict)
    loose = qs.approximate(surface, (3, 3), tolerance=1.0)
    assert not any("flags" in p.meta for p in loose)


def test_a_finer_grid_approximates_better(example3):
    surface, patches = example3
    finer = qs.approximate(surface, (6, 6))
    assert len(finer) == 144
    assert max(p.meta["max_error"] for p in finer) < \
        0.25 * max(p.meta["max_error"] for p in patches)


def test_default_grid_follows_the_knot_spans():
    knots_u = np.r_[0, 0, 0, 0, 0.2, 0.4, 0.4, 0.6, 0.8, 1, 1, 1, 1]  # 5 spans
    knots_v = np.r_[0, 0, 0, 0, 1, 1, 1, 1]                          # 1 span
    points = np.random.default_rng(0).normal(size=(9, 4, 3))
    surface = BSplineSurface((3, 3), (knots_u, knots_v), points)
    assert qs.default_grid(surface) == (5, 3)
    assert len(qs.approximate(surface)) == 4 * 15


@pytest.mark.parametrize("grid", [(0, 3), (3, 2.5), (3,), "3x3", (3, 3, 3), (100, 3), None])
def test_a_bad_grid_is_refused(grid):
    if grid is None:
        with pytest.raises(InputError, match="non-empty rectangle"):
            qs.CrissCrossSpline((3, 3), ((1, 1), (0, 1)))
        return
    with pytest.raises(InputError, match="grid must be two"):
        qs.CrissCrossSpline(grid)


def test_only_b_spline_surfaces_are_approximated():
    curve = BSplineCurve(2, [0, 0, 0, 1, 1, 1], np.eye(3), name="arc")
    with pytest.raises(InputError, match="arc.*needs a B-spline surface"):
        qs.approximate(curve, (3, 3))


def test_the_spline_as_one_surface_is_its_triangles_with_their_derivatives():
    """SplineSurface: at any (u, v) the triangle holding it (its point), first derivatives by
    central differences, second ones too (constant inside a triangle), on any grid."""
    surface = qs.example3_surface(spans=6)
    triangles = qs.approximate(surface, (3, 2))
    spline = qs.SplineSurface(triangles, surface.domain)
    rng = np.random.default_rng(4)
    u, v = rng.uniform(-1.5, 1.5, (2, 300))
    ders = spline.derivatives(u, v, 2)
    index, s, t = spline.locate(u, v)
    for k in np.unique(index):
        mine = index == k
        np.testing.assert_allclose(ders[0, 0, mine], triangles[k].evaluate(s[mine], t[mine]),
                                   rtol=0, atol=1e-14)
    h = 1e-6
    for (k, ell), step, lower in (((1, 0), (h, 0), (0, 0)), ((0, 1), (0, h), (0, 0)),
                                ((2, 0), (h, 0), (1, 0)), ((1, 1), (0, h), (1, 0)),
                                ((0, 2), (0, h), (0, 1))):
        ahead = spline.derivatives(u + step[0], v + step[1], 1)[lower]
        behind = spline.derivatives(u - step[0], v - step[1], 1)[lower]
        # points within h of a triangle edge see the second derivatives jump: leave them out
        same = (spline.locate(u + step[0], v + step[1])[0] == index) & (
            spline.locate(u - step[0], v - step[1])[0] == index)
        np.testing.assert_allclose(ders[k, ell, same], ((ahead - behind) / (2 * h))[same],
                                   rtol=0, atol=1e-7)
    grid = spline.derivatives(u[:5], v[:7], 1, grid=True)
    assert grid.shape == (2, 2, 5, 7, 3)
    np.testing.assert_allclose(grid[1, 0, 2, 3], spline.derivatives(u[2:3], v[3:4], 1)[1, 0, 0])


# ---------------------------------------------------------------- poles, seams, the adaptive grid

def dense_parameters(surface, count=61):
    (u0, u1), (v0, v1) = surface.domain
    u, v = np.meshgrid(np.linspace(u0, u1, count), np.linspace(v0, v1, count), indexing="ij")
    return u.ravel(), v.ravel()


@settings(max_examples=20, deadline=None)
@given(grids, rectangles, st.sampled_from(["u0", "u1", "v0", "v1"]), st.integers(0, 2 ** 31))
def test_edge_rows_are_the_bezier_ordinates_of_the_triangles_on_the_edge(grid, rect, edge,
                                                                         seed):
    """The rows give the control points of the spline's restriction to the edge, in order
    along it: every edge triangle's 3 ordinates on its side T0 T1, and the curve they make
    (a C1 quadratic spline) is the spline along the edge."""
    space = space_on(grid, rect)
    coefficients = np.random.default_rng(seed).normal(size=(space.dimension, 3))
    rows, parameters = space.edge_rows(edge)
    ordinates = rows @ coefficients
    (u0, u1), (v0, v1) = (space.u0, space.u1), (space.v0, space.v1)
    fixed = {"u0": u0, "u1": u1, "v0": v0, "v1": v1}[edge]
    spline = qs.SplineSurface.of_space(space, coefficients)
    # at the cells' corners the ordinates are the spline's values
    corners = parameters[::2]
    along = np.full_like(corners, fixed)
    uv = (along, corners) if edge[0] == "u" else (corners, along)
    np.testing.assert_allclose(ordinates[::2], spline.evaluate(*uv), atol=1e-9, rtol=0)
    # between them, the quadratic Bezier of three ordinates is the spline
    mid = 0.5 * (parameters[:-2:2] + parameters[2::2]) + 0.17 * np.diff(parameters[::2])
    x = 0.5 + 0.17
    bezier = ((1 - x) ** 2 * ordinates[:-2:2] + 2 * x * (1 - x) * ordinates[1:-1:2]
              + x * x * ordinates[2::2])
    uv = (np.full_like(mid, fixed), mid) if edge[0] == "u" else (mid, np.full_like(mid, fixed))
    np.testing.assert_allclose(bezier, spline.evaluate(*uv), atol=1e-9, rtol=0)


def test_the_sphere_s_poles_and_seam_are_found_and_the_torus_has_two_seams():
    poles = qs.edge_conditions(primitives.sphere(2.0))[0]
    assert {k: np.round(p, 12).tolist() for k, p in poles.items()} == \
        {"u0": [0.0, 0.0, 2.0], "u1": [0.0, 0.0, -2.0]}
    assert qs.edge_conditions(primitives.sphere(2.0))[1] == [("v0", "v1")]
    assert qs.edge_conditions(primitives.torus()) == ({}, [("u0", "u1"), ("v0", "v1")])
    assert qs.edge_conditions(qs.example3_surface(spans=6)) == ({}, [])


@pytest.mark.parametrize("grid", [(4, 8), (5, 3)])
def test_a_collapsed_pole_stays_collapsed_and_keeps_the_normals_on_the_surface_s_side(grid):
    """Fitted freely, the spline near a pole does not collapse and its normal turns over in a
    band along the edge (the bulbs of the sphere's exact offset); kept collapsed, Q(u0, v) is
    the pole, and its normal is on the surface's side everywhere, edges included. The seam
    v0 = v1 is closed."""
    sphere = primitives.sphere(2.0)
    u, v = dense_parameters(sphere)
    normals = sphere.normals(u, v)[0]
    if grid == (4, 8):  # a grid where the free fit turns over (-0.999 at the poles)
        free = qs.SplineSurface(qs.approximate(sphere, grid, collapse_poles=False),
                                sphere.domain)
        assert np.any(np.sum(free.normals(u, v)[0] * normals, axis=1) < 0)
    spline = qs.SplineSurface(qs.approximate(sphere, grid), sphere.domain)
    along = np.linspace(0, 1, 41)
    for edge, point in (((0.0, along), (0, 0, 2)), ((1.0, along), (0, 0, -2))):
        np.testing.assert_allclose(spline.evaluate(np.full(41, edge[0]), edge[1]),
                                   np.tile(point, (41, 1)), atol=1e-12, rtol=0)
    assert np.all(np.sum(spline.normals(u, v)[0] * normals, axis=1) > 0.5)
    np.testing.assert_allclose(spline.evaluate(along, np.zeros(41)),
                               spline.evaluate(along, np.ones(41)), atol=1e-12, rtol=0)


def test_a_constrained_fit_keeps_a_quadratic_that_meets_the_constraints():
    """A quadratic polynomial surface is in the spline space: fitted with its own boundary
    values as constraints, it is reproduced exactly (the null-space solve changes nothing
    that is already optimal)."""
    space = qs.CrissCrossSpline((3, 2), ((0, 3), (0, 2)))
    u, v = space.quadrature_points()
    values = np.column_stack([u, v, 0.3 * u * u - 0.2 * u * v + 0.1 * v * v + u])
    free = space.fit(u, v, values)
    rows, _ = space.edge_rows("u0")
    constrained = space.fit(u, v, values, (rows, rows @ free))
    np.testing.assert_allclose(constrained, free, atol=1e-10, rtol=0)


def distance_from_offset(name, points, distance):
    """Exact distance of points from the offset of the primitive sphere (radius 2) or torus
    (2, 0.5): a sphere of radius 2 + d, a torus of tube radius 0.5 + d (outward normals)."""
    if name == "sphere":
        return np.abs(np.linalg.norm(points, axis=1) - (2.0 + distance))
    ring = np.hypot(np.hypot(points[:, 0], points[:, 1]) - 2.0, points[:, 2])
    return np.abs(ring - (0.5 + distance))


@pytest.mark.parametrize("name, make, distance", [
    ("torus", lambda: primitives.torus(), 0.1),
    ("example3", lambda: qs.example3_surface(spans=4), 0.1),
    ("sphere", lambda: primitives.sphere(2.0), -0.5)])
def test_a_tolerance_chooses_a_grid_whose_exact_offset_is_within_it(name, make, distance):
    """With a tolerance, the grid is refined until the spline's exact offset A = Q + d n_Q lies
    within it of the surface's O (offset_deviations, both ways); on the sphere and torus, A at
    random parameters (not the lattice the refinement looked at) is checked against the exact
    distance from O, a sphere or torus itself."""
    surface = make()
    tolerance = 2e-3 * np.linalg.norm(np.ptp(surface.points.reshape(-1, 3), axis=0))
    triangles = qs.approximate(surface, tolerance=tolerance, distance=distance)
    assert triangles[0].meta["grid_choice"] == "tolerance"
    assert max(t.meta["offset_deviation"] for t in triangles) <= qs.REFINE_SHARE * tolerance
    coarse = qs.approximate(surface, distance=distance)
    assert len(triangles) > len(coarse)
    assert max(t.meta["offset_deviation"] for t in coarse) > tolerance
    if name == "example3":
        return
    spline = qs.SplineSurface(triangles, surface.domain)
    rng = np.random.default_rng(1)
    (u0, u1), (v0, v1) = surface.domain
    u, v = rng.uniform(u0, u1, 4000), rng.uniform(v0, v1, 4000)
    offset = spline.evaluate(u, v) + distance * spline.normals(u, v)[0]
    assert distance_from_offset(name, offset, distance).max() <= tolerance


def test_refinement_stops_where_finer_cells_do_not_help_and_meets_the_tolerance_kept_collapsed():
    """Blender's sphere fitted with its poles open deviates about as much on every grid (the
    normal turns over along the pole): the adaptive grid stops refining there instead of
    running to MAX_GRID (the offsets are flagged by their measure then). Kept collapsed, the
    same sphere meets the tolerance."""
    sphere = blender_sphere()
    tolerance = 1e-3 * np.linalg.norm(np.ptp(sphere.points.reshape(-1, 3), axis=0))
    open_poles = qs.approximate(sphere, tolerance=tolerance, distance=0.5, collapse_poles=False)
    assert max(open_poles[0].meta["grid"]) <= 12
    assert max(t.meta["offset_deviation"] for t in open_poles) > tolerance
    collapsed = qs.approximate(sphere, tolerance=tolerance, distance=0.5)
    assert max(t.meta["offset_deviation"] for t in collapsed) <= qs.REFINE_SHARE * tolerance


@pytest.mark.parametrize("grid", [(6, 8), (5, 7)])
@pytest.mark.parametrize("shape", ["torus", "sphere", "blender torus"])
def test_a_closed_surface_s_spline_is_c1_across_its_seams(shape, grid):
    """A seam is closed C1 (seam_rows), as an interior knot line is: at the two edges of a seam
    the spline has the same points and the same first derivatives (both partials), to 1e-9
    of the size; the torus has two seams, the sphere one (and two poles)."""
    surface = {"torus": primitives.torus, "sphere": lambda: primitives.sphere(2.0),
               "blender torus": blender_torus}[shape]()
    spline = qs.SplineSurface(qs.approximate(surface, grid), surface.domain)
    size = np.linalg.norm(np.ptp(surface.evaluate(*dense_parameters(surface, 21)), axis=0))
    (u0, u1), (v0, v1) = surface.domain
    along = np.linspace(0.0, 1.0, 37)
    seams = qs.edge_conditions(surface)[1]
    assert len(seams) == (1 if shape == "sphere" else 2)
    for a, b in seams:
        if a == "u0":
            sides = [(np.full(37, u), v0 + along * (v1 - v0)) for u in (u0, u1)]
        else:
            sides = [(u0 + along * (u1 - u0), np.full(37, v)) for v in (v0, v1)]
        first, second = (spline.derivatives(*side, order=1) for side in sides)
        np.testing.assert_allclose(first[:2, :2], second[:2, :2], rtol=0, atol=1e-9 * size)
