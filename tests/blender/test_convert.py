"""bridge.nurbs_read against Blender's own tessellation, in the real bpy.

Every vertex of `evaluated_get(depsgraph).to_mesh()` is matched, index by index, with the
engine's evaluation of the converted spline at the parameter Blender samples there
(core.formats.blender_knots), to 1e-5 of the bounding-box diagonal (Blender evaluates in single
precision). Every knot mode (uniform, endpoint, Bezier, cyclic; u and v independently),
orders 2..6, random weights, non-identity transforms, on grids of any size, on subdivided
patches and on Blender's surface primitives; CURVE objects (NURBS, Bezier, poly splines) too.
Where Blender refuses a spline, the converter refuses it and Blender makes no mesh (a SURFACE)
or falls back to the control polygon (a CURVE, evaluated by geometry `Curves`).
"""
import itertools
import re

import numpy as np
import pytest

from ..support import set_points, world_vertices

FLAGS = list(itertools.product([False, True], repeat=3))  # (endpoint, bezier, cyclic)
TOLERANCE = 1e-5


@pytest.fixture
def nurbs_read(scene):
    from offset_inspector.bridge import nurbs_read
    return nurbs_read


def knot_mode(spline, axis, count):
    from offset_inspector.core.formats.blender_knots import KnotMode
    return KnotMode(count, getattr(spline, f"order_{axis}"),
                    getattr(spline, f"use_endpoint_{axis}"), getattr(spline, f"use_bezier_{axis}"),
                    getattr(spline, f"use_cyclic_{axis}"))


def set_mode(spline, axis, flags, order):
    endpoint, bezier, cyclic = flags
    setattr(spline, f"use_endpoint_{axis}", endpoint)
    setattr(spline, f"use_bezier_{axis}", bezier)
    setattr(spline, f"use_cyclic_{axis}", cyclic)
    setattr(spline, f"order_{axis}", int(order))


def place(obj, rng):
    obj.location = rng.normal(size=3)
    obj.rotation_euler = rng.uniform(-np.pi, np.pi, 3)
    obj.scale = rng.uniform(0.5, 2.0, 3)


def randomise_points(spline, rng, count):
    co = np.concatenate([rng.uniform(-1, 1, (count, 3)), rng.uniform(0.5, 2.0, (count, 1))], 1)
    set_points(spline, co)


def link(bpy, data, name):
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def grid_surface(bpy, name, nu, nv):
    """A SURFACE object with one nu x nv NURBS spline: one row from `splines.new`, extruded."""
    obj = link(bpy, bpy.data.curves.new(name, "SURFACE"), name)
    spline = obj.data.splines.new("NURBS")
    spline.points.add(nu - 1)
    for point in spline.points:
        point.select = True
    for other in bpy.context.view_layer.objects:
        other.select_set(False)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    for _ in range(nv - 1):
        bpy.ops.curve.extrude(mode="TRANSLATION")
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj


def primitive(bpy, kind, cuts=0):
    """A surface primitive, optionally subdivided in edit mode (4 points a side -> 4 + 3 cuts)."""
    getattr(bpy.ops.surface, f"primitive_nurbs_surface_{kind}_add")()
    obj = bpy.context.object
    if cuts:
        bpy.ops.object.mode_set(mode="EDIT")
        bpy.ops.curve.select_all(action="SELECT")
        bpy.ops.curve.subdivide(number_cuts=cuts)
        bpy.ops.object.mode_set(mode="OBJECT")
    return obj


def relative_error(engine, blender, reference=None):
    """Largest distance over the bounding-box diagonal of Blender's points (or of `reference`,
    the control points, where Blender's may be a single point)."""
    assert engine.shape == blender.shape
    reference = blender if reference is None else reference
    diagonal = np.linalg.norm(reference.max(axis=0) - reference.min(axis=0))
    return np.abs(engine - blender).max() / diagonal


def surface_samples(spline):
    """Engine points at Blender's samples of a SURFACE spline, in Blender's vertex order."""
    mode_u = knot_mode(spline, "u", spline.point_count_u)
    if spline.point_count_v == 1:
        return mode_u.legacy_curve_parameters(spline.resolution_u), None
    mode_v = knot_mode(spline, "v", spline.point_count_v)
    return (mode_u.surface_parameters(spline.resolution_u),
            mode_v.surface_parameters(spline.resolution_v))


