"""bridge.render: the camera frames every object's bounding box inside the picture; Cycles
diagnostic pictures (the batch's `render --engine cycles` code path) show the map's colours,
the legend and the background as they are."""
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


# ---------------------------------------------------------------- Cycles diagnostic pictures

CYCLES_RESOLUTION, CYCLES_SAMPLES = (320, 180), 4  # 0.2-0.5 s; the batch's 960x540 x 16: 3.3 s


@pytest.fixture
def cusp_picture(scene, tmp_path):
    """Two spheres offset by d = -1.5 (inwards) painted with CUSP, rendered by Cycles through
    the batch's code path (bridge.inspection.render_picture): on the sphere of radius 1
    d * kappa = 1.5 (the offset folds), on the one of radius 2 it is 0.75 (no fold).
    Returns (pixels, camera, [(centre, radius, cusp value)], lo, hi)."""
    from offset_inspector.bridge import inspection
    from offset_inspector.core.inspection import diagnostics
    from offset_inspector.core.models import primitives
    from ..support import png_pixels
    spheres = [((-2.5, 0.0, 0.0), 1.0), ((2.5, 0.0, 0.0), 2.0)]
    meshes = [diagnostics.inspection_mesh([primitives.sphere(r, name=f"sphere{r:g}")])
              for _, r in spheres]
    values = [diagnostics.inspect("CUSP", m, distance=-1.5)["oi_cusp"] for m in meshes]
    expected = [1.5, 0.75]
    for value, cusp in zip(values, expected):  # the colours below are known exactly
        assert np.allclose(value, cusp, atol=1e-9)
    lo, hi = diagnostics.colour_range("oi_cusp", np.concatenate(values))
    assert (lo, hi) == (0.0, 2.0)
    objects = []
    for mesh, value, (centre, radius) in zip(meshes, values, spheres):
        rgba = diagnostics.colour_values("oi_cusp", value, lo, hi)
        obj = inspection.write_named(f"sphere{radius:g} inspection", mesh,
                                     {"oi_cusp": value, inspection.COLOR: rgba}, "oi_cusp", lo, hi)
        obj.location = centre
        objects.append(obj)
    path = inspection.render_picture(tmp_path / "cusp.png", scene, objects, "oi_cusp", lo, hi,
                                     (0.55, -1.0, 0.42), "cycles", CYCLES_RESOLUTION,
                                     samples=CYCLES_SAMPLES)
    assert scene.render.engine == "CYCLES" and scene.cycles.samples == CYCLES_SAMPLES
    assert scene.cycles.device == "CPU"
    pixels = png_pixels(path)
    assert pixels.shape == (CYCLES_RESOLUTION[1], CYCLES_RESOLUTION[0], 4)
    return (pixels, scene.camera, [(c, r, e) for (c, r), e in zip(spheres, expected)], lo, hi)


def linear(pixels):
    from offset_inspector.core.inspection import color_map
    return color_map.srgb_to_linear(pixels[..., :3])


def disc(scene, camera, centre, radius, fraction):
    """Boolean (height, width) mask of the pixels within `fraction` of a sphere's projected
    radius from the projection of its centre (top row first)."""
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector
    width, height = scene.render.resolution_x, scene.render.resolution_y
    right = camera.matrix_world.to_quaternion() @ Vector((1.0, 0.0, 0.0))
    x0, y0, _ = world_to_camera_view(scene, camera, Vector(centre))
    x1, y1, _ = world_to_camera_view(scene, camera, Vector(centre) + radius * right)
    rows, columns = np.mgrid[0:height, 0:width]
    px, py = (columns + 0.5) / width, 1.0 - (rows + 0.5) / height
    projected = np.hypot((x1 - x0) * width, (y1 - y0) * height)
    return np.hypot((px - x0) * width, (py - y0) * height) < fraction * projected


