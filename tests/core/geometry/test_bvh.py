"""The triangle tree (core.geometry.bvh): its nearest points are brute force's on random meshes
(triangle soups, collapsed triangles among them), within a bound it finds exactly those nearer,
and the closest point of one triangle is nearer than every sample of the triangle."""
import numpy as np
from hypothesis import given, strategies as st

from offset_inspector.core.geometry import bvh

seeds = st.integers(0, 2 ** 31 - 1)


def random_mesh(rng, triangles):
    """A triangle soup: random vertices, random corners (repeated corners: collapsed ones)."""
    vertices = rng.normal(size=(max(3, triangles // 2), 3)) * rng.uniform(0.1, 10, size=3)
    faces = rng.integers(0, len(vertices), size=(triangles, 3))
    return vertices, faces


def brute_force(vertices, faces, points):
    """(distance, triangle) of every point to every triangle, the nearest kept."""
    corners = vertices[faces]
    m, t = len(points), len(faces)
    repeated = np.repeat(points, t, axis=0)
    closest, _ = bvh.closest_points(repeated, *(np.tile(corners[:, k], (m, 1)) for k in range(3)))
    gaps = np.linalg.norm(closest - repeated, axis=1).reshape(m, t)
    return gaps.min(axis=1), gaps


@given(seeds, st.integers(1, 300), st.integers(1, 60))
def test_the_tree_finds_the_brute_force_nearest(seed, triangles, count):
    rng = np.random.default_rng(seed)
    vertices, faces = random_mesh(rng, triangles)
    points = rng.normal(size=(count, 3)) * 5
    found = bvh.TriangleTree(vertices, faces, leaf_size=int(rng.integers(1, 9))).nearest(points)
    expected, gaps = brute_force(vertices, faces, points)
    assert np.allclose(found.distance, expected, rtol=1e-12, atol=1e-12)
    # the triangle named is one at that distance, and the point is on it, at its weights
    assert np.allclose(gaps[np.arange(count), found.triangle], expected, rtol=1e-12, atol=1e-12)
    corners = vertices[faces[found.triangle]]
    assert np.allclose(np.einsum("mk,mkc->mc", found.weights, corners), found.point, atol=1e-9)
    assert np.all(found.weights >= -1e-12) and np.allclose(found.weights.sum(axis=1), 1.0)
    assert np.allclose(np.linalg.norm(found.point - points, axis=1), found.distance)


@given(seeds, st.floats(0.01, 5.0))
def test_a_bound_keeps_exactly_the_points_nearer(seed, bound):
    rng = np.random.default_rng(seed)
    vertices, faces = random_mesh(rng, 200)
    points = rng.normal(size=(80, 3)) * 5
    found = bvh.TriangleTree(vertices, faces).nearest(points, bound=bound)
    expected, _ = brute_force(vertices, faces, points)
    inside = expected <= bound * (1 - 1e-9)
    assert np.allclose(found.distance[inside], expected[inside], rtol=1e-12)
    outside = expected > bound * (1 + 1e-9)
    assert np.all(np.isinf(found.distance[outside])) and np.all(found.triangle[outside] == -1)


@given(seeds)
def test_the_closest_point_of_a_triangle_beats_its_samples(seed):
    rng = np.random.default_rng(seed)
    a, b, c = rng.normal(size=(3, 3))
    if rng.uniform() < 0.2:
        b = a.copy()  # a collapsed triangle (an edge)
    points = rng.normal(size=(50, 3)) * 2
    closest, weights = bvh.closest_points(points, *(np.tile(x, (50, 1)) for x in (a, b, c)))
    s = rng.dirichlet(np.ones(3), size=4000)
    samples = s @ np.stack([a, b, c])
    sampled = np.linalg.norm(points[:, None] - samples[None], axis=-1).min(axis=1)
    found = np.linalg.norm(closest - points, axis=1)
    assert np.all(found <= sampled + 1e-12)
    assert np.all(weights >= -1e-12) and np.allclose(weights.sum(axis=1), 1.0)
    # the residual is normal to the triangle where the closest point is inside it
    inner = np.all(weights > 1e-6, axis=1)
    normal = np.cross(b - a, c - a)
    if np.linalg.norm(normal) > 1e-9:
        residual = points[inner] - closest[inner]
        tangential = residual - np.outer(residual @ normal, normal) / (normal @ normal)
        assert np.allclose(tangential, 0.0, atol=1e-9)


def test_a_single_triangle_and_an_empty_query():
    tree = bvh.TriangleTree([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    found = tree.nearest([[0.25, 0.25, 2.0], [2.0, 0.0, 0.0]])
    assert np.allclose(found.distance, [2.0, 1.0]) and list(found.triangle) == [0, 0]
    assert len(tree.nearest(np.zeros((0, 3))).distance) == 0
