"""Never stale (issue 16): the stored exact data and every inspection mesh know the source
state they were made from; an operator on a source edited (a control point) or moved since
Convert works on it as it is now and says in one report line that it re-converted it; the
inspection meshes of a changed source are stale until painted again (Refresh Inspections)."""
import numpy as np
import pytest

from ..support import set_points


@pytest.fixture
def patch(bpy):
    """Blender's NURBS surface primitive (a 4 x 4 patch in the plane z = 0), converted and
    painted (curvature)."""
    bpy.ops.surface.primitive_nurbs_surface_surface_add()
    obj = bpy.context.object
    assert bpy.ops.offset_inspector.convert() == {'FINISHED'}
    assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    return obj


def vertices(obj):
    co = np.zeros(3 * len(obj.data.vertices))
    obj.data.vertices.foreach_get("co", co)
    return co.reshape(-1, 3) @ np.array(obj.matrix_world)[:3, :3].T + np.array(
        obj.matrix_world)[:3, 3]


def raise_point(obj, index, height):
    spline = obj.data.splines[0]
    co = np.zeros(4 * len(spline.points))
    spline.points.foreach_get("co", co)
    co = co.reshape(-1, 4)
    co[index, 2] += height
    set_points(spline, co.ravel())


def expected_vertices(obj):
    """The inspection mesh of the object's splines as they are now (read afresh)."""
    from offset_inspector.bridge import nurbs_read
    from offset_inspector.core.inspection import diagnostics
    return diagnostics.inspection_mesh(nurbs_read.entities_from_object(obj)).mesh.vertices


def reselect(bpy, obj):
    bpy.ops.object.select_all(action='DESELECT')
    obj.hide_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj


def test_an_edited_control_point_is_re_converted_and_the_inspection_follows(bpy, addon, patch,
                                                                           capfd):
    nurbs_read, inspection = addon.bridge.nurbs_read, addon.bridge.inspection
    mesh = bpy.data.objects[f"{patch.name} inspection"]
    before = vertices(mesh)[:, 2].max()
    assert not inspection.is_stale(mesh) and not nurbs_read.stored_data_outdated(patch)
    assert addon.ui.panel.stale_marks(bpy.context.scene) == []
    raise_point(patch, 5, 1.0)  # an inner point of the 4 x 4 net
    assert nurbs_read.stored_data_outdated(patch) and inspection.is_stale(mesh)
    assert addon.ui.panel.stale_marks(bpy.context.scene) == [
        f"{mesh.name}: stale, {patch.name} changed since painted"]
    capfd.readouterr()
    reselect(bpy, patch)
    assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    said = [line for line in capfd.readouterr().out.splitlines() if "Re-converted" in line]
    assert len(said) == 1 and patch.name in said[0], said
    after = vertices(mesh)
    assert after[:, 2].max() > before + 0.2  # the raised point pulls the surface up
    np.testing.assert_allclose(after, expected_vertices(patch), atol=1e-5)
    assert not nurbs_read.stored_data_outdated(patch) and not inspection.is_stale(mesh)
    assert addon.ui.panel.stale_marks(bpy.context.scene) == []
    (stored,) = nurbs_read.load(patch)  # the data kept is the edited surface's
    (fresh,) = nurbs_read.entities_from_object(patch)
    np.testing.assert_array_equal(stored.points, fresh.points)


def test_a_moved_object_s_inspection_is_stale_until_refreshed_in_one_click(bpy, addon, patch,
                                                                          capfd):
    inspection = addon.bridge.inspection
    mesh = bpy.data.objects[f"{patch.name} inspection"]
    centre = vertices(mesh).mean(axis=0)
    patch.location.x += 5.0
    bpy.context.view_layer.update()
    assert [o.name for o in inspection.stale_inspections(bpy.context.scene)] == [mesh.name]
    capfd.readouterr()
    assert bpy.ops.offset_inspector.refresh_inspections() == {'FINISHED'}
    said = [line for line in capfd.readouterr().out.splitlines() if "Re-converted" in line]
    assert len(said) == 1 and patch.name in said[0], said
    np.testing.assert_allclose(vertices(mesh).mean(axis=0), centre + [5.0, 0.0, 0.0], atol=1e-5)
    assert not inspection.is_stale(mesh)
    assert inspection.stale_inspections(bpy.context.scene) == []
    with pytest.raises(RuntimeError, match="no inspection mesh of this scene is stale"):
        bpy.ops.offset_inspector.refresh_inspections()


def test_an_offset_of_an_edited_source_offsets_it_as_it_is_now(bpy, addon, patch, capfd):
    """Offset Surfaces on the edited patch offsets the edited surface (its result is the
    engine's offset of the surface read afresh) and re-converts it, once."""
    offset = addon.core.offset
    raise_point(patch, 5, 1.0)
    reselect(bpy, patch)
    capfd.readouterr()
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.1) == {'FINISHED'}
    said = [line for line in capfd.readouterr().out.splitlines() if "Re-converted" in line]
    assert len(said) == 1, said
    (result,) = addon.bridge.nurbs_read.load(bpy.context.object)
    (expected,) = offset.offset(addon.bridge.nurbs_read.entities_from_object(patch), "elber",
                                0.1)
    np.testing.assert_allclose(result.points, expected.points, atol=1e-9)
    reselect(bpy, patch)
    capfd.readouterr()
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.1) == {'FINISHED'}
    assert "Re-converted" not in capfd.readouterr().out  # stored again: no longer stale


def test_a_shell_of_a_changed_source_is_stale_until_the_slider_or_the_refresh_rebuilds_it(
        bpy, addon, patch):
    shell_objects = addon.bridge.shell_objects
    settings = bpy.context.scene.offset_inspector
    settings.shell_follows_distance = False
    settings.shell_thickness = 0.1
    reselect(bpy, patch)
    assert bpy.ops.offset_inspector.shell_preview() == {'FINISHED'}
    shell = bpy.context.object
    centre = vertices(shell).mean(axis=0)
    assert shell_objects.stale_shells(bpy.context.scene) == []
    patch.location.x += 5.0
    bpy.context.view_layer.update()
    assert shell_objects.stale_shells(bpy.context.scene) == [shell]
    assert f"{shell.name}: stale, {patch.name} changed since built" in addon.ui.panel.stale_marks(
        bpy.context.scene)
    settings.shell_thickness = 0.2  # the live update builds it again where the source is
    count = len(shell.data.vertices) // 2
    np.testing.assert_allclose(vertices(shell)[:count].mean(axis=0), centre_of_surface(
        addon, patch), atol=1e-5)
    assert vertices(shell).mean(axis=0)[0] == pytest.approx(centre[0] + 5.0, abs=0.05)
    assert shell_objects.stale_shells(bpy.context.scene) == []
    raise_point(patch, 5, 1.0)
    before = vertices(shell)[:count, 2].max()
    assert shell_objects.stale_shells(bpy.context.scene) == [shell]
    assert bpy.ops.offset_inspector.refresh_inspections() == {'FINISHED'}
    assert vertices(shell)[:count, 2].max() > before + 0.2  # its surface layer is the edited one
    assert shell_objects.stale_shells(bpy.context.scene) == []
    assert addon.ui.panel.stale_marks(bpy.context.scene) == []  # the inspection mesh too


def centre_of_surface(addon, obj):
    """The mean of the shell's surface layer for the object as it is now (the engine's)."""
    shell = addon.core.inspection.shell.build(addon.bridge.nurbs_read.entities_from_object(obj),
                                              0.2)
    return shell.base.mean(axis=0)
