"""Where the tested Blender versions (bpy 4.2.23, 4.5.18, 5.0.1) differ, each version's own
behaviour, and bridge.compat's answer to it (the other differences are tested where they
matter: curve sampling in test_convert, custom normals in test_mesh_write, PNG alpha in
test_render)."""
import numpy as np

from ..support import set_points, world_vertices


def test_compat_reads_the_running_blender(bpy):
    from offset_inspector.bridge import compat
    assert compat.VERSION == tuple(bpy.app.version)
    assert compat.VERSION[:2] in {(4, 2), (4, 5), (5, 0)}


def test_a_new_material_and_world_get_their_node_tree(bpy):
    """Before 5.0 a new material or world has no node tree until use_nodes is set."""
    from offset_inspector.bridge import compat
    material, world = bpy.data.materials.new("m"), bpy.data.worlds.new("w")
    if bpy.app.version < (5, 0, 0):
        assert material.node_tree is None and world.node_tree is None
    else:
        assert material.node_tree is not None and world.node_tree is not None
    assert any(n.type == 'OUTPUT_MATERIAL' for n in compat.node_tree(material).nodes)
    assert any(n.type == 'OUTPUT_WORLD' for n in compat.node_tree(world).nodes)


def test_points_written_at_once_reach_blenders_tessellation(bpy):
    """4.2's points.foreach_set does not tag the curve: its evaluated mesh keeps the old points
    until update_tag(); 4.5 and 5.0 re-evaluate. set_points works on all three."""
    bpy.ops.surface.primitive_nurbs_surface_surface_add()
    obj = bpy.context.object
    spline = obj.data.splines[0]
    before = world_vertices(obj)
    co = np.zeros(len(spline.points) * 4)
    spline.points.foreach_get("co", co)
    co = co.reshape(-1, 4)
    spline.points.foreach_set("co", (co + [0, 0, 1, 0]).ravel())
    bpy.context.view_layer.update()
    moved = world_vertices(obj) - before
    if bpy.app.version < (4, 5, 0):
        assert np.abs(moved).max() == 0
    else:
        np.testing.assert_allclose(moved @ np.linalg.inv(np.array(obj.matrix_world)[:3, :3]).T,
                                   np.tile([0, 0, 1], (len(moved), 1)), atol=1e-5)
    set_points(spline, co + [0, 0, 2, 0])
    bpy.context.view_layer.update()
    moved = world_vertices(obj) - before
    np.testing.assert_allclose(moved @ np.linalg.inv(np.array(obj.matrix_world)[:3, :3]).T,
                               np.tile([0, 0, 2], (len(moved), 1)), atol=1e-5)
