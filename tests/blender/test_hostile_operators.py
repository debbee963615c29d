"""Hostile data inside Blender (issue 18): what the batch refuses in one line, the operators
refuse with one {'ERROR'} report, leaving the scene as it was; a linked duplicate and a moved
object are offset where they are, named after themselves."""
import json

import numpy as np
import pytest

OPERATOR_CALLS = {
    "offset": dict(method='ELBER', distance=0.5),
    "paint": dict(diagnostic='CURVATURE'),
    "export_json": None,  # needs a file path: filled in by the test (OUTPUT_FILES)
    "export_cad": None,
    "exact_patches": dict(grid=(2, 2)),
}
OUTPUT_FILES = {"export_json": "out.json", "export_cad": "out.stp"}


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
        kwargs = dict(filepath=str(tmp_path / OUTPUT_FILES[operator]))
    with pytest.raises(RuntimeError) as raised:
        getattr(bpy.ops.offset_inspector, operator)(**kwargs)
    message = str(raised.value)
    assert "SurfSphere: stored data" in message and "Traceback" not in message
    assert len(message.strip().splitlines()) == 1, message
    assert scene_state(bpy) == before
    assert list(tmp_path.iterdir()) == []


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


# ---------------------------------------------------------------- the batch's rule for lengths

def rule_message(addon, check, *args):
    """The message core.offset's check gives (the batch's words: tests/batch/test_fuzz_batch.py)."""
    with pytest.raises(addon.core.errors.InputError) as refused:
        check(*args)
    return str(refused.value)


def assert_refused_at_once(bpy, call, message):
    """The operator raises {'ERROR'} with `message` in one line, within a second (before any
    work: an absurd distance ran 23-118 s before), and the scene is as it was."""
    import time
    before = scene_state(bpy)
    start = time.perf_counter()
    with pytest.raises(RuntimeError) as raised:
        call()
    assert time.perf_counter() - start < 1.0
    text = str(raised.value).strip()
    assert message in text and len(text.splitlines()) == 1, text
    assert scene_state(bpy) == before


LENGTHS = [1e9, 1e30, -1e30, float("inf"), float("nan")]


def held(value):
    """The value a Blender FloatProperty holds for `value`: inf is clamped to float32's
    largest (3.4e38: absurd for the model, no longer "not finite")."""
    largest = float(np.finfo(np.float32).max)
    return float(np.clip(value, -largest, largest)) if not np.isnan(value) else value


@pytest.mark.parametrize("distance", LENGTHS, ids=str)
@pytest.mark.parametrize("operator", ["offset", "paint"])
def test_a_distance_the_batch_refuses_is_refused_in_its_words(bpy, addon, operator, distance):
    sphere = converted_sphere(bpy)
    entities = addon.bridge.nurbs_read.exact_entities(sphere)
    message = rule_message(addon, addon.core.offset.check_distance_scale, entities,
                           held(distance))
    kwargs = dict(method='ELBER') if operator == "offset" else dict(diagnostic='CUSP')
    assert_refused_at_once(bpy, lambda: getattr(bpy.ops.offset_inspector, operator)(
        distance=distance, **kwargs), message)


@pytest.mark.parametrize("end", [1e9, float("nan")], ids=str)
def test_a_ramp_s_end_distance_is_held_to_the_same_rule(bpy, addon, end):
    sphere = converted_sphere(bpy)
    entities = addon.bridge.nurbs_read.exact_entities(sphere)
    message = rule_message(addon, addon.core.offset.check_distance_scale, entities, held(end),
                           "distance end")
    assert_refused_at_once(bpy, lambda: bpy.ops.offset_inspector.offset(
        method='ELBER', distance=0.1, distance_source='RAMP_U', distance_end=end), message)


@pytest.mark.parametrize("tolerance", [-1.0, float("nan"), -float("inf")], ids=str)
def test_a_tolerance_the_batch_refuses_is_refused_not_clamped(bpy, addon, tolerance):
    """A negative tolerance is kept as given (not clamped to 0, automatic) and refused; so is
    one that is not finite. 0 stays the automatic tolerance (docs/DESIGN.md)."""
    converted_sphere(bpy)
    message = rule_message(addon, addon.core.offset.check_tolerance, held(tolerance))
    assert_refused_at_once(bpy, lambda: bpy.ops.offset_inspector.offset(
        method='ELBER', distance=0.1, tolerance=tolerance), message)
    settings = bpy.context.scene.offset_inspector
    settings.tolerance = -1.0
    assert settings.tolerance == -1.0  # kept, so that Offset refuses it instead of clamping


@pytest.mark.parametrize("thickness", [0.0, float("nan"), float("inf"), 1e9], ids=str)
def test_a_shell_thickness_the_rule_refuses_is_refused_and_moves_no_shell(bpy, addon, thickness):
    sphere = converted_sphere(bpy)
    settings = bpy.context.scene.offset_inspector
    settings.shell_follows_distance = False
    settings.shell_thickness = 0.2
    assert bpy.ops.offset_inspector.shell_preview() == {'FINISHED'}
    shell = bpy.context.object
    vertices = np.empty(3 * len(shell.data.vertices))
    shell.data.vertices.foreach_get("co", vertices)
    settings.shell_thickness = thickness  # the live update leaves a refused one alone
    if thickness != 0:
        moved = np.empty_like(vertices)
        shell.data.vertices.foreach_get("co", moved)
        np.testing.assert_array_equal(moved, vertices)
    sphere.hide_set(False)
    bpy.ops.object.select_all(action='DESELECT')
    sphere.select_set(True)
    surfaces = addon.bridge.nurbs_read.exact_entities(sphere)
    message = rule_message(addon, addon.core.offset.check_thickness, surfaces,
                           settings.shell_thickness)  # (as the scene holds it)
    assert_refused_at_once(bpy, bpy.ops.offset_inspector.shell_preview, message)
