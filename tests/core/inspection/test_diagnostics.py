"""Diagnostics on shapes whose answers are known exactly: curvature, cusps, offset error,
joins, draft and zebra; degenerate points finite and marked."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.geometry import boundary
from offset_inspector.core.inspection import diagnostics, scales
from offset_inspector.core.models import models, primitives
from offset_inspector.core.splines import knot_ops
from offset_inspector.core.splines.bspline import BSplineSurface
from offset_inspector.core.errors import InputError

from ...support import random_surface

RNG = np.random.default_rng(6)


def random_parameters(count=200, rng=RNG):
    return rng.random(count), rng.random(count)


def on_mesh(surface, diagnostic, **options):
    inspection = diagnostics.inspection_mesh([surface])
    return inspection, diagnostics.inspect(diagnostic, inspection, **options)


@pytest.mark.parametrize("radius", [0.5, 3.0])
def test_sphere_curvature_everywhere_poles_included(radius):
    inspection, values = on_mesh(primitives.sphere(radius), "CURVATURE")
    poles = np.isin(inspection.mesh.uv[:, 0], (0.0, 1.0))
    assert np.array_equal(values["oi_degenerate"], poles) and poles.any()
    inner = ~poles
    assert np.allclose(values["oi_gauss"][inner], radius ** -2, rtol=1e-10, atol=0)
    assert np.allclose(np.abs(values["oi_mean"][inner]), 1 / radius, rtol=1e-10, atol=0)
    for name in ("oi_kmin", "oi_kmax"):
        assert np.allclose(values[name][inner], -1 / radius, rtol=1e-6, atol=0)
    # at the poles: the curvature a step into the surface (constant here), finite
    assert np.allclose(values["oi_gauss"][poles], radius ** -2, rtol=1e-5, atol=0)
    assert np.allclose(values["oi_mean"][poles], -1 / radius, rtol=1e-5, atol=0)


def test_cylinder_curvature_and_cusp():
    radius = 1.5
    cylinder = primitives.cylinder(radius, 4.0)
    _, values = on_mesh(cylinder, "CURVATURE")
    assert np.allclose(values["oi_gauss"], 0, atol=1e-12)
    assert np.allclose(values["oi_kmin"], -1 / radius, rtol=1e-10, atol=0)
    assert np.allclose(values["oi_kmax"], 0, atol=1e-10)
    # inwards (d < 0) beyond the radius: d * kappa = |d| / r > 1 everywhere; outwards never
    _, inward = on_mesh(cylinder, "CUSP", distance=-1.2 * radius)
    assert np.allclose(inward["oi_cusp"], 1.2, rtol=1e-10, atol=0)
    _, outward = on_mesh(cylinder, "CUSP", distance=5 * radius)
    assert np.allclose(outward["oi_cusp"], 0, atol=1e-9)


def test_sphere_offset_folds_at_minus_its_radius():
    radius = 2.0
    sphere = primitives.sphere(radius)
    for d, expected in ((-radius, 1.0), (-0.5 * radius, 0.5), (radius, -1.0)):
        _, values = on_mesh(sphere, "CUSP", distance=d)
        assert np.allclose(values["oi_cusp"], expected, rtol=1e-5, atol=0)


@pytest.mark.parametrize("major,minor", [(3.0, 1.0), (2.0, 0.5)])
@pytest.mark.parametrize("ratio", [0.5, 0.95, 1.05, 1.8])
def test_torus_cusps_everywhere_beyond_the_tube_radius_and_none_below(major, minor, ratio):
    inspection, values = on_mesh(primitives.torus(major, minor), "CUSP", distance=-ratio * minor)
    cusp = values["oi_cusp"]
    # the tube curvature -1/minor dominates: d * kappa = ratio at every point
    assert np.allclose(cusp, ratio, rtol=1e-9, atol=0)
    assert np.all(cusp >= 1) if ratio > 1 else not np.any(cusp >= 1)
    folded, total = diagnostics.cusp_area(inspection, cusp)
    assert folded == (total if ratio > 1 else 0.0)
    assert total == pytest.approx(4 * np.pi ** 2 * major * minor, rel=0.02)


def test_curvature_sign_follows_the_normal_and_degenerate_rows_of_the_bottle():
    body, _ = models.bottle()
    inspection, values = on_mesh(body, "CURVATURE")
    bottom = inspection.mesh.uv[:, 0] == 0.0  # the collapsed first row (the closed bottom)
    assert np.array_equal(values["oi_degenerate"], bottom)
    for name in diagnostics.ATTRIBUTES["CURVATURE"]:
        assert np.all(np.isfinite(values[name]))
    assert np.all(values["oi_kmin"] <= values["oi_kmax"] + 1e-12)
    # the bottom's first three control rows lie in z = 0: z ~ u^3 near the centre, where the
    # parameterisation collapses, so the curvature tends to 0 there
    for name in diagnostics.ATTRIBUTES["CURVATURE"]:
        assert np.allclose(values[name][bottom], 0, atol=1e-6)  # O(NUDGE): the step in


@pytest.mark.parametrize("scale", [1.0 + 1e-3, 1.0 - 2e-3, 1.05])
@pytest.mark.parametrize("same_parameter", [True, False])
def test_offset_error_of_a_scaled_sphere_is_known_exactly(scale, same_parameter):
    radius, d = 2.0, 0.5
    base = primitives.sphere(radius, name="ball")
    approx = primitives.sphere((radius + d) * scale, name="ball.offset")
    u, v = random_parameters()
    error = diagnostics.offset_error(approx, base, u, v, d, same_parameter)
    assert np.allclose(error, abs((radius + d) * scale - radius - d), rtol=1e-9, atol=1e-13)


def test_offset_error_on_the_mesh_finds_the_base_by_meta():
    base = primitives.sphere(1.0, name="ball")
    approx = primitives.sphere(1.3, name="ball.offset")
    approx.meta.update(source=["ball"], distance=0.25, method="test")
    inspection = diagnostics.inspection_mesh([approx])
    values = diagnostics.inspect("offset_error", inspection, bases={"ball": base})
    assert np.allclose(values["oi_offset_error"], 0.05, rtol=1e-9, atol=0)
    assert np.allclose(values["oi_cusp"], -0.25, rtol=1e-5, atol=0)  # d k = 0.25 x (-1 / 1)
    with pytest.raises(InputError, match="ball.offset.*offset error needs"):
        diagnostics.inspect("OFFSET_ERROR", inspection, bases={})
    with pytest.raises(InputError, match="ball: not an offset result"):
        diagnostics.inspect("OFFSET_ERROR", diagnostics.inspection_mesh([base]),
                            bases={"ball": base})


@pytest.mark.parametrize("ratio", [0.4, 1.2])
def test_cusp_area_of_a_torus_offset_on_its_own_mesh(ratio):
    # the exact offset of a torus (R, r) by d = -ratio * r into its tube is the torus of tube
    # radius |r + d| (turned inside out beyond r): as a result made by footpoints (no shared
    # parameterisation) its error is 0, its cusp indicator the base's d * kappa = ratio, and
    # its cusp area is measured on its own (smaller) mesh: all of it beyond r, none below
    major, minor = 2.0, 0.5
    d = -ratio * minor
    base = primitives.torus(major, minor, name="ring")
    result = primitives.torus(major, abs(minor + d), name="ring.offset")
    result.meta.update(source=["ring"], distance=d, method="test")
    inspection = diagnostics.inspection_mesh([result])
    values = diagnostics.inspect("OFFSET_ERROR", inspection, bases={"ring": base})
    # beyond the fold the base point an offset point comes from is across the tube, not the
    # closest base point: the error is measured against the nearest point of S + d N
    assert np.allclose(values["oi_offset_error"], 0, atol=1e-9)
    assert np.allclose(values["oi_cusp"], ratio, rtol=1e-9)
    folded, total = diagnostics.cusp_area(inspection, values["oi_cusp"])
    assert total == pytest.approx(4 * np.pi ** 2 * major * abs(minor + d), rel=0.01)
    assert folded == (total if ratio > 1 else 0.0)


def plane(corner, edge_u, edge_v, name):
    corner, edge_u, edge_v = (np.asarray(x, float) for x in (corner, edge_u, edge_v))
    points = corner + np.array([[[0, 0], [0, 1]], [[1, 0], [1, 1]]])[..., :1] * edge_u \
        + np.array([[[0, 0], [0, 1]], [[1, 0], [1, 1]]])[..., 1:] * edge_v
    return BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), points, name=name)


@pytest.mark.parametrize("angle", [0.0, 30.0, 90.0, 120.0, 150.0])
@pytest.mark.parametrize("shift", [0.0, 0.01])
@pytest.mark.parametrize("flipped", [False, True])
def test_crease_and_gap_along_a_common_edge(angle, shift, flipped):
    a = np.radians(angle)
    flat = plane((0, 0, 0), (1, 0, 0), (0, 1, 0), "flat")
    # the second plane starts at the edge y = 1, bent by `angle` (folding back over the flat
    # one beyond 90 degrees); "moved" is it shifted up by `shift`, as an offset result of it
    # would be (its meta names it as its source). Flipped: the same planes with u running the
    # other way, so their normals point the other way: the crease is the same
    corner, along = ((1, 1), (-1, 0, 0)) if flipped else ((0, 1), (1, 0, 0))
    bent = plane((*corner, 0), along, (0, np.cos(a), np.sin(a)), "bent")
    moved = plane((*corner, shift), along, (0, np.cos(a), np.sin(a)), "moved")
    moved.meta.update(method="test", source=["bent"])
    inspection = diagnostics.inspection_mesh([flat, moved])
    values = diagnostics.inspect("CREASE", inspection, bases={"bent": bent})
    uv, owner = inspection.mesh.uv, inspection.owner
    joined = ((owner == 0) & (uv[:, 1] == 1.0)) | ((owner == 1) & (uv[:, 1] == 0.0))
    assert np.allclose(values["oi_crease_deg"][joined], angle, atol=1e-6)
    assert np.allclose(values["oi_gap"][joined], shift, atol=1e-12)
    assert np.all(values["oi_crease_deg"][~joined] == 0) and np.all(values["oi_gap"][~joined] == 0)
    # without its source the shifted plane does not join the flat one (when shifted)
    alone = diagnostics.inspect("GAP", inspection)
    assert np.all(alone["oi_gap"] == 0) if shift else np.allclose(alone["oi_gap"], 0, atol=1e-12)


def test_the_seam_of_a_closed_surface_is_measured_too():
    """A square tube (degree 1 around, clamped, its seam at a corner): the seam creases by 90
    degrees like the other corners, with no gap; the clamped closed torus joins itself
    smoothly at both seams; the bottle's periodic direction has no seam to measure."""
    corners = np.array([[1, 0], [0, 1], [-1, 0], [0, -1], [1, 0]], float)
    points = np.stack([np.column_stack([corners, np.full(5, z)]) for z in (0.0, 1.0)], axis=1)
    tube = BSplineSurface((1, 1), ([0, 0, 0.25, 0.5, 0.75, 1, 1], [0, 0, 1, 1]), points,
                          name="tube")
    assert [(s.edge_a, s.edge_b) for s in boundary.seams(tube)] == [((0, 0), (0, 1))]
    inspection = diagnostics.inspection_mesh([tube])
    values = diagnostics.inspect("CREASE", inspection)
    seam = (inspection.mesh.uv[:, 0] == 0.0) | (inspection.mesh.uv[:, 0] == 1.0)
    assert np.allclose(values["oi_crease_deg"][seam], 90.0, atol=1e-9)
    assert np.all(values["oi_crease_deg"][~seam] == 0) and values["oi_gap"].max() < 1e-12
    torus = primitives.torus(2.0, 0.5)
    assert len(boundary.seams(torus)) == 2
    values = diagnostics.inspect("GAP", diagnostics.inspection_mesh([torus]))
    assert values["oi_gap"].max() < 1e-12 and values["oi_crease_deg"].max() < 1e-6
    assert boundary.seams(models.bottle()[0]) == []


