"""Undo in the real bpy: every operator that changes the scene is one undo step that puts the
scene back as it was (objects, their visibility, the source's data, the panel's last result),
and the live shell preview keeps working on what undo brings back."""
import pytest

from ..support import converted


def state(bpy):
    return (sorted(bpy.data.objects.keys()),
            sorted((o.name, o.hide_get()) for o in bpy.context.view_layer.objects),
            {o.name: o.get("offset_inspector_data") for o in bpy.data.objects},
            bpy.context.scene.offset_inspector.last_result)


def undo(bpy):
    with bpy.context.temp_override(window=bpy.context.window_manager.windows[0]):
        assert bpy.ops.ed.undo() == {'FINISHED'}


@pytest.mark.parametrize("operator, options", [
    ("paint", dict(diagnostic='CUSP', distance=0.5)),
    ("offset", dict()),
    ("shell_preview", dict()),
    ("exact_patches", dict(grid=(1, 1))),
])
def test_each_operator_is_one_undo_step(bpy, operator, options):
    converted(bpy, "sphere")
    bpy.ops.ed.undo_push(message="converted")
    before = state(bpy)
    # EXEC_DEFAULT with undo: as a button press in the panel runs it
    assert getattr(bpy.ops.offset_inspector, operator)('EXEC_DEFAULT', True,
                                                       **options) == {'FINISHED'}
    assert state(bpy) != before
    undo(bpy)
    assert state(bpy) == before


def test_the_shell_slider_moves_a_shell_brought_back_by_undo(bpy):
    from offset_inspector.bridge import shell_objects
    converted(bpy, "sphere")
    settings = bpy.context.scene.offset_inspector
    settings.shell_follows_distance = False
    assert bpy.ops.offset_inspector.shell_preview('EXEC_DEFAULT', True) == {'FINISHED'}
    bpy.ops.ed.undo_push(message="shell")
    bpy.ops.mesh.primitive_cube_add()
    bpy.ops.ed.undo_push(message="cube")
    undo(bpy)  # the scene's data is read back: Python references taken before are stale
    (shell,) = shell_objects.scene_shells(bpy.context.scene)
    first = [tuple(v.co) for v in shell.data.vertices]
    bpy.context.scene.offset_inspector.shell_thickness = 0.3
    (shell,) = shell_objects.scene_shells(bpy.context.scene)
    assert [tuple(v.co) for v in shell.data.vertices] != first
