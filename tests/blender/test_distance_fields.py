"""Variable offset distances from Blender (bridge/distance_fields.py, Elber & Cohen Sec. 3):
linear ramps along u or v, and fields from the control points' radii; the offset operator
with them."""
import numpy as np
import pytest

from .. import support


def converted(bpy, primitive, radii=None):
    """(object, its spline, its stored entity) of a converted primitive (radii: float32 in
    Blender)."""
    from offset_inspector.bridge import nurbs_read

    obj = support.converted(bpy, primitive, radii)
    (entity,) = nurbs_read.load(obj)
    return obj, obj.data.splines[0], entity


def random_uv(entity, count=200, seed=1):
    rng = np.random.default_rng(seed)
    (u0, u1), (v0, v1) = entity.domain
    return rng.uniform(u0, u1, count), rng.uniform(v0, v1, count)


@pytest.mark.parametrize("direction", ["U", "V"])
def test_a_ramp_is_linear_along_its_direction_and_constant_across(bpy, direction):
    from offset_inspector.bridge import distance_fields

    _, _, entity = converted(bpy, "surface")
    field = distance_fields.ramp(entity, direction, 0.1, 0.7)
    u, v = random_uv(entity)
    (u0, u1), (v0, v1) = entity.domain
    along = (u - u0) / (u1 - u0) if direction == "U" else (v - v0) / (v1 - v0)
    assert np.allclose(field.evaluate(u, v), 0.1 + 0.6 * along, rtol=0, atol=1e-12)
    assert field.domain == entity.domain


def test_a_curve_ramp_and_bad_directions():
    from offset_inspector.bridge import distance_fields
    from offset_inspector.core.splines.bspline import BSplineCurve
    from offset_inspector.core.errors import InputError

    curve = BSplineCurve(2, [0, 0, 0, 2, 2, 2], [(0, 0), (1, 1), (2, 0)], name="c")
    field = distance_fields.ramp(curve, "U", -0.2, 0.2)
    t = np.linspace(0, 2, 17)
    assert np.allclose(field.evaluate(t), -0.2 + 0.2 * t, rtol=0, atol=1e-12)
    with pytest.raises(InputError, match="c: a curve has one parameter"):
        distance_fields.ramp(curve, "V", 0, 1)
    with pytest.raises(InputError, match="'U' or 'V'"):
        distance_fields.ramp(curve, "W", 0, 1)


@pytest.mark.parametrize("primitive", ["surface", "torus"])
def test_the_radius_field_is_the_spline_of_the_radii(bpy, primitive):
    """Same degree and knots as the entity, coefficients distance * radius in the entity's
    (unwrapped) point order; so radius r everywhere gives d = distance * r exactly."""
    from offset_inspector.bridge import distance_fields
    from offset_inspector.core.splines.bspline import BSplineSurface

    rng = np.random.default_rng(7)
    obj, spline, entity = converted(bpy, primitive, lambda n: rng.uniform(0.5, 2.0, n))
    field = distance_fields.from_radius(obj, entity, 0.25)
    assert field.degree == entity.degree
    assert all(np.array_equal(a, b) for a, b in zip(field.knots, entity.knots))
    radii = np.array([p.radius for p in spline.points]).reshape(spline.point_count_v, -1).T
    nu, nv = radii.shape
    rows, cols = np.arange(entity.points.shape[0]) % nu, np.arange(entity.points.shape[1]) % nv
    assert np.array_equal(field.values, 0.25 * radii[np.ix_(rows, cols)])
    # the field evaluates as the spline with the radii as (z) coordinates, radii times 0.25
    carrier = np.zeros(field.values.shape + (3,))
    carrier[..., 2] = radii[np.ix_(rows, cols)]
    spline_of_radii = BSplineSurface(entity.degree, entity.knots, carrier)
    u, v = random_uv(entity)
    assert np.allclose(field.evaluate(u, v), 0.25 * spline_of_radii.evaluate(u, v)[:, 2],
                       rtol=0, atol=1e-12)
    for point in spline.points:
        point.radius = 1.5
    constant = distance_fields.from_radius(obj, entity, 0.25)
    assert np.allclose(constant.evaluate(u, v), 0.375, rtol=0, atol=1e-12)  # partition of unity


