"""Zebra stripes where the surface's reflections put them: a cylinder's stripes, rendered, against
their analytic position.

On the cylinder x^2 + y^2 = 1 the unit normal at the angle theta is N = (cos theta, sin theta,
0), so seen along V = (0, 1, 0) the reflected ray is R = V - 2 (V . N) N = (-sin 2 theta,
cos 2 theta, 0) in closed form, its angle phi = atan2(R . e2, R . e1) about the light lines'
axis a (e1, e2: diagnostics.stripe_frame) and the stripe edges (zebra value 1/2) the lines
theta = const where cos(k phi) = 0. A camera looking along +y sees each such line as one
picture column (the column of x / depth). The pictures' stripe edges are found where a row's
brightness, over its own local white (the shading of render.SHADE varies slowly), crosses the
zebra map's value at 1/2.
"""
import numpy as np
import pytest

RESOLUTION = (640, 360)   # small renders with the 960x540 picture's framing
SAMPLES = 4
STRIPES = 8
VIEW = (0.0, 1.0, 0.0)    # from the eye into the scene: the camera looks along +y
FACING_DEG = 60.0          # the edges compared: within this of the column facing the camera


@pytest.fixture
def cylinder_light():
    from offset_inspector.core.inspection import diagnostics
    return diagnostics.zebra_light(VIEW, stripes=STRIPES)  # light lines tilted in the picture


def analytic_edges(light):
    """The angles theta on the cylinder's visible half where the zebra value is 1/2, from the
    closed form of the module doc (roots of cos(k phi(theta)) on a fine grid)."""
    from offset_inspector.core.inspection import diagnostics
    _, e1, e2 = diagnostics.stripe_frame(light.axis)
    theta = np.linspace(-np.pi, 0.0, 200001)  # y < 0: the half facing the camera at -y
    reflected = np.column_stack([-np.sin(2 * theta), np.cos(2 * theta), np.zeros_like(theta)])
    phase = np.cos(light.stripes * np.arctan2(reflected @ e2, reflected @ e1))
    change = np.flatnonzero(np.sign(phase[:-1]) != np.sign(phase[1:]))
    fraction = phase[change] / (phase[change] - phase[change + 1])
    edges = theta[change] + fraction * (theta[1] - theta[0])
    return edges[np.abs(edges + 0.5 * np.pi) < np.radians(FACING_DEG)]


def picture_edges(row, scale):
    """Sub-pixel columns (pixel i spans [i, i + 1]) where the row's linear brightness, over the
    brightest value within a window about it (its local white), crosses the map's value at
    1/2 over its value at 1."""
    from numpy.lib.stride_tricks import sliding_window_view
    from offset_inspector.core.inspection import color_map
    grey = color_map.srgb_to_linear(row[:, :3]).mean(axis=1)
    half = len(row) // 20  # about a stripe period at the centre
    padded = np.pad(grey, half, mode="edge")
    white = sliding_window_view(padded, 2 * half + 1).max(axis=1)
    ratio = grey / np.maximum(white, 1e-6)
    level = scale.colours(np.array([0.5]))[0, 0] / scale.colours(np.array([1.0]))[0, 0]
    d = ratio - level
    change = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
    return change + 0.5 + d[change] / (d[change] - d[change + 1])


def stripe_misplacement(scene, camera, pixels, light, scale, heights):
    """The largest distance in pixels, over rows at the given heights z, from each analytic
    edge's column to the nearest stripe edge found in the picture."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector
    height, width = pixels.shape[:2]
    edges = analytic_edges(light)
    assert len(edges) >= 6
    worst = 0.0
    for z in heights:
        columns = np.array([world_to_camera_view(scene, camera, Vector(
            (np.cos(t), np.sin(t), z))).x * width for t in edges])
        row_y = world_to_camera_view(scene, camera, Vector((0.0, -1.0, z))).y
        found = picture_edges(pixels[int((1.0 - row_y) * height)], scale)
        worst = max(worst, float(np.abs(columns[:, None] - found[None]).min(axis=1).max()))
    return worst


def cylinder_zebra(scene, light, inspection_mesh):
    """The cylinder's inspection object painted with zebra (bridge.inspection.write_named:
    oi_color and the zebra material of `light`); (object, scale)."""
    from offset_inspector.bridge import inspection
    from offset_inspector.core.inspection import diagnostics, scales
    values = diagnostics.inspect("ZEBRA", inspection_mesh, view=light.view, axis=light.axis,
                                 stripes=light.stripes)
    scale = scales.scale_of("oi_zebra", values["oi_zebra"])
    obj = inspection.write_named("cylinder inspection", inspection_mesh,
                                 dict(values, **{inspection.COLOR: scale.colours(
                                     values["oi_zebra"])}), scale, zebra=light)
    return obj, scale


def test_cycles_zebra_stripes_sit_at_their_analytic_position(scene, tmp_path, cylinder_light):
    """The per-pixel zebra material (bridge.zebra_shader) through the batch's Cycles path, on
    the coarse inspection mesh (8 samples per span): every stripe edge within a pixel of its
    analytic column, in rows across the cylinder's height."""
    from offset_inspector.bridge import inspection, zebra_shader
    from offset_inspector.core.inspection import diagnostics
    from offset_inspector.core.models import primitives
    from ..support import png_pixels
    mesh = diagnostics.inspection_mesh([primitives.cylinder(1.0, 2.0)])
    obj, scale = cylinder_zebra(scene, cylinder_light, mesh)
    assert obj.data.materials[0].name == zebra_shader.material_name(cylinder_light)
    path = inspection.render_picture(tmp_path / "zebra.png", scene, [obj], scale,
                                     tuple(-c for c in VIEW), "cycles", RESOLUTION,
                                     samples=SAMPLES, zebra=cylinder_light)
    pixels = png_pixels(path)
    assert stripe_misplacement(scene, scene.camera, pixels, cylinder_light, scale,
                               (0.6, 1.0, 1.4, 1.8)) < 1.0