def moved(surface, shift):
    out = BSplineSurface(surface.degree, surface.knots, surface.points + shift, surface.weights,
                         name=f"{surface.name}.moved", meta={"method": "test",
                                                            "source": [surface.name]})
    return out


@pytest.mark.parametrize("lift", [0.0, 0.3])
def test_results_of_the_bottle_join_where_their_bases_do(lift):
    body, shoulder = models.bottle()
    bases = {"Body": body, "Shoulder": shoulder}
    # "results": both moved alike, the shoulder lifted `lift` more: along the common rim (a
    # circle, the same for both) the gap is exactly `lift`, the crease 0 (translations)
    results = [moved(body, (1.0, 2.0, 3.0)), moved(shoulder, (1.0, 2.0, 3.0 + lift))]
    inspection = diagnostics.inspection_mesh(results)
    values = diagnostics.inspect("GAP", inspection, bases=bases)
    uv, owner = inspection.mesh.uv, inspection.owner
    rim = ((owner == 0) & (uv[:, 0] == 1.0)) | ((owner == 1) & (uv[:, 0] == 0.0))
    assert np.allclose(values["oi_gap"][rim], lift, rtol=1e-9, atol=1e-9)
    assert np.allclose(values["oi_crease_deg"][rim], 0, atol=1e-9)
    assert np.all(values["oi_gap"][~rim] == 0)


