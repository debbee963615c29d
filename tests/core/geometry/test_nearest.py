"""The one nearest-point solver (core.geometry.nearest): foot points on random B-spline surfaces
and on
exact shapes (sphere, torus), of S and of its exact offset S + d N: the residual is normal to
the surface at interior feet, the distance never exceeds the start's, and the result is the
one a dense brute-force search finds, within its resolution."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.geometry import nearest
from offset_inspector.core.inspection import diagnostics
from offset_inspector.core.models import primitives
from offset_inspector.core.splines import differential
from offset_inspector.core.splines.bspline import BSplineSurface

from ...support import random_surface

DENSE = 161  # per direction: the brute-force grid


def size_of(surface):
    return float(np.linalg.norm(np.ptp(surface.points.reshape(-1, 3), axis=0)))


def dense_search(surface, points, distance=0.0, n=DENSE):
    """(distance from each point to the nearest node of an n x n grid of S + d N, the node's
    parameters, the grid's resolution: its largest cell diagonal, which bounds how much
    farther the nearest node can be than the nearest point of the surface)."""
    (u0, u1), (v0, v1) = surface.domain
    u, v = np.linspace(u0, u1, n), np.linspace(v0, v1, n)
    grid = nearest.offset_points(surface, distance, u, v, grid=True)
    diagonal = max(np.linalg.norm(grid[1:, 1:] - grid[:-1, :-1], axis=-1).max(),
                   np.linalg.norm(grid[1:, :-1] - grid[:-1, 1:], axis=-1).max())
    flat = grid.reshape(-1, 3)
    gap = np.linalg.norm(points[:, None, :] - flat[None], axis=-1)
    best = np.argmin(gap, axis=1)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    return gap[np.arange(len(points)), best], np.column_stack([uu.ravel(), vv.ravel()])[best], \
        diagonal


def offset_tangents(surface, uv, distance):
    """(O_u, O_v) of O = S + d N (differential.normal_derivatives)."""
    ders = surface.derivatives(uv[:, 0], uv[:, 1], 2)
    _, n_u, n_v = differential.normal_derivatives(ders)
    return ders[1, 0] + distance * n_u, ders[0, 1] + distance * n_v


def smooth_inside(surface, uv, offset=False, margin=1e-4):
    """Feet inside the domain and off the knot lines where S (S + d N: the normal too) is only
    C0 (knots of multiplicity p, p - 1 for the offset), where the residual must be normal to
    the surface."""
    ok = np.ones(len(uv), bool)
    for axis, p in enumerate(surface.degree):
        knots = surface.knots[axis]
        lo, hi = surface.domain[axis]
        ok &= (uv[:, axis] > lo + margin) & (uv[:, axis] < hi - margin)
        inner, counts = np.unique(knots[(knots > lo) & (knots < hi)], return_counts=True)
        for knot in inner[counts >= p - int(offset)]:
            ok &= np.abs(uv[:, axis] - knot) > margin
    return ok


def assert_normal_residual(points, feet_points, tangents, scale, tolerance=1e-8):
    for tangent in tangents:
        length = np.linalg.norm(tangent, axis=1)
        residual = np.einsum("ij,ij->i", feet_points - points, tangent)
        assert np.all(np.abs(residual) <= tolerance * scale * length)


# ---------------------------------------------------------------- random B-spline surfaces

@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.sampled_from([0.0, 0.01, -0.01]))
def test_random_surfaces_agree_with_a_dense_search(seed, relative_distance):
    """Random points near S (near O = S + d N), started at the nearest node of a dense grid:
    never farther than that node, no nearer than the surface can be (the node's distance less
    the grid's resolution), and, at interior feet, the residual normal to the surface."""
    rng = np.random.default_rng(seed)
    surface = random_surface(rng, (3, 3), rational=bool(rng.integers(2)), extra=3)
    size = size_of(surface)
    distance = relative_distance * size
    u, v = rng.uniform(0, 1, (2, 30))
    # near O (Gauss-Newton converges fast where the residual is small against O's radii of
    # curvature: the measures' case), anywhere around S
    spread = 0.05 if distance == 0.0 else 0.002
    points = nearest.offset_points(surface, distance, u, v) + rng.normal(0, spread * size, (30, 3))
    dense, start, resolution = dense_search(surface, points, distance)
    found, feet = nearest.distances(surface, points, start, distance, settle=nearest.SETTLE)
    assert np.all(found <= dense * (1 + 1e-12) + 1e-15 * size)
    assert np.all(found >= dense - resolution)
    np.testing.assert_allclose(
        found, np.linalg.norm(nearest.offset_points(surface, distance, *feet.T) - points, axis=1),
        rtol=1e-12, atol=1e-15 * size)
    inside = smooth_inside(surface, feet, offset=distance != 0.0)
    if distance != 0.0:  # O regular there (no fold, no pole): |d k| well below 1
        k = diagnostics.curvature(diagnostics.evaluate(surface, feet[:, 0], feet[:, 1]))
        inside &= np.maximum(np.abs(distance * k[2]), np.abs(distance * k[3])) < 0.5
    tangents = offset_tangents(surface, feet[inside], distance)
    assert_normal_residual(points[inside], nearest.offset_points(
        surface, distance, *feet[inside].T), tangents, size)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2 ** 32 - 1))