def workbench_zebra(scene, path, obj, resolution):
    """The batch's Workbench picture set-up (framing and room for the legend) with flat light:
    the vertex colours as they are; (pixels, camera)."""
    from offset_inspector.bridge import inspection, render
    from ..support import png_pixels
    camera = render.frame_attribute_colours(scene, [obj], tuple(-c for c in VIEW), resolution)
    inspection.make_room_for_legend(scene, camera, render.world_bounding_corners([obj]))
    scene.display.shading.light = "FLAT"
    return png_pixels(render.write_png(scene, path)), camera


def test_workbench_zebra_mesh_puts_stripe_edges_within_a_pixel_at_960x540(
        scene, tmp_path, cylinder_light):
    """The vertex-colour version on diagnostics.zebra_mesh (as Paint Diagnostic and the
    batch's zebra pictures make it): at the batch's 960x540 every stripe edge within a pixel
    of its analytic column."""
    from offset_inspector.core.inspection import diagnostics
    from offset_inspector.core.models import primitives
    mesh = diagnostics.zebra_mesh([primitives.cylinder(1.0, 2.0)], cylinder_light)
    obj, scale = cylinder_zebra(scene, cylinder_light, mesh)
    pixels, camera = workbench_zebra(scene, tmp_path / "fine.png", obj, (960, 540))
    assert stripe_misplacement(scene, camera, pixels, cylinder_light, scale,
                               (0.6, 1.0, 1.4, 1.8)) < 1.0


def test_the_vertex_colours_of_the_coarse_mesh_step_where_the_shader_does_not(
        scene, tmp_path, cylinder_light):
    """What the per-pixel material is for: the same picture from the vertex colours of the
    batch's inspection mesh (16 samples per span: 64 around the cylinder, a quarter stripe
    period apart) in Workbench (flat light: the colours as they are) misplaces the stripe
    edges by pixels (the staircase of issue 16)."""
    from offset_inspector.batch import inspect
    from offset_inspector.core.inspection import diagnostics
    from offset_inspector.core.models import primitives
    mesh = diagnostics.inspection_mesh([primitives.cylinder(1.0, 2.0)],
                                       inspect.RESOLUTION_PER_SPAN)
    obj, scale = cylinder_zebra(scene, cylinder_light, mesh)
    pixels, camera = workbench_zebra(scene, tmp_path / "coarse.png", obj, RESOLUTION)
    assert stripe_misplacement(scene, camera, pixels, cylinder_light, scale, (1.0,)) > 2.0


def test_a_zebra_material_is_made_once_per_light_and_goes_with_another_diagnostic(
        scene, cylinder_light):
    import bpy
    from offset_inspector.bridge import inspection, zebra_shader
    from offset_inspector.core.inspection import diagnostics, scales
    from offset_inspector.core.models import primitives
    mesh = diagnostics.inspection_mesh([primitives.cylinder(1.0, 2.0)])
    obj, _ = cylinder_zebra(scene, cylinder_light, mesh)
    normals = np.empty(3 * len(obj.data.vertices), dtype=np.float32)
    obj.data.attributes[zebra_shader.NORMAL].data.foreach_get("vector", normals)
    assert np.allclose(normals.reshape(-1, 3), mesh.mesh.normals, atol=1e-6)
    count = len(bpy.data.materials)
    assert zebra_shader.material(cylinder_light) is obj.data.materials[0]
    assert len(bpy.data.materials) == count
    other = diagnostics.zebra_light(VIEW, stripes=STRIPES + 1)
    assert zebra_shader.material(other) is not obj.data.materials[0]
    draft = diagnostics.inspect("DRAFT", mesh)
    scale = scales.scale_of("oi_draft_deg", draft["oi_draft_deg"])
    inspection.write_named("cylinder inspection", mesh, dict(
        draft, **{inspection.COLOR: scale.colours(draft["oi_draft_deg"])}), scale)
    assert len(obj.data.materials) == 0  # no stale stripes in Material Preview