def test_the_g1_bottle_has_no_gap_and_no_crease():
    inspection = diagnostics.inspection_mesh(models.bottle())
    values = diagnostics.inspect("GAP", inspection)
    on_join = np.isclose(inspection.mesh.vertices[:, 2], 50.0, atol=1e-9)
    assert on_join.sum() >= 2 * 33
    assert np.max(values["oi_gap"]) <= 1e-9 and np.max(values["oi_crease_deg"]) <= 1e-9


def test_draft_angle_on_a_cylinder_against_a_tilted_pull():
    tilt = np.radians(20.0)
    pull = (np.sin(tilt), 0.0, np.cos(tilt))
    inspection, values = on_mesh(primitives.cylinder(1.0, 2.0), "DRAFT", pull=pull)
    xy = inspection.mesh.vertices[:, :2]
    around = np.arctan2(xy[:, 1], xy[:, 0])  # outward normal (cos, sin, 0)
    expected = np.degrees(np.arcsin(np.sin(tilt) * np.cos(around)))
    assert np.allclose(values["oi_draft_deg"], expected, atol=1e-9)
    _, straight = on_mesh(primitives.cylinder(1.0, 2.0), "DRAFT")
    assert np.allclose(straight["oi_draft_deg"], 0, atol=1e-9)


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), stripes=st.integers(1, 40))
def test_zebra_is_finite_and_periodic_around_the_stripe_direction(seed, stripes):
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(100, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    view, axis = rng.normal(size=3), rng.normal(size=3)
    values = diagnostics.zebra(normals, view, axis, stripes)
    assert np.all(np.isfinite(values)) and np.all((values >= 0) & (values <= 1))
    # turning the scene (normals and view) about the axis by one period changes nothing,
    # by half a period swaps light and dark
    for turn, expected in ((2 * np.pi / stripes, values), (np.pi / stripes, 1 - values)):
        r = rotation(axis, turn)
        assert np.allclose(diagnostics.zebra(normals @ r.T, r @ view, axis, stripes), expected,
                           atol=1e-9)


# ---------------------------------------------------------------- zebra: judging joins

VIEW = np.array([0.35, -1.0, -0.45]) / np.linalg.norm([0.35, -1.0, -0.45])
AXIS = np.array([0.3, 0.8, 0.52]) / np.linalg.norm([0.3, 0.8, 0.52])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), tilt=st.floats(-179.0, 179.0))
def test_picture_plane_direction_is_tilted_from_the_pictures_up(seed, tilt):
    rng = np.random.default_rng(seed)
    view = rng.normal(size=3)
    unit = view / np.linalg.norm(view)
    rolled = rng.normal(size=3)  # a 3D view's own up (rolled), when it is not along the view
    for own_up in (None, rolled):
        up = np.array([0.0, 0.0, 1.0]) if own_up is None else rolled / np.linalg.norm(rolled)
        up = up - (up @ unit) * unit
        if np.linalg.norm(up) < 0.05:  # (nearly) along the view: the next test
            continue
        up /= np.linalg.norm(up)
        lines = np.array(diagnostics.picture_plane_direction(view, tilt, own_up))
        assert np.linalg.norm(lines) == pytest.approx(1.0, abs=1e-12)
        assert abs(lines @ unit) < 1e-12  # in the picture plane: stripes at their full spacing
        right = np.cross(unit, up)
        assert np.degrees(np.arctan2(lines @ right, lines @ up)) == pytest.approx(tilt, abs=1e-8)