def engine_points(entity, params):
    u, v = params
    if v is None:
        return entity.evaluate(u)
    # BKE_nurb_makeFaces writes vertex iu * total_v + iv
    return entity.evaluate(u, v, grid=True).reshape(-1, 3)


def surface_problem(spline):
    """The converter's reason for refusing the spline, checked against Blender's valid_message."""
    rows = spline.point_count_v
    problems = [knot_mode(spline, "u", spline.point_count_u).problem("U" if rows > 1 else None)]
    if rows > 1:
        problems.append(knot_mode(spline, "v", rows).problem("V"))
    for direction, problem in enumerate(problems):
        assert spline.valid_message(direction) == problem
    return next((p for p in problems if p), None)


def check_surface_objects(objects, nurbs_read, depsgraph):
    """Compare every object; returns (worst relative error, valid count, refused count)."""
    from offset_inspector.core.errors import InputError
    worst, valid, refused = 0.0, 0, 0
    for obj in objects:
        spline = obj.data.splines[0]
        blender = world_vertices(obj, depsgraph)
        problem = surface_problem(spline)
        if problem:
            with pytest.raises(InputError) as caught:
                nurbs_read.entities_from_object(obj)
            message = str(caught.value)
            assert obj.name in message and "spline 0" in message and problem in message
            assert len(blender) == 0, f"{obj.name}: Blender made a mesh of a refused spline"
            refused += 1
            continue
        (entity,) = nurbs_read.entities_from_object(obj)
        assert entity.name == obj.name
        error = relative_error(engine_points(entity, surface_samples(spline)), blender)
        assert error < TOLERANCE, (obj.name, error)
        worst, valid = max(worst, error), valid + 1
    return worst, valid, refused