def test_a_point_along_the_normal_projects_back_to_its_foot(seed):
    """A point p = S(u, v) + h N(u, v), h well below the radius of curvature there, projects
    back to its foot (distance |h|), or to a nearer point where the surface curves back
    (rarely, on random rational surfaces); either way never farther, and a stationary point of
    the distance."""
    rng = np.random.default_rng(seed)
    surface = random_surface(rng, (3, 3), rational=bool(rng.integers(2)), extra=2)
    u, v = rng.uniform(0.2, 0.8, (2, 40))
    normals, degenerate = surface.normals(u, v)[:2]
    _, _, kmin, kmax = differential.curvatures(surface.derivatives(u, v, 2))
    height = 0.01 / (np.maximum(np.abs(kmin), np.abs(kmax)) + 1e-9) * rng.uniform(-1, 1, 40)
    ok = ~degenerate
    points = surface.evaluate(u, v)[ok] + height[ok, None] * normals[ok]
    guess = np.column_stack([u, v])[ok] + rng.uniform(-1e-3, 1e-3, (ok.sum(), 2))
    found, params = nearest.distances(surface, points, guess, settle=nearest.SETTLE)
    depth = np.abs(height[ok])
    start = np.linalg.norm(surface.evaluate(*np.clip(guess, 0, 1).T) - points, axis=1)
    assert np.all(found <= start * (1 + 1e-12))
    assert np.all(found <= depth * (1 + 1e-9) + 1e-15)
    assert np.mean(np.abs(found - depth) <= 1e-9 * depth) >= 0.9
    ders = surface.derivatives(params[:, 0], params[:, 1], 1)
    inside = smooth_inside(surface, params)
    assert_normal_residual(points[inside], ders[0, 0][inside],
                           (ders[1, 0][inside], ders[0, 1][inside]), np.abs(surface.points).max())


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_feet_on_the_exact_offset_recover_the_base_parameters(seed):
    rng = np.random.default_rng(seed)
    surface = random_surface(rng, (3, 3), rational=bool(rng.integers(2)))
    size = size_of(surface)
    u, v = rng.uniform(0.2, 0.8, (2, 40))
    d = 0.01 * size * rng.choice([-1.0, 1.0])
    ev = diagnostics.evaluate(surface, u, v)
    # started near (random rational nets have near-singular spots where the offset turns
    # fast: from farther away Gauss-Newton may settle in another local minimum of |O - P|)
    start = np.column_stack([u, v]) + rng.uniform(-2e-4, 2e-4, (40, 2))
    found = nearest.footpoints(surface, ev.points + d * ev.normals, start=start, distance=d)
    # the offset points lie on S + d N exactly: the residual vanishes at the parameters found
    # (the same ones unless the offset folds over itself there, which this test skips)
    k = diagnostics.curvature(ev)
    regular = np.maximum(np.abs(d * k[2]), np.abs(d * k[3])) < 0.5
    back = diagnostics.evaluate(surface, found[:, 0], found[:, 1])
    residual = np.linalg.norm(back.points + d * back.normals - ev.points - d * ev.normals, axis=1)
    assert np.all(residual[regular] <= 1e-9 * size)
    assert np.allclose(found[regular], np.column_stack([u, v])[regular], atol=1e-7)


# ---------------------------------------------------------------- exact shapes

def spread(distance):
    """(low, high) factors of the radius of S + d N the points lie at: anywhere for S, near
    the offset for d != 0 (its Gauss-Newton converges at the rate |O - P| / O's radius of
    curvature: the measures' case, a point within a tolerance of O)."""
    return (0.3, 2.5) if distance == 0.0 else (0.9, 1.1)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.floats(0.3, 3.0), st.sampled_from([0.0, 0.4, -0.3]))