def test_picture_plane_direction_straight_down_and_the_default_zebra_lines():
    lines = diagnostics.picture_plane_direction((0.0, 0.0, -1.0), 0.0)
    assert np.allclose(lines, (0.0, 1.0, 0.0))  # world +y is the picture's up
    # a top view rolled by 90 degrees: its own up (-x) is the picture's up
    lines = diagnostics.picture_plane_direction((0.0, 0.0, -1.0), 0.0, up=(-1.0, 0.0, 0.0))
    assert np.allclose(lines, (-1.0, 0.0, 0.0))
    with pytest.raises(InputError, match="view direction"):
        diagnostics.picture_plane_direction((0.0, 0.0, 0.0))
    # inspect's zebra without an axis uses the view's tilted picture-plane lines
    sphere = primitives.sphere(1.0)
    inspection = diagnostics.inspection_mesh([sphere])
    default = diagnostics.inspect("ZEBRA", inspection, view=VIEW)["oi_zebra"]
    tilted = diagnostics.picture_plane_direction(VIEW, diagnostics.ZEBRA_TILT_DEG)
    given_axis = diagnostics.inspect("ZEBRA", inspection, view=VIEW, axis=tilted)["oi_zebra"]
    vertical = diagnostics.inspect("ZEBRA", inspection, view=VIEW, axis=(0, 0, 1))["oi_zebra"]
    assert np.array_equal(default, given_axis) and np.abs(default - vertical).max() > 0.5


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_reflection_angle_derivatives_are_those_of_the_stripe_phase(seed):
    rng = np.random.default_rng(seed)
    surface = random_surface(rng, (3, 2), rational=bool(rng.integers(2)))
    view, axis = rng.normal(size=3), rng.normal(size=3)
    u, v = rng.uniform(0.1, 0.9, (2, 60))
    ders = surface.derivatives(u, v, 2)
    phi, phi_u, phi_v = diagnostics.reflection_angle_derivatives(ders, view, axis)
    normals, _ = diagnostics.differential.unit_normals(ders)
    assert np.allclose(phi, diagnostics.reflection_angle(normals, view, axis), atol=1e-12)
    assert np.allclose(diagnostics.zebra(normals, view, axis, 7), 0.5 + 0.5 * np.cos(7 * phi),
                       atol=1e-12)
    # central differences of phi (wrapped to (-pi, pi]) in u and v
    h = 1e-6
    for rate, (du, dv) in ((phi_u, (h, 0.0)), (phi_v, (0.0, h))):
        ahead = diagnostics.reflection_angle(surface.normals(u + du, v + dv)[0], view, axis)
        behind = diagnostics.reflection_angle(surface.normals(u - du, v - dv)[0], view, axis)
        numeric = np.angle(np.exp(1j * (ahead - behind))) / (2 * h)
        assert np.allclose(rate, numeric, rtol=1e-5, atol=1e-5 * (1 + np.abs(rate).max()))


