"""The offset operator's behaviour common to every method: it refuses what it cannot offset,
with a message, and leaves the scene as it was (a selection without exact data:
tests/blender/test_nurbs_selection.py)."""
import pytest


def scene_state(bpy):
    return sorted(bpy.data.objects.keys()), len(bpy.data.meshes), len(bpy.data.curves)


def test_a_method_that_fails_changes_nothing(bpy, addon, monkeypatch):
    bpy.ops.surface.primitive_nurbs_surface_sphere_add()
    bpy.ops.offset_inspector.convert()
    sphere = bpy.context.object
    stored = sphere["offset_inspector_data"]
    before = scene_state(bpy)
    monkeypatch.setitem(addon.core.offset.METHODS, "elber", "no_such_method_module")
    with pytest.raises(RuntimeError, match="offset method 'elber': not available yet"):
        bpy.ops.offset_inspector.offset(method='ELBER', distance=0.5, tolerance=1e-3)
    assert scene_state(bpy) == before
    assert sphere["offset_inspector_data"] == stored