def test_cycles_shows_the_cusp_colours_of_the_map(scene, cusp_picture):
    from offset_inspector.bridge import render
    from offset_inspector.core.inspection import diagnostics
    pixels, camera, spheres, lo, hi = cusp_picture
    colour = linear(pixels)
    for centre, radius, cusp in spheres:
        inside = disc(scene, camera, centre, radius, 0.8)
        assert inside.sum() > 200
        expected = diagnostics.colour_values("oi_cusp", np.array([cusp]), lo, hi)[0, :3]
        ratio = colour[inside] / expected  # the map's colour, only darkened towards grazing view
        shade = np.median(ratio, axis=1)
        assert np.all(np.abs(ratio - shade[:, None]) < 0.03), "the hue is not the map's"
        assert shade.min() > 1.0 - render.SHADE - 0.01 and shade.max() < 1.02
        assert shade.max() > 0.98  # where the sphere faces the camera: the colour itself
        fold = colour[inside][:, 0] > colour[inside][:, 2] + 0.2  # the red half: d kappa > 1
        assert fold.all() if cusp > 1 else not fold.any()
    # nothing else but the background above the legend
    model = np.zeros(colour.shape[:2], dtype=bool)
    for centre, radius, _ in spheres:
        model |= disc(scene, camera, centre, radius, 1.1)
    model[int(0.75 * len(model)):] = True
    assert np.allclose(colour[~model], render.BACKGROUND, atol=0.012)  # 8-bit, dithered


def test_cycles_draws_the_legend_into_the_picture(cusp_picture):
    from offset_inspector.bridge import inspection
    from offset_inspector.core.inspection import diagnostics
    pixels, _, _, lo, hi = cusp_picture
    height, width = pixels.shape[:2]
    colour = linear(pixels)
    def column(x):  # picture fraction of the legend's layout
        return (0.5 + 0.5 * x) * width

    def row(y):
        return (0.5 - 0.5 * y) * height
    left, right = column(inspection.BAR_X[0]), column(inspection.BAR_X[1])
    bar_row = colour[int(row(np.mean(inspection.BAR_Y)))]
    # the nine stops of the diverging map, blue to red, where the bar shows their values
    positions = np.clip(np.linspace(left, right, 9), left + 2, right - 2).astype(int)
    shown = diagnostics.colour_values("oi_cusp", lo + (hi - lo) * (positions + 0.5 - left)
                                      / (right - left), lo, hi)[:, :3]
    assert np.allclose(bar_row[positions], shown, atol=0.02)
    stops = diagnostics.colour_values("oi_cusp", np.linspace(lo, hi, 9), lo, hi)[:, :3]
    nearest = np.linalg.norm(bar_row[positions][:, None] - stops[None], axis=-1).argmin(axis=1)
    assert list(nearest) == list(range(9))  # each stop where it belongs: all nine, in order
    # the dark panel around it with the title above and min / max below, in the text colour
    panel = colour[int(row(-0.95)), int(column(-0.4)):int(column(0.4))]
    assert np.allclose(np.median(panel, axis=0), inspection.PANEL_COLOR[:3], atol=0.005)
    title = colour[int(row(-0.58)):int(row(-0.66)), int(column(-0.3)):int(column(0.3))]
    ends = int(0.1 * (right - left))  # min and max under the bar's blue and red ends
    labels = [colour[int(row(-0.82)):int(row(-0.9)), int(x):int(x) + ends]
              for x in (left, right - ends)]
    for text in (title, *labels):  # light grey letters: nothing else in the legend is
        letters = (text.min(axis=-1) > 0.3) & (np.ptp(text, axis=-1) < 0.03)
        assert letters.sum() >= 3


# ---------------------------------------------------------------- what differs between versions

def png_colour_type(path):
    """The colour type byte of a PNG's IHDR chunk: 2 = RGB, 6 = RGBA."""
    with open(path, "rb") as handle:
        return handle.read(26)[25]


def test_pictures_are_opaque_rgb_pngs_where_blender_45_writes_alpha_254(scene, cubes, tmp_path):
    """render_png writes RGB (nothing is transparent); with an RGBA PNG Blender 4.5's Workbench
    writes alpha 254/255 on every pixel of the opaque film, 4.2 and 5.0 write 255."""
    import bpy
    from offset_inspector.bridge import render
    from ..support import png_pixels
    path = render.render_png(tmp_path / "rgb.png", scene, resolution=(96, 54))
    assert png_colour_type(path) == 2
    rgb = png_pixels(path)
    assert np.all(rgb[..., 3] == 1.0)
    scene.render.image_settings.color_mode = "RGBA"
    bpy.ops.render.render(write_still=True, scene=scene.name)
    assert png_colour_type(path) == 6
    rgba = png_pixels(path)
    alpha = np.unique(np.round(rgba[..., 3] * 255).astype(int))
    assert alpha.tolist() == ([254] if bpy.app.version[:2] == (4, 5) else [255])
    np.testing.assert_allclose(rgba[..., :3], rgb[..., :3], atol=1.5 / 255)