def join_rates(ders, view=VIEW, axis=AXIS):
    """(phi, dphi/dc) at points of an edge v = const (swap the derivative axes of an edge
    u = const): c the unit tangent across the join,
    N x T with T the unit edge tangent S_u / |S_u|, written c = a S_u + b S_v (solved with
    the first fundamental form), so dphi/dc = a phi_u + b phi_v."""
    phi, phi_u, phi_v = diagnostics.reflection_angle_derivatives(ders, view, axis)
    su, sv = ders[1, 0], ders[0, 1]
    normals, *_ = diagnostics.normal_derivatives(ders)
    across = np.cross(normals, su / np.linalg.norm(su, axis=1)[:, None])
    e, f, g = (np.einsum("ij,ij->i", x, y) for x, y in ((su, su), (su, sv), (sv, sv)))
    cu, cv = np.einsum("ij,ij->i", su, across), np.einsum("ij,ij->i", sv, across)
    det = e * g - f * f
    return phi, (g * cu - f * cv) / det * phi_u + (e * cv - f * cu) / det * phi_v


def jump_ratio(a, b):
    return np.abs(a - b) / np.maximum(np.abs(a), np.abs(b))


def flat_and_tangent_cylinder(radius):
    """A flat patch z = 0, y in [-radius, 0], and a quarter cylinder of `radius` (axis along x,
    rising towards +z) leaving it tangentially along y = 0: G1 (both normals +z there), not
    G2 (curvature 0 against 1 / radius). The join is the flat's v = 1, the cylinder's v = 0."""
    flat = plane((0, -radius, 0), (1, 0, 0), (0, radius, 0), "flat")
    arc = np.array([[0, 0, 0], [0, radius, 0], [0, radius, radius]], float)
    points = np.stack([arc, arc + (1, 0, 0)])
    weights = np.tile([1.0, np.sqrt(0.5), 1.0], (2, 1))
    cylinder = BSplineSurface((1, 2), ([0, 0, 1, 1], [0, 0, 0, 1, 1, 1]), points, weights,
                              name="cylinder")
    return flat, cylinder


@pytest.mark.parametrize("radius", [0.5, 2.0])
def test_zebra_phase_is_continuous_but_its_slope_jumps_across_a_g1_join(radius):
    flat, cylinder = flat_and_tangent_cylinder(radius)
    u = np.linspace(0.05, 0.95, 9)
    on_flat = flat.derivatives(u, np.ones_like(u), 2)
    on_cylinder = cylinder.derivatives(u, np.zeros_like(u), 2)
    phi_flat, slope_flat = join_rates(on_flat)
    phi_cylinder, slope_cylinder = join_rates(on_cylinder)
    assert np.max(np.abs(phi_flat - phi_cylinder)) <= 1e-12  # G1: the stripes meet
    assert np.all(slope_flat == 0)  # a constant normal: straight stripes
    assert np.all(np.abs(slope_cylinder) > 0.1 / radius)
    assert np.all(jump_ratio(slope_flat, slope_cylinder) > 0.5)  # here exactly 1
    # light lines along the join (the axis x): the normal turns about the axis at 1 / radius
    # per unit length across the join, and the reflected ray twice as fast
    _, along_axis = join_rates(on_cylinder, axis=(1.0, 0.0, 0.0))
    assert np.allclose(np.abs(along_axis), 2 / radius, rtol=1e-12)


