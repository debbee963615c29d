"""The distance from points to a set of exact surfaces (core.geometry.surface_distance): on
spheres it is exactly | |p - c| - r | of the nearest one (the mesh's chord error refined away
by Newton), the foot is on the surface it names, and a bound leaves the farther points out."""
import numpy as np
from hypothesis import given, strategies as st

from offset_inspector.core.geometry import surface_distance
from offset_inspector.core.models import primitives
from offset_inspector.core.splines.bspline import BSplineSurface


def moved(surface, shift, name):
    return BSplineSurface(surface.degree, surface.knots, surface.points + shift,
                          surface.weights, name=name)


def sample_lines(surface, per_span=4):
    return tuple(np.unique(np.concatenate([np.linspace(a, b, per_span + 1) for a, b in
                                           zip(np.unique(k)[:-1], np.unique(k)[1:])]))
                 for k in surface.knots)


@given(st.integers(0, 2 ** 31 - 1))
def test_the_distance_to_two_spheres_is_exact(seed):
    rng = np.random.default_rng(seed)
    centres = np.array([[0.0, 0.0, 0.0], [3.0, 0.5, 0.0]])
    radii = np.array([1.0, 0.7])
    spheres = [moved(primitives.sphere(r), c, f"s{i}")
               for i, (r, c) in enumerate(zip(radii, centres))]
    query = surface_distance.SurfaceDistance(
        spheres, surface_distance.grid_mesh(spheres, [sample_lines(s) for s in spheres]))
    points = rng.uniform([-2, -2, -2], [5, 2, 2], size=(200, 3))
    exact = np.abs(np.linalg.norm(points[:, None] - centres[None], axis=-1) - radii)
    found = query.distances(points)
    assert np.allclose(found.distance, exact.min(axis=1), atol=1e-9)
    # the foot lies on the surface named, at the distance reported
    feet = np.array([spheres[s].evaluate(np.array([u]), np.array([v]))[0]
                     for s, (u, v) in zip(found.surface, found.uv)])
    assert np.allclose(np.linalg.norm(feet - points, axis=1), found.distance, atol=1e-12)
    bounded = query.distances(points, bound=0.3)
    far = exact.min(axis=1) > 0.3 + query.sag  # (the mesh lies within sag of the spheres)
    assert np.all(np.isinf(bounded.distance[far])) and np.all(bounded.surface[far] == -1)
    near = exact.min(axis=1) < 0.3 - query.sag
    assert np.allclose(bounded.distance[near], exact.min(axis=1)[near], atol=1e-9)


def test_grid_quads_wind_counter_clockwise_over_the_grid():
    quads = surface_distance.grid_quads(3, 4)
    assert quads.shape == (6, 4) and list(quads[0]) == [0, 4, 5, 1]
    assert np.array_equal(np.unique(quads), np.arange(12))


def test_surfaces_with_no_triangle_are_near_nothing():
    # a mesh of no triangle (a base trimmed away whole): every distance inf, no surface
    sphere = primitives.sphere(1.0)
    empty = surface_distance.SurfaceMesh(np.zeros((0, 3)), np.zeros((0, 3), int),
                                         np.zeros((0, 2)), np.zeros(0, int))
    found = surface_distance.SurfaceDistance([sphere], empty).distances(np.zeros((4, 3)))
    assert np.all(np.isinf(found.distance)) and np.all(found.surface == -1)
