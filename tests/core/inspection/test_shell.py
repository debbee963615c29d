"""The offset shell: a watertight solid (trimesh), prism volume of a flat patch, welded seams,
poles and shared boundaries, exact offset points, cusp masks against the analytic curvatures."""
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings, strategies as st

from offset_inspector.core.formats import bpt
from offset_inspector.core.inspection import shell
from offset_inspector.core.models import models, primitives
from offset_inspector.core.splines import differential
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
from offset_inspector.core.errors import InputError
from offset_inspector.core.splines.triangular import TriangularBezier, canonical_indices

from ...conftest import TEAPOT
from ...support import random_knots


def solid(sh, thickness):
    """The shell at `thickness` as a trimesh, vertices kept as they are (no merging)."""
    return trimesh.Trimesh(sh.vertices(thickness), sh.triangles(thickness), process=False)


def assert_closed_solid(mesh):
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume > 0  # outward orientation


def flat_patch(rng):
    """A random bicubic patch in a random plane: a smooth in-plane distortion of a grid."""
    nu, nv = int(rng.integers(4, 8)), int(rng.integers(4, 8))
    s, t = np.meshgrid(np.linspace(0, 1, nu), np.linspace(0, 1, nv), indexing="ij")
    s = s + 0.08 * np.sin(3 * t)
    t = t + 0.08 * np.sin(2 * s)
    frame, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    size = 10 ** rng.uniform(-1, 1)
    points = size * (s[..., None] * frame[0] + t[..., None] * frame[1]) + rng.normal(size=3)
    return BSplineSurface((3, 3), (random_knots(rng, 3, nu), random_knots(rng, 3, nv)), points)


def exact_area(surface, order=12):
    """Integral of |S_u x S_v| by Gauss-Legendre quadrature on every knot span."""
    nodes, weights = np.polynomial.legendre.leggauss(order)
    params = []
    for knots, p in zip(surface.knots, surface.degree):
        breaks = np.unique(knots[(knots >= knots[p]) & (knots <= knots[-p - 1])])
        mid, half = 0.5 * (breaks[1:] + breaks[:-1]), 0.5 * np.diff(breaks)
        params.append(((mid[:, None] + half[:, None] * nodes).ravel(),
                       (half[:, None] * weights).ravel()))
    (u, wu), (v, wv) = params
    ders = surface.derivatives(u, v, 1, grid=True)
    jacobian = np.linalg.norm(np.cross(ders[1, 0], ders[0, 1]), axis=-1)
    return float(wu @ jacobian @ wv)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.01, 0.5), st.sampled_from([1, -1]))
def test_flat_patch_shell_is_a_closed_prism_of_volume_area_times_thickness(seed, fraction, sign):
    rng = np.random.default_rng(seed)
    surface = flat_patch(rng)
    area = exact_area(surface)
    thickness = sign * fraction * np.sqrt(area)
    sh = shell.build([surface], thickness, resolution=6)
    mesh = solid(sh, thickness)
    assert_closed_solid(mesh)
    # every face of the surface layer is planar: the prism's volume is its area x thickness
    layer_area = mesh.area_faces[np.repeat(sh.layer, sh.sizes - 2) == 0].sum()
    assert mesh.volume == pytest.approx(layer_area * abs(thickness), rel=1e-9)
    assert mesh.volume == pytest.approx(area * abs(thickness), rel=0.02)
    # the open boundary of an mu x mv sample grid: one wall quad per boundary edge
    mu, mv = (len(np.unique(k[p:-p])) * 6 - 5 for k, p in zip(surface.knots, surface.degree))
    assert np.count_nonzero(sh.layer == 2) == 2 * (mu - 1) + 2 * (mv - 1)
    assert sh.count == mu * mv


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.05, 0.5), st.sampled_from([1, -1]))
def test_flat_triangular_patch_shell_is_a_closed_prism(seed, thickness, sign):
    """A quadratic triangle in a plane (control points: the domain points, nudged in-plane)."""
    rng = np.random.default_rng(seed)
    indices = canonical_indices(2)
    uv = indices[:, :2] / 2.0 + rng.uniform(-0.05, 0.05, (len(indices), 2))
    frame, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    patch = TriangularBezier.canonical(2, uv[:, :1] * frame[0] + uv[:, 1:] * frame[1])
    thickness *= sign
    sh = shell.build([patch], thickness, resolution=8)
    mesh = solid(sh, thickness)
    assert_closed_solid(mesh)
    layer_area = mesh.area_faces[np.repeat(sh.layer, sh.sizes - 2) == 0].sum()
    assert mesh.volume == pytest.approx(layer_area * abs(thickness), rel=1e-9)
    assert np.count_nonzero(sh.layer == 2) == 3 * 8  # one wall quad per boundary edge
    assert not sh.cusp_mask().any()  # a plane never folds