def test_zebra_phase_slope_jumps_across_the_g1_bottle_join_as_the_curvature_does():
    body, shoulder = models.bottle()
    v = np.linspace(0.0, 1.0, 64, endpoint=False)
    # the rim is the body's u = 1 and the shoulder's u = 0, with the same v; swapped so that
    # the edge tangent comes first (R, hence phi, does not change with the normal's sign)
    on_body = np.swapaxes(body.derivatives(np.ones_like(v), v, 2), 0, 1)
    on_shoulder = np.swapaxes(shoulder.derivatives(np.zeros_like(v), v, 2), 0, 1)
    phi_body, slope_body = join_rates(on_body)
    phi_shoulder, slope_shoulder = join_rates(on_shoulder)
    assert np.max(np.abs(np.angle(np.exp(1j * (phi_body - phi_shoulder))))) <= 1e-12
    ratio = jump_ratio(slope_body, slope_shoulder)
    assert np.all(ratio > 0.5)
    # the slope jump is the jump of the normal curvature across the rim (Weingarten: N_c = -W c,
    # and only II(c, c) differs between two G1 sides); on the section's mirror planes
    # (v = k / 16) the meridian is a principal direction, kmax: the slopes are in its ratio
    mirror = np.flatnonzero(np.isclose((16 * v) % 1, 0))
    kappa = [diagnostics.curvature(diagnostics.evaluate(s, np.full(len(mirror), u), v[mirror]))[3]
             for s, u in ((body, 1.0), (shoulder, 0.0))]
    assert len(mirror) == 16
    assert np.allclose(ratio[mirror], 1 - kappa[0] / kappa[1], rtol=1e-9)
    assert np.allclose(ratio[mirror], 0.6286, atol=1e-4)


def split_at_knot(surface, knot):
    """The two halves of a cubic-in-u spline cut at one of its simple inner knots (inserted
    to full multiplicity, A5.1): the same surface, C2 across the cut."""
    refined = knot_ops.insert_knot(surface, knot, times=surface.degree[0] - 1)
    ku = refined.knots[0]
    cut = int(np.searchsorted(ku, knot))  # the first of the p knots `knot`
    p = surface.degree[0]
    left = BSplineSurface(surface.degree, (np.r_[ku[:cut + p], knot], refined.knots[1]),
                          refined.points[:cut], None, name="left")
    right = BSplineSurface(surface.degree, (np.r_[knot, ku[cut:]], refined.knots[1]),
                           refined.points[cut - 1:], None, name="right")
    return left, right


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_zebra_phase_slope_is_the_same_on_both_halves_of_a_split_c2_spline(seed):
    rng = np.random.default_rng(seed)
    knots_u = np.r_[np.zeros(4), 0.25, 0.5, 0.75, np.ones(4)]
    surface = BSplineSurface((3, 3), (knots_u, np.r_[np.zeros(4), np.ones(4)]),
                             rng.normal(size=(7, 4, 3)))
    left, right = split_at_knot(surface, 0.5)
    v = np.linspace(0.05, 0.95, 9)
    for piece, u in ((left, 0.4), (right, 0.6)):  # the halves are the surface's parts
        at = np.full_like(v, u)
        assert np.allclose(piece.evaluate(at, v), surface.evaluate(at, v), atol=1e-12)
    # the cut is an edge u = 0.5: swapped as in join_rates
    sides = [np.swapaxes(piece.derivatives(np.full_like(v, 0.5), v, 2), 0, 1)
             for piece in (left, right)]
    (phi_l, slope_l), (phi_r, slope_r) = (join_rates(d) for d in sides)
    assert np.max(np.abs(np.angle(np.exp(1j * (phi_l - phi_r))))) <= 1e-9
    scale = np.abs(slope_l).max()
    assert np.max(np.abs(slope_l - slope_r)) <= 1e-6 * scale