def valid_count(rng, order, flags):
    """A point count Blender accepts for the mode, a little above the order."""
    endpoint, bezier, cyclic = flags
    if bezier and cyclic:
        return (order - 1) * max(2, -(-(order + 1) // (order - 1)))
    return order + 1 + int(rng.integers(0, 3))


def test_every_surface_knot_mode_agrees_with_blender(bpy, nurbs_read):
    """All 8 flag sets x orders 2..6 on u (random v mode) and on v (random u mode) on grids
    of valid sizes, then every pair of flag sets on 7 x 7 and 10 x 10 subdivided patches at
    random orders, where many pairs are refused."""
    rng = np.random.default_rng(20261213)
    cases = []
    for flags, order in itertools.product(FLAGS, range(2, 7)):
        other = (FLAGS[rng.integers(8)], int(rng.integers(2, 7)))
        cases += [((flags, order), other), (other, (flags, order))]
    objects = []
    for index, ((flags_u, order_u), (flags_v, order_v)) in enumerate(cases):
        nu, nv = valid_count(rng, order_u, flags_u), valid_count(rng, order_v, flags_v)
        obj = grid_surface(bpy, f"grid{index}", nu, nv)
        spline = obj.data.splines[0]
        randomise_points(spline, rng, nu * nv)
        set_mode(spline, "u", flags_u, order_u)
        set_mode(spline, "v", flags_v, order_v)
        spline.resolution_u, spline.resolution_v = rng.integers(1, 4, size=2)
        place(obj, rng)
        objects.append(obj)
    for cuts, (flags_u, flags_v) in itertools.product((1, 2), itertools.product(FLAGS, FLAGS)):
        obj = primitive(bpy, "surface", cuts)
        spline = obj.data.splines[0]
        randomise_points(spline, rng, len(spline.points))
        set_mode(spline, "u", flags_u, rng.integers(2, 7))
        set_mode(spline, "v", flags_v, rng.integers(2, 7))
        spline.resolution_u, spline.resolution_v = 2, 2
        place(obj, rng)
        objects.append(obj)
    bpy.context.view_layer.update()
    worst, valid, refused = check_surface_objects(
        objects, nurbs_read, bpy.context.evaluated_depsgraph_get())
    assert valid >= len(cases) and refused >= 20
    print(f"surface modes: {valid} agree (worst {worst:.2e} of the diagonal), {refused} refused")


@pytest.mark.parametrize("cuts", [0, 1])
def test_surface_primitives_agree_with_blender(bpy, nurbs_read, cuts):
    """Blender's own primitives (their own modes and orders), random weights and transforms."""
    rng = np.random.default_rng(cuts)
    objects = []
    for kind in ("surface", "sphere", "torus", "cylinder", "circle", "curve"):
        obj = primitive(bpy, kind, cuts)
        spline = obj.data.splines[0]
        co = np.zeros(len(spline.points) * 4)
        spline.points.foreach_get("co", co)
        co = co.reshape(-1, 4)
        co[:, 3] *= rng.uniform(0.5, 2.0, len(co))
        set_points(spline, co)
        place(obj, rng)
        objects.append(obj)
    bpy.context.view_layer.update()
    worst, valid, refused = check_surface_objects(
        objects, nurbs_read, bpy.context.evaluated_depsgraph_get())
    # Subdividing breaks the Bezier-mode row counts of sphere, torus and cylinder (refused)
    assert (valid, refused) == ((6, 0) if cuts == 0 else (3, 3))
    assert any(o.data.splines[0].use_cyclic_u or o.data.splines[0].use_cyclic_v for o in objects)


def test_one_row_surface_splines_agree_with_blender(bpy, nurbs_read):
    """A SURFACE spline with one row is a curve (BKE_nurb_makeCurve's sampling)."""
    from offset_inspector.core.splines.bspline import BSplineCurve
    rng = np.random.default_rng(5)
    objects = []
    for flags, order in itertools.product(FLAGS, range(2, 7)):
        for count in (order, order + 1, 2 * (order - 1)):
            obj = link(bpy, bpy.data.curves.new("row", "SURFACE"), f"row{len(objects)}")
            spline = obj.data.splines.new("NURBS")
            spline.points.add(count - 1)
            randomise_points(spline, rng, count)
            set_mode(spline, "u", flags, order)
            spline.resolution_u = 3
            place(obj, rng)
            objects.append(obj)
    bpy.context.view_layer.update()
    worst, valid, refused = check_surface_objects(
        objects, nurbs_read, bpy.context.evaluated_depsgraph_get())
    assert valid > 80 and refused > 5
    assert isinstance(nurbs_read.entities_from_object(objects[0])[0], BSplineCurve)


def curve_object(bpy, name, kind, count, rng):
    data = bpy.data.curves.new(name, "CURVE")
    data.dimensions = "3D"
    obj = link(bpy, data, name)
    spline = data.splines.new(kind)
    if kind == "BEZIER":
        spline.bezier_points.add(count - 1)
        for point in spline.bezier_points:
            point.handle_left_type = point.handle_right_type = "FREE"
        for field in ("co", "handle_left", "handle_right"):
            spline.bezier_points.foreach_set(field, rng.uniform(-1, 1, count * 3))
    else:
        spline.points.add(count - 1)
        randomise_points(spline, rng, count)
    place(obj, rng)
    return obj


def world_control_points(obj, spline, count):
    if spline.type == "BEZIER":
        co = np.zeros(count * 3)
        spline.bezier_points.foreach_get("co", co)
        co = co.reshape(-1, 3)
    else:
        co = np.zeros(count * 4)
        spline.points.foreach_get("co", co)
        co = co.reshape(-1, 4)[:, :3]
    matrix = np.array(obj.matrix_world)
    return co @ matrix[:3, :3].T + matrix[:3, 3]


def curve_samples(spline, count):
    """Where Blender's geometry Curves sample a spline of a CURVE object."""
    if spline.type == "NURBS":
        import bpy
        return knot_mode(spline, "u", count).curve_parameters(spline.resolution_u,
                                                              bpy.app.version)
    if spline.type == "BEZIER":
        segments = count if spline.use_cyclic_u else count - 1
        t = np.arange(segments * spline.resolution_u) / spline.resolution_u
        return t if spline.use_cyclic_u else np.append(t, segments)
    return np.arange(count, dtype=float)


def test_curve_objects_agree_with_blender(bpy, nurbs_read):
    """CURVE objects: NURBS in every mode and order 2..6, Bezier and poly, open and cyclic."""
    from offset_inspector.core.errors import InputError
    rng = np.random.default_rng(11)
    objects = []
    for flags, order in itertools.product(FLAGS, range(2, 7)):
        for count in (order, order + 1, 2 * (order - 1), 3 * (order - 1)):
            obj = curve_object(bpy, f"nurbs{len(objects)}", "NURBS", count, rng)
            set_mode(obj.data.splines[0], "u", flags, order)
            obj.data.splines[0].resolution_u = int(rng.integers(1, 5))
            objects.append(obj)
    for kind, cyclic in itertools.product(("BEZIER", "POLY"), (False, True)):
        obj = curve_object(bpy, f"{kind}{cyclic}", kind, 5, rng)
        obj.data.splines[0].use_cyclic_u = cyclic
        obj.data.splines[0].resolution_u = 3
        objects.append(obj)
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    refused, drawn = 0, {"curve": 0, "polygon": 0, "point": 0}
    for obj in objects:
        spline = obj.data.splines[0]
        count = len(spline.bezier_points if spline.type == "BEZIER" else spline.points)
        blender = world_vertices(obj, depsgraph)
        problem = (knot_mode(spline, "u", count).problem(curve_object=True)
                   if spline.type == "NURBS" else None)
        polygon = world_control_points(obj, spline, count)
        if problem:
            with pytest.raises(InputError, match=re.escape(problem)):
                nurbs_read.entities_from_object(obj)
            # geometry Curves draw a refused NURBS spline as its control polygon
            assert relative_error(polygon, blender) < TOLERANCE
            refused += 1
            continue
        (entity,) = nurbs_read.entities_from_object(obj)
        drawing = (knot_mode(spline, "u", count).curve_drawing(spline.resolution_u,
                                                              bpy.app.version)
                   if spline.type == "NURBS" else "curve")
        drawn[drawing] += 1
        if drawing == "polygon":  # before 5.0: a cyclic spline at resolution 1
            assert relative_error(polygon, blender) < TOLERANCE
            continue
        if drawing == "point":  # before 5.0: one sample of an open spline, off the curve
            assert len(blender) == 1
            continue
        error = relative_error(entity.evaluate(curve_samples(spline, count)), blender, polygon)
        assert error < TOLERANCE, (obj.name, error)
    assert refused >= 10
    if bpy.app.version >= (5, 0, 0):
        assert drawn["polygon"] == drawn["point"] == 0
    else:
        assert drawn["polygon"] >= 5 and drawn["point"] >= 1
    assert drawn["curve"] > 100


def test_names_storage_and_refusals(bpy, nurbs_read):
    from offset_inspector.core.formats import exchange
    from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
    from offset_inspector.core.errors import InputError
    obj = primitive(bpy, "sphere")
    obj.name = "Ball"
    extra = obj.data.splines.new("NURBS")  # a second, one-row spline: a curve
    extra.points.add(4)
    extra.points.foreach_set("co", np.tile([0.0, 0.0, 0.0, 0.0], 5))
    with pytest.raises(InputError, match=r"Ball: spline 1: .*weights.* positive"):
        nurbs_read.entities_from_object(obj)
    extra.points.foreach_set("co", (np.arange(20) % 4 == 3).astype(float))
    entities = nurbs_read.entities_from_object(obj)
    assert [e.name for e in entities] == ["Ball.0", "Ball.1"]
    assert isinstance(entities[0], BSplineSurface) and isinstance(entities[1], BSplineCurve)
    assert nurbs_read.load(obj) is None
    nurbs_read.store(obj, entities)
    assert obj[nurbs_read.PROPERTY] == exchange.dumps(entities)
    loaded = nurbs_read.load(obj)
    assert exchange.dumps(loaded) == exchange.dumps(entities)
    np.testing.assert_array_equal(loaded[0].points, entities[0].points)
    obj[nurbs_read.PROPERTY] = '{"format": "offset-inspector", "version": 1, "entities": [1]}'
    with pytest.raises(InputError, match="Ball: stored data"):
        nurbs_read.load(obj)
    bpy.ops.mesh.primitive_cube_add()
    with pytest.raises(InputError, match="select SURFACE or CURVE"):
        nurbs_read.entities_from_object(bpy.context.object)


# --- Blender's float32 arithmetic, transliterated: the residual above is rounding, not a rule

F32 = np.float32


def basis_nurb_f32(t, order, pnts, knots):
    """curve.cc `basisNurb` in float32, statement by statement."""
    opp2 = order + pnts - 1
    basis = np.zeros(len(knots), dtype=F32)
    t = min(max(F32(t), knots[0]), knots[opp2])
    i1 = i2 = 0
    for i in range(opp2):
        if knots[i] != knots[i + 1] and knots[i] <= t <= knots[i + 1]:
            basis[i], i1, i2 = 1, max(i - order - 1, 0), i
            break
    for j in range(2, order + 1):
        if i2 + j >= order + pnts:
            i2 = opp2 - j
        for i in range(i1, i2 + 1):
            d = (t - knots[i]) * basis[i] / (knots[i + j - 1] - knots[i]) if basis[i] else F32(0)
            e = ((knots[i + j] - t) * basis[i + 1] / (knots[i + j] - knots[i + 1])
                 if basis[i + 1] else F32(0))
            basis[i] = d + e
    return basis


def sample_basis_f32(mode, samples):
    """`BKE_nurb_makeFaces`' parameters (u += ustep in float32) and their basis values."""
    knots = mode.knots().astype(F32)
    start, end = knots[mode.order - 1], knots[mode.unwrapped_count]
    step = (end - start) / F32(samples if mode.cyclic else samples - 1)
    bases, t = [], start
    for _ in range(samples):
        bases.append(basis_nurb_f32(t, mode.order, mode.unwrapped_count, knots))
        t = F32(t + step)
    return bases


def make_faces_f32(mode_u, mode_v, co, resolution_u, resolution_v):
    """`BKE_nurb_makeFaces` in float32; co (nv, nu, 4) as spline.points holds them."""
    rational = bool(np.any(co[..., 3] != 1))
    basis_v = sample_basis_f32(mode_v, mode_v.count * resolution_v)
    out = []
    for bu in sample_basis_f32(mode_u, mode_u.count * resolution_u):
        iu = np.flatnonzero(bu[:mode_u.unwrapped_count] > 0)
        for bv in basis_v:
            jv = np.flatnonzero(bv[:mode_v.unwrapped_count] > 0)
            cps = co[np.ix_(jv % mode_v.count, iu % mode_u.count)]
            factors = [[bu[i] * bv[j] * (cps[a, c, 3] if rational else F32(1))
                        for c, i in enumerate(iu)] for a, j in enumerate(jv)]
            if rational:
                total = F32(0)
                for f in itertools.chain(*factors):
                    total = F32(total + f)
                factors = [[f / total for f in row] for row in factors]
            point = np.zeros(3, dtype=F32)
            for a, c in itertools.product(range(len(jv)), range(len(iu))):
                if factors[a][c] != 0:
                    point = (point + cps[a, c, :3] * factors[a][c]).astype(F32)
            out.append(point)
    return np.array(out)


def test_blender_tessellation_is_these_rules_in_float32(bpy):
    """With the knots and sample parameters of core.formats.blender_knots, a float32 transliteration
    of makeFaces gives Blender's vertices bit for bit, so the residual of the engine's double
    precision evaluation is Blender's rounding."""
    rng = np.random.default_rng(8)
    obj = primitive(bpy, "surface", 1)
    spline = obj.data.splines[0]
    spline.resolution_u = spline.resolution_v = 2
    for flags_u, flags_v, order_u, order_v in [
            ((True, False, False), (False, True, True), 4, 2),
            ((False, False, True), (True, True, False), 5, 3),
            ((False, True, False), (True, False, True), 3, 4)]:
        co = np.concatenate([rng.uniform(-1, 1, (49, 3)), rng.uniform(0.5, 2, (49, 1))], 1)
        set_points(spline, co)
        set_mode(spline, "u", flags_u, order_u)
        set_mode(spline, "v", flags_v, order_v)
        evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        mesh = evaluated.to_mesh()
        blender = np.zeros(len(mesh.vertices) * 3, dtype=F32)
        mesh.vertices.foreach_get("co", blender)
        evaluated.to_mesh_clear()
        ported = make_faces_f32(knot_mode(spline, "u", 7), knot_mode(spline, "v", 7),
                                co.reshape(7, 7, 4).astype(F32), 2, 2)
        np.testing.assert_array_equal(ported, blender.reshape(-1, 3))
