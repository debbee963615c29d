"""Every operator that needs the exact data takes a plain NURBS selection as it is (one helper,
bridge.nurbs_read.exact_entities): the result is the very result of the converted object, and
the object itself is not changed (nothing stored on it, its splines as they were). A selection
with no exact data at all is refused and the scene is left as it was."""
import json

import numpy as np
import pytest

from ..support import mesh_coordinates

OPERATORS = {
    "offset": dict(method='ELBER', distance=0.3, tolerance=1e-3),
    "exact_patches": dict(grid=(2, 2)),
    "shell_preview": dict(),
    "paint": dict(diagnostic='CUSP', distance=0.3),
}


def fresh_torus(bpy):
    from offset_inspector.bridge.render import clear_scene
    clear_scene()
    bpy.ops.surface.primitive_nurbs_surface_torus_add(location=(0.5, -1.0, 2.0),
                                                     rotation=(0.3, 0.2, 0.1))
    return bpy.context.object


def control_points(obj):
    points = obj.data.splines[0].points
    co = np.zeros(4 * len(points))
    points.foreach_get("co", co)
    return co


def made(bpy):
    """{name: vertex coordinates} of the mesh objects the operator left selected."""
    return {o.name: mesh_coordinates(o) for o in bpy.context.selected_objects}


@pytest.mark.parametrize("operator", sorted(OPERATORS))
def test_a_plain_nurbs_selection_gives_the_result_of_the_converted_one(bpy, addon, operator):
    run = getattr(bpy.ops.offset_inspector, operator)
    name = fresh_torus(bpy).name
    assert bpy.ops.offset_inspector.convert() == {'FINISHED'}
    assert run(**OPERATORS[operator]) == {'FINISHED'}
    expected = made(bpy)

    plain = fresh_torus(bpy)  # never converted
    assert plain.name == name
    points = control_points(plain)
    assert run(**OPERATORS[operator]) == {'FINISHED'}
    got = made(bpy)
    assert sorted(got) == sorted(expected) and plain.name not in got
    for name, vertices in expected.items():
        np.testing.assert_array_equal(got[name], vertices)
    assert addon.bridge.nurbs_read.PROPERTY not in plain  # read, not converted in place
    np.testing.assert_array_equal(control_points(plain), points)


def test_export_writes_a_plain_nurbs_selection_as_convert_would_store_it(bpy, addon, tmp_path):
    plain = fresh_torus(bpy)
    path = tmp_path / "torus.json"
    assert bpy.ops.offset_inspector.export_json(filepath=str(path)) == {'FINISHED'}
    assert addon.bridge.nurbs_read.PROPERTY not in plain
    assert bpy.ops.offset_inspector.convert() == {'FINISHED'}
    stored = json.loads(plain[addon.bridge.nurbs_read.PROPERTY])
    assert json.loads(path.read_text()) == stored


def scene_state(bpy):
    return (sorted(bpy.data.objects.keys()), len(bpy.data.meshes), len(bpy.data.curves),
            sorted((o.name, o.hide_get()) for o in bpy.context.view_layer.objects))


@pytest.mark.parametrize("operator, message", [
    ("offset", "the selection carries no exact spline data"),
    ("exact_patches", "select B-spline surfaces"),
    ("shell_preview", "the selection carries no exact surface data"),
    ("paint", "no exact spline data to inspect"),
])
def test_a_selection_without_exact_data_is_refused_and_changes_nothing(bpy, operator, message):
    bpy.ops.mesh.primitive_cube_add()  # selected, a mesh: no splines, nothing stored
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match=message):
        getattr(bpy.ops.offset_inspector, operator)(**OPERATORS[operator])
    assert scene_state(bpy) == before
