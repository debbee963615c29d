"""Fitting tools for offset approximations (core/methods/fitting.py): exact offset data, Hermite and
least-squares bicubic patches, Newton distances."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.geometry import nearest
from offset_inspector.core.methods import fitting
from offset_inspector.core.models import primitives
from offset_inspector.core.splines import bezier
from offset_inspector.core.formats.bpt import bezier_knots
from offset_inspector.core.splines.bspline import BSplineSurface
from offset_inspector.core.splines.differential import curvatures
from offset_inspector.core.errors import InputError

from ...support import random_surface

RADIUS, DISTANCE = 2.0, 0.75


def random_patch(rng):
    grid = np.stack(np.meshgrid(np.arange(4.0), np.arange(4.0), indexing="ij"), -1)
    return np.concatenate([grid, np.zeros((4, 4, 1))], -1) + 0.4 * rng.normal(size=(4, 4, 3))


def test_cubic_bernstein_derivatives_are_the_derivatives():
    t = np.linspace(0, 1, 11)
    b = fitting.bernstein(t, 2)
    np.testing.assert_allclose(b[0].sum(axis=1), 1.0, rtol=0, atol=1e-15)
    h = 1e-6
    for k in (1, 2):
        numeric = (fitting.bernstein(t + h, k - 1)[k - 1]
                   - fitting.bernstein(t - h, k - 1)[k - 1]) / (2 * h)
        np.testing.assert_allclose(b[k], numeric, rtol=0, atol=1e-6)
    np.testing.assert_allclose(b[0], bezier.evaluate(np.eye(4), t), rtol=0, atol=1e-15)


def test_offset_derivatives_of_a_sphere_are_the_scaled_sphere_derivatives():
    # the offset of a sphere about the origin is the sphere scaled by (R + d) / R: its
    # derivatives, twist included, are the sphere's scaled alike
    sphere = primitives.sphere(RADIUS)
    rng = np.random.default_rng(1)
    u, v = rng.uniform(0.05, 0.95, 200), rng.uniform(0, 1, 200)
    o, ou, ov, ouv = fitting.offset_derivatives(sphere, DISTANCE, u, v)
    ders = sphere.derivatives(u, v, 2)
    scale = (RADIUS + DISTANCE) / RADIUS
    for got, want in ((o, ders[0, 0]), (ou, ders[1, 0]), (ov, ders[0, 1]), (ouv, ders[1, 1])):
        np.testing.assert_allclose(got, scale * want, rtol=0, atol=1e-11)
    np.testing.assert_allclose(fitting.offset_points(sphere, DISTANCE, u, v), o, rtol=0, atol=1e-12)


@settings(max_examples=15)
@given(st.integers(0, 2**32 - 1))
def test_offset_twist_matches_central_differences(seed):
    rng = np.random.default_rng(seed)
    surface = random_surface(rng, (3, 3), rational=bool(seed % 2))
    u, v = rng.uniform(0.2, 0.8, 20), rng.uniform(0.2, 0.8, 20)
    o, ou, ov, ouv = fitting.offset_derivatives(surface, 0.1, u, v)
    h = 1e-5
    def o_u(du, dv):
        return fitting.offset_derivatives(surface, 0.1, u + du, v + dv)[1]
    numeric = (o_u(0, h) - o_u(0, -h)) / (2 * h)
    scale = np.abs(ouv).max() + np.abs(ou).max()
    ok = np.linalg.norm(numeric - ouv, axis=1) <= 1e-5 * scale
    assert ok.mean() > 0.9  # a random surface may have a near-singular normal at a point


@settings(max_examples=20)
@given(st.integers(0, 2**32 - 1))
def test_hermite_patches_of_a_bicubic_reproduce_it(seed):
    # bicubic Hermite interpolation is exact for bicubics: corner data of S itself (d = 0)
    rng = np.random.default_rng(seed)
    points = random_patch(rng)
    source = BSplineSurface((3, 3), (bezier_knots(3), bezier_knots(3)), points)
    bu, bv = np.sort(np.r_[0, rng.uniform(0, 1, 2), 1]), np.sort(np.r_[0, rng.uniform(0, 1, 1), 1])
    uu, vv = (a.ravel() for a in np.meshgrid(bu, bv, indexing="ij"))
    corner = tuple(d.reshape(len(bu), len(bv), 3)
                   for d in fitting.offset_derivatives(source, 0.0, uu, vv))
    # d = 0: the offset data are the surface's own (O = S, O_u = S_u, ...)
    net = fitting.hermite_nets(corner, np.diff(bu), np.diff(bv))
    result = fitting.net_surface(net, bu, bv, "hermite")
    u, v = rng.uniform(0, 1, 100), rng.uniform(0, 1, 100)
    np.testing.assert_allclose(result.evaluate(u, v), source.evaluate(u, v), rtol=0, atol=1e-12)


def test_end_tangent_cubics_reproduce_cubics_from_their_samples():
    rng = np.random.default_rng(2)
    curves = rng.normal(size=(5, 4, 3))
    t = np.linspace(0.1, 0.9, 7)
    samples = np.stack([bezier.evaluate(c, t) for c in curves])
    # the end tangent directions, scaled arbitrarily: only their direction is kept
    d0 = (curves[:, 1] - curves[:, 0]) * rng.uniform(0.5, 2, (5, 1))
    d3 = (curves[:, 3] - curves[:, 2]) * rng.uniform(0.5, 2, (5, 1))
    fitted = fitting.end_tangent_cubics(t, samples, curves[:, 0], curves[:, 3], d0, d3)
    np.testing.assert_allclose(fitted, curves, rtol=0, atol=1e-10)


def test_inner_points_reproduce_a_patch_from_its_boundary_and_samples():
    rng = np.random.default_rng(3)
    patches = np.stack([random_patch(rng) for _ in range(4)])
    su, sv = (a.ravel() for a in np.meshgrid(np.linspace(0.1, 0.9, 5), np.linspace(0.1, 0.9, 5),
                                             indexing="ij"))
    points = np.stack([bezier.evaluate_patch(p, su, sv) for p in patches])
    scrambled = patches.copy()
    scrambled[:, 1:3, 1:3] += rng.normal(size=(4, 2, 2, 3))
    np.testing.assert_allclose(fitting.inner_points(scrambled, su, sv, points), patches,
                               rtol=0, atol=1e-10)


def test_patch_view_and_net_surface_agree_with_each_patch():
    rng = np.random.default_rng(4)
    net = rng.normal(size=(7, 10, 3))
    bu, bv = np.array([0.0, 0.3, 1.0]), np.array([0.0, 0.5, 0.6, 1.0])
    surface = fitting.net_surface(net, bu, bv, "net")
    patches = fitting.patch_view(net, 2, 3)
    s, t = rng.uniform(0, 1, 30), rng.uniform(0, 1, 30)
    for i in range(2):
        for j in range(3):
            u, v = bu[i] + s * (bu[i + 1] - bu[i]), bv[j] + t * (bv[j + 1] - bv[j])
            np.testing.assert_allclose(surface.evaluate(u, v),
                                       bezier.evaluate_patch(patches[i, j], s, t),
                                       rtol=0, atol=1e-12)


def test_newton_distances_to_a_sphere_are_exact():
    sphere = primitives.sphere(RADIUS)
    rng = np.random.default_rng(5)
    u, v = rng.uniform(0.05, 0.95, 300), rng.uniform(0, 1, 300)
    lift = rng.uniform(-0.5, 0.5, 300)
    normals, _, ders = sphere.normals(u, v)
    points = ders[0, 0] + lift[:, None] * normals
    # start a little away from the foot point: Newton finds it
    dist, feet = nearest.distances(sphere, points, np.clip(np.column_stack([u + 0.02, v - 0.02]),
                                                           0, 1))
    fu, fv = feet.T
    np.testing.assert_allclose(dist, np.abs(lift), rtol=0, atol=1e-10)
    # the foot point to the square root of the distance's accuracy (a minimum is flat)
    np.testing.assert_allclose(sphere.evaluate(fu, fv) + lift[:, None] * normals, points,
                               rtol=0, atol=1e-7)


def test_offset_error_of_the_exact_sphere_offset_is_zero_and_of_the_sphere_d():
    sphere = primitives.sphere(RADIUS)
    grown = BSplineSurface(sphere.degree, sphere.knots,
                           sphere.points * (RADIUS + DISTANCE) / RADIUS, sphere.weights)
    assert fitting.offset_error(grown, sphere, DISTANCE, grid=31) < 1e-10
    np.testing.assert_allclose(fitting.offset_error(sphere, sphere, DISTANCE, grid=31),
                               DISTANCE, rtol=1e-9)


# ---------------------------------------------------------------- the error, both ways

def plane(heights, name="plane", x_scale=1.0):
    """The bicubic Bezier patch over [0, x_scale] x [0, 1] (x = x_scale u, y = v by linear
    precision) with the control heights (4, 4)."""
    grid = np.stack(np.meshgrid(np.linspace(0, x_scale, 4), np.linspace(0, 1, 4),
                                indexing="ij"), -1)
    points = np.concatenate([grid, np.asarray(heights, float)[..., None]], -1)
    return BSplineSurface((3, 3), (bezier_knots(3), bezier_knots(3)), points, name=name)


@settings(max_examples=10, deadline=None)
@given(st.floats(0.5, 5.0), st.floats(-0.4, 2.0),
       st.floats(-0.2, 0.2).filter(lambda e: abs(e) > 1e-3))
def test_a_sphere_grown_by_e_beyond_its_offset_reads_e_both_ways(radius, distance, excess):
    """The offset of a sphere of radius R at d is the sphere of radius R + d; a result of radius
    R + d + e is |e| from it both ways, everywhere (poles included)."""
    distance, excess = distance * radius, excess * radius
    sphere = primitives.sphere(radius)
    grown = BSplineSurface(sphere.degree, sphere.knots,
                           sphere.points * (radius + distance + excess) / radius, sphere.weights)
    measured = fitting.offset_distances(grown, sphere, distance, grid=41)
    np.testing.assert_allclose(measured.to_offset, abs(excess), rtol=0, atol=1e-9 * radius)
    np.testing.assert_allclose(measured.from_offset, abs(excess), rtol=0, atol=1e-9 * radius)
    meta = measured.meta()
    assert meta["max_error"] == pytest.approx(abs(excess), abs=1e-9 * radius)
    assert meta["error_measure"] == "sampled"


def test_a_result_covering_half_the_offset_reads_the_missing_half_from_the_offset():
    """The offset of the unit square at d = 0.5 is the square lifted by 0.5; a result covering
    only its half x <= 1/2 lies on the offset (0 from result to offset), but the offset's far
    edge x = 1 is 1/2 from it (offset -> result)."""
    source = plane(np.zeros((4, 4)))
    half = plane(np.full((4, 4), 0.5), x_scale=0.5)
    measured = fitting.offset_distances(half, source, 0.5)
    assert measured.max_to_offset < 1e-12
    assert measured.max_from_offset == pytest.approx(0.5, abs=1e-12)
    assert measured.max_error == measured.max_from_offset
    # every exact offset point beyond x = 1/2 reads its distance to the result's edge (with
    # a tolerance of 0 every sample is refined, none keeps its same-parameter bound)
    measured = fitting.offset_distances(half, source, 0.5, tolerance=0.0)
    x = fitting.offset_points(source, 0.5, measured.offset_uv[:, 0], measured.offset_uv[:, 1])[:, 0]
    np.testing.assert_allclose(measured.from_offset, np.maximum(x - 0.5, 0.0), rtol=0, atol=1e-12)


@settings(max_examples=10, deadline=None)
@given(st.floats(0.01, 1.0), st.floats(0.05, 2.0))
def test_a_tilted_plane_reads_its_two_different_directions(slope, distance):
    """A result z = d + c x over the square, the offset z = d: from the result's corner x = 1 to
    the offset c (straight down), from the offset's edge x = 1 to the tilted plane c / sqrt(1 +
    c^2) (along the tilted normal)."""
    source = plane(np.zeros((4, 4)))
    tilted = plane(distance + slope * np.linspace(0, 1, 4)[:, None] * np.ones((1, 4)))
    measured = fitting.offset_distances(tilted, source, distance, grid=21)
    assert measured.max_to_offset == pytest.approx(slope, abs=1e-10)
    assert measured.max_from_offset == pytest.approx(slope / np.sqrt(1 + slope ** 2), abs=1e-10)
    assert measured.max_error == pytest.approx(slope, abs=1e-10)


def test_the_measure_finds_a_peak_between_its_grid_lines():
    """A bump B_1(u) B_2(v) h on the offset peaks at (1/3, 2/3), between the lines of a 5 x 5
    grid (which alone reads 0.90 of it): the zoom around the grid's peaks finds 99 %."""
    source = plane(np.zeros((4, 4)))
    heights = np.full((4, 4), 0.2)
    heights[1, 2] += 0.1
    bump = plane(heights)
    peak = 0.1 * (4 / 9) ** 2
    measured = fitting.offset_distances(bump, source, 0.2, grid=5)
    assert 0.99 * peak <= measured.max_to_offset <= peak * (1 + 1e-12)
    assert measured.max_from_offset <= measured.max_to_offset * (1 + 1e-12)
    grid_only = measured.to_offset[:25].max()  # the 5 x 5 grid's samples come first
    assert grid_only < 0.91 * peak


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 1.0), st.sampled_from([1, 4, 20]))
def test_refining_where_it_matters_keeps_the_maximum_of_refining_everything(seed, tolerance,
                                                                            rows):
    """The maximum of every row (rows of 200 / rows consecutive samples; one row: the
    whole) is the one of refining every sample; no sample above its bound or below its
    refined value; those above the tolerance refined; each refined once."""
    rng = np.random.default_rng(seed)
    bound = rng.uniform(0, 1, 200) ** rng.uniform(0.2, 5)
    refined = bound * rng.uniform(0, 1, 200) ** rng.uniform(0.1, 3)
    asked = []

    def nearest(index):
        asked.append(index)
        return refined[index]
    got = fitting.refined_where_it_matters(bound, nearest, tolerance, rows=rows)
    np.testing.assert_array_equal(got.reshape(rows, -1).max(axis=1),
                                  refined.reshape(rows, -1).max(axis=1))
    assert np.all(got <= bound) and np.all(got >= refined)
    np.testing.assert_array_equal(got[bound > tolerance], refined[bound > tolerance])
    assert len(np.unique(np.concatenate(asked))) == sum(len(a) for a in asked)  # each once