@pytest.mark.parametrize("crease_deg", [5.0, 25.0])
def test_zebra_phase_jumps_across_a_crease(crease_deg):
    # two planes meeting along the x axis at `crease_deg`: C0. With light lines along the
    # edge the reflected ray turns about it twice as far as the normal: phi jumps by 2 alpha
    alpha = np.radians(crease_deg)
    flat = plane((0, -1, 0), (1, 0, 0), (0, 1, 0), "flat")
    bent = plane((0, 0, 0), (1, 0, 0), (0, np.cos(alpha), np.sin(alpha)), "bent")
    u = np.linspace(0.05, 0.95, 9)
    edge = [s.derivatives(u, np.full_like(u, t), 2) for s, t in ((flat, 1.0), (bent, 0.0))]
    assert np.allclose(edge[0][0, 0], edge[1][0, 0], atol=1e-15)  # the same points
    for axis, jump in (((1.0, 0.0, 0.0), 2 * alpha), (AXIS, None)):
        phi = [diagnostics.reflection_angle_derivatives(d, VIEW, axis)[0] for d in edge]
        step = np.abs(np.angle(np.exp(1j * (phi[1] - phi[0]))))
        if jump is not None:
            assert np.allclose(step, jump, atol=1e-12)
        assert np.all(step > 0.05 * alpha)  # the stripes break at the crease
        # the stripe phase 12 phi jumps too (modulo a period: a 30 degree crease would put
        # 12 x 60 degrees, two whole periods, between the sides and hide it)
        assert np.all(np.abs(np.angle(np.exp(12j * (phi[1] - phi[0])))) > 0.1)


def test_every_diagnostic_is_finite_on_degenerate_shapes():
    bases = {"ball": primitives.sphere(1.0, name="ball")}
    result = primitives.sphere(1.2, name="ball.offset")
    result.meta.update(source=["ball"], distance=0.2, method="test")
    for entities in ([primitives.sphere(1.0)], models.bottle(), [result]):
        inspection = diagnostics.inspection_mesh(entities)
        for diagnostic, names in diagnostics.ATTRIBUTES.items():
            if diagnostic == "OFFSET_ERROR" and entities[0] is not result:
                continue
            values = diagnostics.inspect(diagnostic, inspection, distance=-0.5, bases=bases)
            assert values["oi_degenerate"].any()
            for name in names:
                assert values[name].shape == (len(inspection.mesh.vertices),)
                assert np.all(np.isfinite(values[name])), (diagnostic, name)
                rgba, _ = scales.colour(name, values[name], tolerance=1.0,
                                        angle_tolerance_deg=1.0)
                assert np.all(np.isfinite(rgba))


def test_inspect_reports_progress_before_each_surface():
    calls = []
    surfaces = models.bottle()
    inspection = diagnostics.inspection_mesh(surfaces)
    diagnostics.inspect("CURVATURE", inspection, progress=lambda f, m: calls.append((f, m)))
    assert calls == [(0.0, surfaces[0].name), (0.5, surfaces[1].name)]


def test_vertices_outside_a_trim_are_marked_and_left_out_of_the_range():
    """Exact offset pieces of Example 3's quadratic spline on a 1 x 1 grid (Bastl et al.): their
    trims cut the triangles, whose meshes keep the triangles reaching into the trim; the
    vertices outside are marked oi_trimmed and the colour range is that of the others."""
    from offset_inspector.core import offset
    from offset_inspector.core.methods.bastl import quadratic_spline
    surface = quadratic_spline.example3_surface()
    results = offset.offset([surface], "exact", 0.1, None, grid=(1, 1))
    pieces = [r for r in results if r.meta.get("method") == "exact"]
    inspection = diagnostics.inspection_mesh(pieces)
    values = diagnostics.inspect("OFFSET_ERROR", inspection, bases={surface.name: surface})
    trimmed = values["oi_trimmed"]
    assert np.array_equal(trimmed, ~inspection.mesh.inside) and 0 < trimmed.sum() < len(trimmed)
    error = values["oi_offset_error"]
    assert error[trimmed].max() > error[~trimmed].max()  # extrapolated beyond the trim
    inside_max = error[~trimmed].max()  # with it as tolerance, only the trimmed vertices exceed
    _, scale = scales.colour("oi_offset_error", error, diagnostics.counted(values), inside_max)
    assert scale.above == 0
    assert scales.colour("oi_offset_error", error, None, inside_max)[1].above > 0

    assert diagnostics.counted({"oi_gauss": error}) == slice(None)  # no mask: every vertex
    # areas count the triangles by their corners inside: less than the whole mesh's area
    _, inside_area = diagnostics.cusp_area(inspection, np.zeros(len(error)))
    faces = inspection.mesh.faces
    _, whole = diagnostics.folded_area(inspection.mesh.vertices, faces, np.zeros(len(error)))
    assert 0.5 * whole < inside_area < whole


def test_refusals():
    with pytest.raises(InputError, match="unknown diagnostic 'shine'"):
        diagnostics.diagnostic_name("shine")
    assert diagnostics.diagnostic_name("offset-error") == "OFFSET_ERROR"
    with pytest.raises(InputError, match="no NURBS surface"):
        diagnostics.inspection_mesh([primitives.circle()])
    with pytest.raises(InputError, match="pull direction"):
        diagnostics.draft_angle(np.zeros((1, 3)), (0, 0, 0))
    with pytest.raises(InputError, match="stripe count"):
        diagnostics.zebra(np.zeros((1, 3)), stripes=0)


