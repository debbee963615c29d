"""Hostile data inside Blender (issue 18): what the batch refuses in one line, the operators
refuse with one {'ERROR'} report, leaving the scene as it was; a linked duplicate and a moved
object are offset where they are, named after themselves."""
import json

import numpy as np
import pytest

OPERATOR_CALLS = {
    "offset": dict(method='ELBER', distance=0.5),
    "paint": dict(diagnostic='CURVATURE'),
    "export_json": None,  # needs a file path: filled in by the test
    "exact_patches": dict(grid=(2, 2)),
}


def scene_state(bpy):
    return (sorted(bpy.data.objects.keys()), len(bpy.data.meshes), len(bpy.data.curves),
            sorted((o.name, o.hide_get()) for o in bpy.context.view_layer.objects))


def converted_sphere(bpy, **options):
    bpy.ops.surface.primitive_nurbs_surface_sphere_add(radius=2.0, **options)
    assert bpy.ops.offset_inspector.convert() == {'FINISHED'}
    return bpy.context.object


def stored(obj):
    return json.loads(obj["offset_inspector_data"])


def deep(text_doc):
    """The stored document with its first entity's points nested 5000 levels deep (written by
    hand: json.dumps would recurse)."""
    doc = json.loads(text_doc)
    del doc["entities"][0]["points"]
    marker = '"entities": [{'
    nested = "[" * 5000 + "0.0" + "]" * 5000
    return json.dumps(doc).replace(marker, marker + f'"points": {nested}, ', 1)


def long_integer(text_doc):
    doc = json.loads(text_doc)
    text = json.dumps(doc)
    return text.replace('"degree": [2, 2]', '"degree": [' + "9" * 5000 + ', 2]', 1)


@pytest.mark.parametrize("spoil", [deep, long_integer], ids=["nested-5000", "integer-5000-digits"])
@pytest.mark.parametrize("operator", sorted(OPERATOR_CALLS))
def test_corrupt_stored_data_is_refused_in_one_line_and_changes_nothing(bpy, addon, tmp_path,
                                                                       spoil, operator):
    sphere = converted_sphere(bpy)
    sphere["offset_inspector_data"] = spoil(sphere["offset_inspector_data"])
    before = scene_state(bpy)
    kwargs = OPERATOR_CALLS[operator]
    if kwargs is None:
        kwargs = dict(filepath=str(tmp_path / "out.json"))
    with pytest.raises(RuntimeError) as raised:
        getattr(bpy.ops.offset_inspector, operator)(**kwargs)
    message = str(raised.value)
    assert "SurfSphere: stored data" in message and "Traceback" not in message
    assert len(message.strip().splitlines()) == 1, message
    assert scene_state(bpy) == before
    assert not (tmp_path / "out.json").exists()


@pytest.mark.parametrize("spoil", [deep, long_integer], ids=["nested-5000", "integer-5000-digits"])
def test_importing_a_corrupt_file_is_refused_in_one_line(bpy, addon, tmp_path, spoil):
    sphere = converted_sphere(bpy)
    path = tmp_path / "bad.json"
    path.write_text(spoil(sphere["offset_inspector_data"]))
    before = scene_state(bpy)
    with pytest.raises(RuntimeError) as raised:
        bpy.ops.offset_inspector.import_json(filepath=str(path))
    assert len(str(raised.value).strip().splitlines()) == 1 and "bad.json" in str(raised.value)
    assert scene_state(bpy) == before


def test_painting_cusps_at_a_distance_that_is_not_a_number_is_refused(bpy, addon):
    converted_sphere(bpy)
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match="distance"):
        bpy.ops.offset_inspector.paint(diagnostic='CUSP', distance=float("nan"))
    assert scene_state(bpy) == before


def test_exact_patches_of_an_object_scaled_to_zero_is_refused(bpy, addon):
    bpy.ops.surface.primitive_nurbs_surface_surface_add()
    obj = bpy.context.object
    obj.scale = (0.0, 0.0, 0.0)
    bpy.context.view_layer.update()
    before = scene_state(bpy)
    with pytest.raises(RuntimeError) as raised:
        bpy.ops.offset_inspector.exact_patches(grid=(2, 2))
    assert len(str(raised.value).strip().splitlines()) == 1
    assert scene_state(bpy) == before


def test_a_linked_duplicate_moved_away_is_offset_where_it_is_and_named_after_itself(bpy, addon):
    """The stored data is the original's, in world space where it was converted: a linked
    duplicate (same curve data, its own object and custom properties copied) moved by +5 in x,
    and the original moved after converting, are offset where they are now."""
    original = converted_sphere(bpy)
    bpy.ops.object.duplicate_move_linked(TRANSFORM_OT_translate={"value": (5.0, 0.0, 0.0)})
    duplicate = bpy.context.object
    assert duplicate is not original and duplicate.data is original.data
    bpy.context.view_layer.update()
    (entity,) = addon.bridge.nurbs_read.exact_entities(duplicate)
    assert entity.name == duplicate.name
    corners = entity.points.reshape(-1, 3)
    centre = 0.5 * (corners.min(axis=0) + corners.max(axis=0))
    np.testing.assert_allclose(centre, [5.0, 0.0, 0.0], atol=1e-5)
    original.location = (0.0, 0.0, 3.0)
    bpy.context.view_layer.update()
    (moved,) = addon.bridge.nurbs_read.exact_entities(original)
    corners = moved.points.reshape(-1, 3)
    centre = 0.5 * (corners.min(axis=0) + corners.max(axis=0))
    np.testing.assert_allclose(centre, [0.0, 0.0, 3.0], atol=1e-5)
