"""bridge.render: the camera frames every object's bounding box inside the picture."""
import numpy as np
import pytest


@pytest.fixture
def cubes(scene):
    """Three boxes of different sizes far apart, as mesh objects."""
    from offset_inspector.bridge import mesh_write
    corners = np.array([(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    quads = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4],
                      [1, 5, 7, 3]])
    placements = [((0, 0, 0), (2, 2, 9)), ((30, 5, 0), (8, 1, 3)), ((-10, -20, 4), (1, 1, 1))]
    return [mesh_write.write_mesh(f"box{i}", corners * size + origin, quads)
            for i, (origin, size) in enumerate(placements)]


@pytest.mark.parametrize("direction", [(0.55, -1.0, 0.42), (-1.0, 0.2, 0.1), (0.0, -0.3, 1.0)])
@pytest.mark.parametrize("resolution", [(960, 540), (300, 600)])
def test_every_bounding_box_corner_is_in_frame_and_the_frame_is_filled(scene, cubes, direction,
                                                                        resolution):
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector
    from offset_inspector.bridge import render
    render.setup_workbench(scene, resolution=resolution)
    camera = render.frame_camera(scene, cubes, direction=direction)
    assert scene.camera is camera
    corners = render.world_bounding_corners(cubes)
    assert corners.shape == (24, 3)
    view = np.array([world_to_camera_view(scene, camera, Vector(c))[:] for c in corners])
    assert np.all(view[:, 2] > camera.data.clip_start) and np.all(view[:, 2] < camera.data.clip_end)
    assert view[:, :2].min() >= 0.0 and view[:, :2].max() <= 1.0
    extent = np.ptp(view[:, :2], axis=0)
    assert extent.max() > 0.8, "the objects fill too little of the picture"