def test_radius_fields_need_radii_and_the_matching_spline(bpy):
    from offset_inspector.bridge import distance_fields
    from offset_inspector.core.errors import InputError

    obj, spline, entity = converted(bpy, "surface")  # Blender's primitives have radius 0
    with pytest.raises(InputError, match="radius 0"):
        distance_fields.from_radius(obj, entity, 1.0)
    support.set_points(spline, np.ones(len(spline.points)), "radius")
    spline.order_u = 3  # changed after converting
    with pytest.raises(InputError, match="convert the object again"):
        distance_fields.from_radius(obj, entity, 1.0)


def offset_gap(bpy, source, entity):
    """|offset(u, v) - S(u, v)| of the operator's stored result, on random parameters."""
    from offset_inspector.bridge import nurbs_read

    (result,) = [o for o in bpy.context.selected_objects if o is not source]
    (offset,) = nurbs_read.load(result)
    u, v = random_uv(entity, 400, seed=3)
    gap = np.linalg.norm(offset.evaluate(u, v) - entity.evaluate(u, v), axis=1)
    return offset, u, v, gap


def test_the_operator_offsets_by_a_ramp(bpy):
    source, _, entity = converted(bpy, "surface")
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.1, distance_end=0.3,
                                           distance_source='RAMP_U',
                                           tolerance=1e-3) == {'FINISHED'}
    offset, u, v, gap = offset_gap(bpy, source, entity)
    (u0, u1), _ = entity.domain
    d0, d1 = offset.meta["distance_range"]  # the operator's float32 properties
    assert (d0, d1) == (pytest.approx(0.1, abs=1e-7), pytest.approx(0.3, abs=1e-7))
    expected = d0 + (d1 - d0) * (u - u0) / (u1 - u0)
    bound = offset.meta["certified_bound"]
    assert bound <= 1e-3
    assert np.abs(gap - expected).max() <= bound + 1e-9
    assert np.ptp(gap) > 0.15  # it does vary: 0.1 at one end, 0.3 at the other


def test_the_operator_offsets_by_the_points_radii(bpy):
    rng = np.random.default_rng(11)
    source, _, entity = converted(bpy, "surface", lambda n: rng.uniform(0.5, 1.5, n))
    from offset_inspector.bridge import distance_fields

    field = distance_fields.from_radius(source, entity, 0.2)
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.2, distance_source='RADIUS',
                                           tolerance=1e-3) == {'FINISHED'}
    offset, u, v, gap = offset_gap(bpy, source, entity)
    assert np.abs(gap - field.evaluate(u, v)).max() <= offset.meta["certified_bound"] + 1e-9


def test_a_curve_object_gets_its_radius_field_and_offset(bpy):
    """A NURBS curve (CURVE object, planar in xy): the field of its radii, and the operator
    offsetting it with them (Elber, then the curve's loops trimmed)."""
    from offset_inspector.bridge import distance_fields, nurbs_read

    bpy.ops.curve.primitive_nurbs_curve_add()
    source = bpy.context.object
    spline = source.data.splines[0]
    radii = np.linspace(0.5, 1.0, len(spline.points))
    support.set_points(spline, radii, "radius")
    bpy.ops.offset_inspector.convert()
    (entity,) = nurbs_read.load(source)
    field = distance_fields.from_radius(source, entity, 0.1)
    wrap = np.arange(entity.count) % len(spline.points)
    stored = radii.astype(np.float32).astype(float)  # Blender keeps radii as float32
    assert np.allclose(field.values, 0.1 * stored[wrap], rtol=0, atol=1e-15)
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.1, distance_source='RADIUS',
                                           tolerance=1e-3) == {'FINISHED'}
    results = [o for o in bpy.context.selected_objects if o is not source]
    assert results
    (offset,) = [e for o in results for e in nurbs_read.load(o)][:1]
    assert offset.meta["distance_field"] == field.name