def test_big_surfaces_get_fewer_samples_per_span():
    side = np.linspace(0.0, 1.0, 101)
    points = np.stack([*np.meshgrid(side, side, indexing="ij"), np.zeros((101, 101))], axis=-1)
    knots = np.concatenate([[0.0], side, [1.0]])
    sheet = BSplineSurface((1, 1), (knots, knots), points)  # 100 x 100 spans
    assert diagnostics.span_resolution(sheet) == 2  # sqrt(40000 / 10000)
    assert len(diagnostics.inspection_mesh([sheet]).mesh.vertices) == 201 ** 2
    assert diagnostics.span_resolution(primitives.torus(), 16) == 16  # small: as asked


# ---------------------------------------------------------------- zebra meshes (vertex colours)

def zebra_edge_steps(inspection, light, pixels_per_unit):
    """(l * Delta, far from a pole) per grid edge of a zebra mesh: its length on the picture
    times its phase step k (phi_b - phi_a) (wrapped), the product zebra_resolutions bounds by
    2 ZEBRA_STEP_PX; far: both ends' reflected ray at least 0.32 from the light lines' axis
    (|R x a|^2 > 0.1), away from the reflection poles where the stripes converge to a point."""
    mesh = inspection.mesh
    _, e1, e2 = diagnostics.stripe_frame(light.axis)
    view = np.asarray(light.view)
    reflected = view - 2.0 * (mesh.normals @ view)[:, None] * mesh.normals
    off_axis = (reflected @ e1) ** 2 + (reflected @ e2) ** 2
    phi = diagnostics.reflection_angle(mesh.normals, light.view, light.axis)
    a, b = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]]]).T
    length = pixels_per_unit * np.linalg.norm(mesh.vertices[b] - mesh.vertices[a], axis=1)
    step = np.abs(np.angle(np.exp(1j * light.stripes * (phi[b] - phi[a]))))
    return length * step, np.minimum(off_axis[a], off_axis[b]) > 0.1


@pytest.mark.parametrize("surface", [primitives.sphere(1.0), primitives.torus(2.0, 0.5),
                                     primitives.cylinder(1.0, 2.0)], ids=lambda s: s.name)
@pytest.mark.parametrize("view", [(0.0, 1.0, 0.0), (0.45, -0.82, 0.34)])
def test_zebra_mesh_edges_keep_the_stripe_step_they_were_chosen_for(surface, view):
    from offset_inspector.core.splines.bspline import bounding_box_diagonal
    light = diagnostics.zebra_light(view)
    inspection = diagnostics.zebra_mesh([surface], light)
    pixels = diagnostics.ZEBRA_PIXELS_PER_DIAGONAL / bounding_box_diagonal(surface)
    product, far = zebra_edge_steps(inspection, light, pixels)
    assert far.mean() > 0.85  # (most of the surface)
    assert product[far].max() <= 2.0 * diagnostics.ZEBRA_STEP_PX
    assert len(inspection.mesh.vertices) <= 1.02 * diagnostics.ZEBRA_VERTEX_BUDGET


def test_zebra_mesh_resolution_follows_the_stripes_and_the_picture_scale():
    """Along the cylinder's axis the normal does not turn: one sample per span there; around
    it the samples grow as sqrt(stripes * pixels per unit) (edge h with h^2 s k |phi'| fixed),
    and a picture scale beyond the budget is scaled down to it."""
    cylinder = primitives.cylinder(1.0, 2.0)
    light = diagnostics.zebra_light((0.0, 1.0, 0.0), stripes=8)
    (ru, rv), = diagnostics.zebra_resolutions([cylinder], light, 100.0)
    assert ru == 1 and rv > 8
    finer = diagnostics.zebra_light((0.0, 1.0, 0.0), stripes=32)
    (_, four_times), = diagnostics.zebra_resolutions([cylinder], finer, 100.0)
    (_, sixteen_times), = diagnostics.zebra_resolutions([cylinder], light, 1600.0)
    assert abs(four_times / rv - 2.0) < 0.1 and abs(sixteen_times / rv - 4.0) < 0.1
    sphere = primitives.sphere(1.0)
    huge = diagnostics.zebra_mesh([sphere], light, framed=[primitives.sphere(1e-3)])
    assert 0.5 * diagnostics.ZEBRA_VERTEX_BUDGET < len(huge.mesh.vertices) \
        <= 1.02 * diagnostics.ZEBRA_VERTEX_BUDGET
    with pytest.raises(InputError, match="pixels per unit"):
        diagnostics.zebra_resolutions([cylinder], light, 0.0)