def test_the_nearest_point_of_a_sphere_is_r_p_over_p(seed, radius, relative_distance):
    """The foot of p on the sphere of radius r is r p / |p|; on its offset S + d N (a sphere of
    radius r + d), at the same parameters, at distance ||p| - (r + d)|; from the solver's own
    seed grid (no start), poles and seam included (points near the offset, `spread`)."""
    rng = np.random.default_rng(seed)
    sphere = primitives.sphere(radius)
    d = relative_distance * radius
    direction = rng.normal(size=(60, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    direction[:2] = [(0, 0, 1), (0, 0, -1)]  # over the poles
    points = direction * (radius + d) * rng.uniform(*spread(d), (60, 1))
    feet = nearest.footpoints(sphere, points, distance=d)
    found = nearest.offset_points(sphere, d, *feet.T)
    np.testing.assert_allclose(found, (radius + d) * direction, rtol=0, atol=1e-7 * radius)
    np.testing.assert_allclose(sphere.evaluate(*feet.T), radius * direction, rtol=0,
                               atol=1e-7 * radius)
    dist, _ = nearest.distances(sphere, points, feet, d)
    np.testing.assert_allclose(dist, np.abs(np.linalg.norm(points, axis=1) - (radius + d)),
                               rtol=0, atol=1e-12 * radius)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.sampled_from([0.0, 0.2, -0.3]))
def test_the_nearest_point_of_a_torus_is_on_the_tube_circle_towards_p(seed, d):
    """Torus of radii R (core circle), a: the foot of p lies on the tube circle through the core
    point c = R (p_x, p_y, 0) / |(p_x, p_y)|, at c + a (p - c) / |p - c|; on the offset (tube
    radius a + d) at c + (a + d) (p - c) / |p - c|."""
    rng = np.random.default_rng(seed)
    major, minor = 2.0, 0.5
    torus = primitives.torus(major, minor)
    angle, tube = rng.uniform(0, 2 * np.pi, (2, 60))
    lift = rng.uniform(*spread(d), 60) * (minor + d)  # from the core circle, inside and out
    core = major * np.column_stack([np.cos(angle), np.sin(angle), np.zeros(60)])
    out = np.column_stack([np.cos(angle) * np.cos(tube), np.sin(angle) * np.cos(tube),
                           np.sin(tube)])
    points = core + lift[:, None] * out
    feet = nearest.footpoints(torus, points, distance=d)
    np.testing.assert_allclose(nearest.offset_points(torus, d, *feet.T), core + (minor + d) * out,
                               rtol=0, atol=1e-7)
    dist, _ = nearest.distances(torus, points, feet, d)
    np.testing.assert_allclose(dist, np.abs(lift - (minor + d)), rtol=0, atol=1e-12)


def test_a_point_family_is_each_point_on_its_own_surface():
    """PerPoint (pair's patches): each point against its own Bezier patch gives what the patch
    alone gives."""
    rng = np.random.default_rng(4)
    knots = np.r_[[0.0] * 4, [1.0] * 4]
    patches = [BSplineSurface((3, 3), (knots, knots), rng.normal(size=(4, 4, 3)))
               for _ in range(3)]
    owner = rng.integers(0, 3, 90)
    start = rng.uniform(0, 1, (90, 2))
    points = rng.normal(size=(90, 3))

    def derivatives(index, u, v, order):
        out = np.empty((order + 1, order + 1, len(index), 3))
        for k, patch in enumerate(patches):  # loop over the three patches
            mine = owner[index] == k
            out[:, :, mine] = patch.derivatives(u[mine], v[mine], order)
        return out
    family, _ = nearest.distances(nearest.PerPoint(derivatives), points, start)
    for k, patch in enumerate(patches):
        alone, _ = nearest.distances(patch, points[owner == k], start[owner == k])
        np.testing.assert_allclose(family[owner == k], alone, rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError):
        nearest.footpoints(nearest.PerPoint(derivatives), points)


def test_feet_on_a_triangular_patch_and_its_offset():
    """Triangular patches (the exact method's pieces and triangles) are measured too: their
    derivatives take no grid keyword. The foot of a point above a flat triangle is below it."""
    from offset_inspector.core.splines.triangular import TriangularBezier
    flat = TriangularBezier.canonical(2, [[1, 0, 0], [0.5, 0.5, 0], [0, 1, 0], [0.5, 0, 0],
                                          [0, 0.5, 0], [0, 0, 0]], name="flat")
    points = np.array([[0.2, 0.3, 0.5], [0.1, 0.1, -0.2]])
    for distance in (0.0, 0.1):
        feet = nearest.footpoints(flat, points, start=np.array([[0.3, 0.3], [0.3, 0.3]]),
                                  distance=distance)
        np.testing.assert_allclose(flat.evaluate(feet[:, 0], feet[:, 1])[:, :2], points[:, :2],
                                   atol=1e-9)
