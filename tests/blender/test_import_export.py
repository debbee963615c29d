"""The convert / export_json / import_json operators of the installed extension, in the real bpy.

Convert keeps the exact data on the objects and changes nothing else; export -> import ->
export gives the same numbers; an imported surface is a NURBS object that Blender tessellates
exactly like the entity when its knot modes can hold it, a mesh otherwise; bad files and
selections without NURBS objects are refused with a message and nothing is created or stored.
"""
import json
import re

import numpy as np
import pytest

from ..support import set_points, world_vertices

TOLERANCE = 1e-5


def select_only(bpy, objects):
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in objects)
    bpy.context.view_layer.objects.active = objects[0] if objects else None


def nurbs_scene(bpy, rng):
    """Sphere, torus and a patch (random weights, transformed) and a NURBS curve object."""
    objects = []
    for kind in ("sphere", "torus", "surface"):
        getattr(bpy.ops.surface, f"primitive_nurbs_surface_{kind}_add")()
        obj = bpy.context.object
        spline = obj.data.splines[0]
        co = np.zeros(len(spline.points) * 4)
        spline.points.foreach_get("co", co)
        co = co.reshape(-1, 4)
        co[:, 3] = rng.uniform(0.5, 2.0, len(co))
        set_points(spline, co)
        obj.location, obj.rotation_euler = rng.normal(size=3), rng.normal(size=3)
        objects.append(obj)
    bpy.ops.curve.primitive_nurbs_curve_add()
    objects.append(bpy.context.object)
    bpy.context.view_layer.update()
    return objects


def assert_same_points(a, b):
    assert a.shape == b.shape and len(a)
    assert np.abs(a - b).max() < TOLERANCE * np.linalg.norm(b.max(axis=0) - b.min(axis=0))


def control_points(obj):
    spline = obj.data.splines[0]
    co = np.zeros(len(spline.points) * 4)
    spline.points.foreach_get("co", co)
    return co


def entity_lines(path):
    """The entities of an exchange file, one exact line each (exchange writes one per line)."""
    return sorted(line.rstrip(",") for line in path.read_text().splitlines()[1:-1])


def test_convert_stores_the_data_and_changes_nothing_else(bpy, tmp_path):
    from offset_inspector.bridge import nurbs_read
    from offset_inspector.core.formats import exchange
    objects = nurbs_scene(bpy, np.random.default_rng(1))
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.object
    select_only(bpy, objects + [cube])
    before = [(control_points(o), np.array(o.matrix_world), world_vertices(o)) for o in objects]
    assert bpy.ops.offset_inspector.convert() == {'FINISHED'}
    for obj, (co, matrix, vertices) in zip(objects, before):
        assert obj[nurbs_read.PROPERTY] == exchange.dumps(nurbs_read.entities_from_object(obj))
        np.testing.assert_array_equal(control_points(obj), co)
        np.testing.assert_array_equal(np.array(obj.matrix_world), matrix)
        np.testing.assert_array_equal(world_vertices(obj), vertices)
        assert set(obj.keys()) == {nurbs_read.PROPERTY, nurbs_read.PLACEMENT_PROPERTY,
                                   nurbs_read.OWNER_PROPERTY, nurbs_read.SHAPE_PROPERTY}
        assert obj[nurbs_read.SHAPE_PROPERTY] == nurbs_read.shape_fingerprint(obj)
        assert not nurbs_read.stored_data_outdated(obj)
        assert obj[nurbs_read.OWNER_PROPERTY] == obj.name
        np.testing.assert_array_equal(np.reshape(obj[nurbs_read.PLACEMENT_PROPERTY], (4, 4)),
                                      matrix)
    assert nurbs_read.PROPERTY not in cube


def test_convert_refuses_selections_it_cannot_convert(bpy):
    from offset_inspector.bridge import nurbs_read
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.object
    select_only(bpy, [cube])
    with pytest.raises(RuntimeError, match="Select one or more NURBS surface or curve objects"):
        bpy.ops.offset_inspector.convert()
    select_only(bpy, [])
    with pytest.raises(RuntimeError, match="Select one or more NURBS"):
        bpy.ops.offset_inspector.convert()
    # one good object and one Blender refuses: nothing is stored on either
    bad, good = nurbs_scene(bpy, np.random.default_rng(2))[:2]  # sphere: 5 points in u
    bad.data.splines[0].use_cyclic_u = False
    bad.data.splines[0].use_endpoint_u = False
    bad.data.splines[0].order_u = 5  # 5 points: a non-endpoint Bezier needs 6
    bad.name = "Broken"
    select_only(bpy, [good, bad])
    expected = re.escape("Broken: spline 0: Blender cannot evaluate it in U")
    with pytest.raises(RuntimeError, match=expected):
        bpy.ops.offset_inspector.convert()
    assert all(nurbs_read.PROPERTY not in o for o in bpy.data.objects)