def test_bottle_shell_is_watertight_with_its_seam_bottom_and_join_welded():
    bottle = models.bottle()
    for thickness in (1.5, -1.5):
        sh = shell.build(bottle, thickness)
        mesh = solid(sh, thickness)
        assert_closed_solid(mesh)
        assert mesh.euler_number == 2  # one sphere: body + shoulder + neck walls, no seam walls
        # the walls close only the neck: one ring of quads, all at the top (z = 80)
        walls = np.repeat(sh.layer, sh.sizes - 2) == 2
        wall_z = mesh.vertices[mesh.faces[walls]][..., 2]
        assert np.allclose(wall_z[mesh.faces[walls] < sh.count], 80.0, rtol=0, atol=1e-9)
    # the collapsed bottom is one vertex, the seam and the body/shoulder join are welded
    assert np.count_nonzero(np.all(np.abs(sh.base) < 1e-9, axis=1)) == 1
    columns = 8 * shell.RESOLUTION  # 8 spans around; the seam column is welded to the first
    rows = sum(len(np.unique(s.knots[0])) - 1 for s in bottle) * shell.RESOLUTION + 1
    # the join row is shared; the bottom row is one vertex
    assert sh.count == (rows - 1) * columns + 1


def test_teapot_shell_of_32_patches_is_watertight_on_both_sides():
    """Real data: the patches' shared boundaries welded, the collapsed lid top and bottom
    welded, the handle's and spout's open ends walled."""
    patches = bpt.read(TEAPOT)
    sh = shell.build(patches, 0.05, resolution=4)
    for thickness in (0.05, -0.05):
        assert_closed_solid(solid(sh, thickness))
    # free boundaries, 4 samples per span: the body's and the lid's rims (4 patches each), the
    # spout's base and tip, the handle's two ends (2 patches each)
    assert np.count_nonzero(sh.layer == 2) == 2 * 4 * 4 + 4 * 2 * 4
    # every join of the teapot is smooth; the handle's lower end touches the body at one
    # point (-2, 0, 0.9) without sharing an edge: not welded, so no crease there
    assert sh.normal_spread_deg.max() < 1e-6
    assert np.count_nonzero(np.linalg.norm(sh.base - [-2.0, 0.0, 0.9], axis=1) < 1e-9) == 2


def test_surfaces_touching_at_a_corner_only_are_not_welded():
    knots = [0, 0, 1, 1]
    def square(x, y):  # the unit square [x, x + 1] x [y, y + 1] in the plane z = 0
        return BSplineSurface((1, 1), (knots, knots),
                              [[[x, y, 0], [x, y + 1, 0]], [[x + 1, y, 0], [x + 1, y + 1, 0]]])
    low, high = square(-1, -1), square(0, 0)  # they touch at the origin only
    sh = shell.build([low, high], 0.1, resolution=4)
    assert sh.count == 2 * 25 and np.count_nonzero(sh.layer == 2) == 2 * 16
    mesh = solid(sh, 0.1)
    assert_closed_solid(mesh)
    assert mesh.volume == pytest.approx(2 * 0.1, rel=1e-12)
    assert mesh.euler_number == 4  # two separate closed boxes, no shared vertex


def test_welded_normals_agree_at_g1_joins_and_spread_at_a_crease():
    bottle = models.bottle()
    assert shell.build(bottle, 1.0).normal_spread_deg.max() < 1e-6  # seam, pole, G1 join
    # two flat bilinear sheets meeting at a right angle along x = 0 (a crease of 90 degrees)
    knots = [0, 0, 1, 1]
    floor = BSplineSurface((1, 1), (knots, knots),
                           [[[-1, 0, 0], [-1, 1, 0]], [[0, 0, 0], [0, 1, 0]]])
    wall = BSplineSurface((1, 1), (knots, knots), [[[0, 0, 0], [0, 1, 0]], [[0, 0, 1], [0, 1, 1]]])
    sh = shell.build([floor, wall], 0.1, resolution=4)
    on_crease = np.abs(sh.base[:, 0]) + np.abs(sh.base[:, 2]) < 1e-12
    assert on_crease.sum() == 5  # welded: one row of 4 + 1 samples
    assert np.allclose(sh.normal_spread_deg[on_crease], 45.0, rtol=0, atol=1e-9)
    assert np.allclose(sh.normal_spread_deg[~on_crease], 0.0, rtol=0, atol=1e-9)
    assert_closed_solid(solid(sh, 0.1))


def test_body_alone_is_walled_at_its_open_top_only():
    body = models.bottle()[0]
    sh = shell.build([body], 2.0)
    mesh = solid(sh, 2.0)
    assert_closed_solid(mesh)
    walls = np.repeat(sh.layer, sh.sizes - 2) == 2
    surface_corners = mesh.faces[walls][mesh.faces[walls] < sh.count]
    assert np.allclose(mesh.vertices[surface_corners][:, 2], 50.0, rtol=0, atol=1e-9)


def test_torus_shell_is_two_closed_tori_without_walls():
    sh = shell.build([primitives.torus(2.0, 0.5)], 0.2)
    assert not np.any(sh.layer == 2)
    mesh = solid(sh, 0.2)
    assert_closed_solid(mesh)
    assert mesh.euler_number == 0
    layer = np.repeat(sh.layer, sh.sizes - 2)
    for index in (0, 1):  # each layer is a closed torus on its own
        part = trimesh.Trimesh(mesh.vertices, mesh.faces[layer == index], process=False)
        assert part.is_watertight and part.euler_number == 0