# ---------------------------------------------------------------- folds found in slivers

def sliver_cylinder(weight=200.0):
    """A rational quadratic profile in x-z with a heavy middle weight (a near-corner: its
    curvature peaks in thin slivers), extruded along y."""
    points = np.array([[[0.0, y, 0.0] for y in (0, 1)], [[0.3, y, 0.0] for y in (0, 1)],
                       [[1.0, y, 0.6] for y in (0, 1)]])
    weights = np.array([[1.0, 1.0], [weight, weight], [1.0, 1.0]])
    return BSplineSurface((2, 1), ([0, 0, 0, 1, 1, 1], [0, 0, 1, 1]), points, weights,
                          name="sliver")


def test_a_fold_in_a_sliver_between_grid_points_is_found():
    """Issue 18: at d = 0.0102 the offset folds (d kappa up to 1.53) in a sliver near
    u = 0.3625 that a 41 x 41 grid misses (0.97 at most); the adaptive search finds it in its
    span, and pair, the baselines and elber all say so."""
    from offset_inspector.core.methods.elber import elber
    from offset_inspector.core.methods.satoh import baselines, pair
    surface, d = sliver_cylinder(), 0.0102
    u = np.linspace(0.3624, 0.3627, 20001)
    sliver, _ = fitting._fold_values(surface, d, u, np.full_like(u, 0.5))
    assert sliver.max() > 1.5  # it is there
    grid = np.linspace(0, 1, 41)
    ders = surface.derivatives(grid, grid, 2, grid=True)
    normals, _, _ = surface.normals(grid, grid, grid=True, ders=ders)
    _, _, kmin, kmax = curvatures(ders, normals)
    assert np.maximum(d * kmin, d * kmax).max() < 1.0  # the old fixed grid saw no fold
    worst, folded = fitting.folded_spans(surface, d)
    breaks = fitting.default_fold_breaks(surface)
    iu, _ = np.nonzero(folded)
    assert set(iu) == {int(np.searchsorted(breaks[0], 0.3625)) - 1}
    assert worst.max() == pytest.approx(sliver.max(), rel=1e-3)
    with pytest.raises(InputError, match="cusps"):
        pair.cusp_check(surface, d)
    assert baselines.cusp_flags(surface, d)
    (result,) = elber.offset_entities([surface], d, 1e-4)
    (box,) = [b for b in result.meta["fold_regions"] if b["reason"] == "d * kappa >= 1"]
    assert box["u"][0] <= 0.3625 <= box["u"][1]
    assert any("folds" in flag for flag in result.meta["flags"])
    # and no fold where there is none: the same surface offset the other way
    assert not fitting.folded_spans(surface, -d)[1].any()