def test_export_import_export_gives_the_same_numbers(bpy, tmp_path):
    objects = nurbs_scene(bpy, np.random.default_rng(3))
    select_only(bpy, objects)
    assert bpy.ops.offset_inspector.convert() == {'FINISHED'}
    first, second = tmp_path / "first.json", tmp_path / "second.json"
    assert bpy.ops.offset_inspector.export_json(filepath=str(first)) == {'FINISHED'}
    existing = set(bpy.data.objects)
    assert bpy.ops.offset_inspector.import_json(filepath=str(first)) == {'FINISHED'}
    imported = [o for o in bpy.data.objects if o not in existing]
    assert sorted(o.type for o in imported) == ["CURVE", "SURFACE", "SURFACE", "SURFACE"]
    assert set(bpy.context.selected_objects) == set(imported)
    assert bpy.context.view_layer.objects.active in imported
    # Blender holds them exactly: the same tessellation as the originals, in world space
    by_name = {o.name: o for o in objects}
    for obj in imported:
        original = by_name[json.loads(obj["offset_inspector_data"])["entities"][0]["name"]]
        assert_same_points(world_vertices(obj), world_vertices(original))
    assert bpy.ops.offset_inspector.export_json(filepath=str(second)) == {'FINISHED'}
    assert entity_lines(second) == entity_lines(first)


def write_file(path, entities):
    from offset_inspector.core.formats import exchange
    exchange.write(path, entities)
    return path


def test_imported_surfaces_are_exact_nurbs_or_meshes(bpy, tmp_path):
    """Knots Blender's modes hold (up to an affine map) -> NURBS with the same tessellation
    as the entity at the mapped parameters; general knots -> a mesh; both keep the data."""
    from offset_inspector.core.formats.blender_knots import KnotMode, fit_direction
    from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
    from offset_inspector.core.splines.triangular import TriangularBezier
    rng = np.random.default_rng(4)
    periodic = KnotMode(6, 4, cyclic=True)
    wrap = periodic.wrap_indices()
    entities = [
        BSplineSurface((3, 2), ([0, 0, 0, 0, 0.5, 1, 1, 1, 1], np.arange(9) * 0.25 - 1),
                       rng.normal(size=(5, 6, 3)), rng.uniform(0.5, 2, (5, 6)), "clamped"),
        BSplineSurface((3, 3), (periodic.knots() * 0.1, [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 2]),
                       rng.normal(size=(6, 7, 3))[wrap], None, "periodic"),
        BSplineSurface((2, 2), ([0, 0, 0, 0.3, 1, 1, 1], [0, 0, 0, 1, 1, 1]),
                       rng.normal(size=(4, 3, 3)), None, "general"),
        BSplineCurve(3, [0, 0, 0, 0, 0.2, 1, 1, 1, 1], rng.normal(size=(5, 3)), None, "bent"),
        TriangularBezier.canonical(2, rng.normal(size=(6, 3)), rng.uniform(0.5, 2, 6),
                                   name="tri"),
    ]
    path = write_file(tmp_path / "in.json", entities)
    existing = set(bpy.data.objects)
    assert bpy.ops.offset_inspector.import_json(filepath=str(path)) == {'FINISHED'}
    imported = {o.name: o for o in bpy.data.objects if o not in existing}
    assert {n: o.type for n, o in imported.items()} == {
        "clamped": "SURFACE", "periodic": "SURFACE", "general": "MESH", "bent": "CURVE",
        "tri": "MESH"}
    assert imported["bent"].data.splines[0].type == "POLY"
    periodic_spline = imported["periodic"].data.splines[0]
    assert periodic_spline.use_cyclic_u and periodic_spline.point_count_u == 6
    for entity in entities[:2]:
        obj, params = imported[entity.name], []
        spline = obj.data.splines[0]
        for axis, name in enumerate("uv"):
            mode, scale, shift = fit_direction(entity.knots[axis], entity.degree[axis],
                                               entity.homogeneous(), axis)
            blender = KnotMode(getattr(spline, f"point_count_{name}"),
                               getattr(spline, f"order_{name}"),
                               getattr(spline, f"use_endpoint_{name}"),
                               getattr(spline, f"use_bezier_{name}"),
                               getattr(spline, f"use_cyclic_{name}"))
            assert blender == mode
            resolution = getattr(spline, f"resolution_{name}")
            params.append(scale * blender.surface_parameters(resolution) + shift)
        engine = entity.evaluate(params[0], params[1], grid=True).reshape(-1, 3)
        assert_same_points(engine, world_vertices(obj))
    for name in ("general", "tri"):
        mesh = imported[name].data
        assert len(mesh.polygons) and "oi_patch" in mesh.attributes
    again = tmp_path / "again.json"
    select_only(bpy, list(imported.values()))
    assert bpy.ops.offset_inspector.export_json(filepath=str(again)) == {'FINISHED'}
    assert entity_lines(again) == entity_lines(path)