def test_sphere_offset_vertices_lie_on_the_offset_sphere():
    radius = 3.0
    sh = shell.build([primitives.sphere(radius)], 0.7)
    assert np.allclose(np.linalg.norm(sh.base, axis=1), radius, rtol=0, atol=1e-12)
    assert np.allclose(np.linalg.norm(sh.offset_vertices(-1.1), axis=1), radius - 1.1,
                       rtol=0, atol=1e-12)
    assert np.count_nonzero(np.abs(np.abs(sh.base[:, 2]) - radius) < 1e-12) == 2  # poles welded
    assert_closed_solid(solid(sh, 0.7))
    assert_closed_solid(solid(sh, -0.7))


def test_move_gives_the_vertices_of_a_shell_built_at_the_new_thickness():
    surfaces = models.bottle()
    sh = shell.build(surfaces, 1.0)
    out = sh.vertices()
    for thickness in (2.5, -0.75, 1e-3):
        moved = sh.move(thickness, out=out)
        assert moved is out
        rebuilt = shell.build(surfaces, thickness)
        assert np.array_equal(rebuilt.faces_flat, sh.faces_flat)
        assert np.allclose(moved, rebuilt.vertices(), rtol=0, atol=1e-12)
        assert_closed_solid(solid(sh, thickness))


def test_sphere_cusps_everywhere_beyond_the_radius_inwards_and_nowhere_below():
    radius = 2.0
    sh = shell.build([primitives.sphere(radius)], 1.0)
    # outward normals: k = -1/r, the offset at d folds where d * (-1/r) >= 1
    assert np.allclose(sh.cusp_indicator(-1.2 * radius), 1.2, rtol=0, atol=1e-6)
    assert sh.cusp_mask(-1.05 * radius).all()
    assert not sh.cusp_mask(-0.95 * radius).any()
    assert not sh.cusp_mask(5 * radius).any()


@pytest.mark.parametrize("thickness", [-0.6, -0.45, 1.2, 1.7, 2.6])
def test_torus_cusp_indicator_matches_the_analytic_principal_curvatures(thickness):
    major, minor = 2.0, 0.5
    sh = shell.build([primitives.torus(major, minor)], thickness)
    cos_theta = (np.hypot(sh.base[:, 0], sh.base[:, 1]) - major) / minor
    tube = -1.0 / minor                                # around the tube
    ring = -cos_theta / (major + minor * cos_theta)    # around the axis
    expected = np.maximum(thickness * tube, thickness * ring)
    assert np.allclose(sh.cusp_indicator()[:sh.count], expected, rtol=0, atol=1e-6)
    mask = sh.cusp_mask()[:sh.count]
    differs = mask != (expected >= 1.0)
    assert np.all(np.abs(expected[differs] - 1.0) < 1e-6)
    if thickness < -minor:
        assert mask.all()
    elif thickness < 0:
        assert not mask.any()
    else:  # outwards the ring folds near the inner equator only, past d = major - minor
        assert mask.any() == (thickness > major - minor) and not mask.all()


def test_bad_input_is_refused_with_a_clear_message():
    with pytest.raises(InputError, match="thickness"):
        shell.build([primitives.sphere()], float("nan"))
    with pytest.raises(InputError, match="no surface"):
        shell.build([], 1.0)
    with pytest.raises(InputError, match="needs a surface"):
        shell.build([primitives.circle()], 1.0)


def test_a_trimmed_surface_has_the_exact_curvatures_of_its_own_vertices():
    """A trimmed mesh is not the parameter grid (its vertices run along the trim loop too):
    every vertex gets the principal curvatures of the surface at that vertex's (u, v)."""
    rng = np.random.default_rng(3)
    grid = np.stack(np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 5), indexing="ij"), -1)
    points = np.concatenate([grid, 0.3 * rng.normal(size=(6, 5, 1))], axis=2)
    knots = (random_knots(rng, 3, 6), random_knots(rng, 2, 5))
    surface = BSplineSurface((3, 2), knots, points)
    corners = np.array([[0.2, 0.15], [0.85, 0.3], [0.7, 0.9], [0.1, 0.6]])
    surface.trims = [[BSplineCurve(1, [0, 0, 1, 1], [a, b])
                      for a, b in zip(corners, np.roll(corners, -1, axis=0))]]
    mesh, (kmin, kmax), uv = shell.sample_surface(surface, 4)
    assert mesh.faces.shape[1] == 3 and len(mesh.vertices) != 5 * 4 * 5  # not the grid
    ders = surface.derivatives(uv[:, 0], uv[:, 1], 2)
    _, _, want_min, want_max = differential.curvatures(ders, mesh.normals)
    assert np.allclose(kmin, want_min, rtol=1e-9, atol=1e-9)
    assert np.allclose(kmax, want_max, rtol=1e-9, atol=1e-9)