def test_a_bpt_file_imports_as_json_does(bpy):
    """The teapot's .bpt (tests/data: 32 bicubic Bezier patches) through Import JSON: one
    exact NURBS surface per patch, its data the engine's reading of the file, in one step;
    a broken .bpt is refused with nothing created."""
    from offset_inspector.core.formats import bpt
    from ..conftest import TEAPOT
    existing = set(bpy.data.objects)
    assert bpy.ops.offset_inspector.import_json(filepath=str(TEAPOT)) == {'FINISHED'}
    imported = [o for o in bpy.data.objects if o not in existing]
    patches = bpt.read(TEAPOT)
    assert len(imported) == len(patches) == 32
    assert {o.type for o in imported} == {"SURFACE"}
    by_name = {o.name: o for o in imported}
    for patch in patches:
        spline = by_name[patch.name].data.splines[0]   # Blender's points: u runs fastest
        co = np.array([p.co[:] for p in spline.points]).reshape(
            spline.point_count_v, spline.point_count_u, 4)
        np.testing.assert_allclose(co[..., :3].transpose(1, 0, 2), patch.points, atol=1e-6)
        np.testing.assert_allclose(co[..., 3], 1.0)
    broken = TEAPOT.parent / "does-not-exist.bpt"
    names = sorted(o.name for o in bpy.data.objects)
    with pytest.raises(RuntimeError, match="no such file|not a file|cannot"):
        bpy.ops.offset_inspector.import_json(filepath=str(broken))
    assert sorted(o.name for o in bpy.data.objects) == names


@pytest.mark.parametrize("text, message", [
    ("{not json", "not JSON"),
    ('{"format": "other", "version": 1, "entities": []}', "field 'format'"),
    ('{"format": "offset-inspector", "version": 1, "entities": [{"kind": "bspline_curve",'
     ' "name": "ok", "degree": 1, "knots": [0, 0, 1, 1], "points": [[0, 0, 0], [1, 0, 0]]},'
     ' {"kind": "bspline_curve", "name": "bad", "degree": 1, "knots": [0, 1, 0.5, 1],'
     ' "points": [[0, 0, 0], [1, 0, 0]]}]}', "bad: field 'knots' has decreasing knots"),
    ('{"format": "offset-inspector", "version": 1, "entities": []}', "holds no surface"),
])
def test_bad_files_are_refused_and_nothing_is_created(bpy, tmp_path, text, message):
    nurbs_scene(bpy, np.random.default_rng(5))
    path = tmp_path / "bad.json"
    path.write_text(text)
    names = sorted(o.name for o in bpy.data.objects)
    curves, meshes = len(bpy.data.curves), len(bpy.data.meshes)
    with pytest.raises(RuntimeError, match=re.escape(message)):
        bpy.ops.offset_inspector.import_json(filepath=str(path))
    assert sorted(o.name for o in bpy.data.objects) == names
    assert (len(bpy.data.curves), len(bpy.data.meshes)) == (curves, meshes)


def test_export_refuses_a_selection_without_data(bpy, tmp_path):
    bpy.ops.mesh.primitive_cube_add()  # a mesh: no splines, nothing stored
    bpy.ops.object.select_all(action='SELECT')
    path = tmp_path / "out.json"
    with pytest.raises(RuntimeError, match="Select NURBS surfaces or curves"):
        bpy.ops.offset_inspector.export_json(filepath=str(path))
    assert not path.exists()


def test_convert_of_a_mixed_selection_says_what_it_skipped(bpy, capfd):
    from offset_inspector.bridge import nurbs_read
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.object
    bpy.ops.surface.primitive_nurbs_surface_torus_add()
    torus = bpy.context.object
    select_only(bpy, [cube, torus])
    assert bpy.ops.offset_inspector.convert() == {'FINISHED'}
    assert nurbs_read.PROPERTY in torus and nurbs_read.PROPERTY not in cube
    out = capfd.readouterr()
    assert f"Skipped 1 object(s) that are not NURBS surfaces or curves: {cube.name}" in (
        out.out + out.err)
