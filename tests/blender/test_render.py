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


def painted_spheres(scene, path, spheres, values_of, scale_of, attribute):
    """Spheres [(centre, radius)] painted with `attribute` = values_of(inspection) on the scale
    scale_of(values) and rendered by Cycles through the batch's code path
    (bridge.inspection.render_picture). Returns (pixels, camera, values per sphere, scale)."""
    from offset_inspector.bridge import inspection
    from offset_inspector.core.inspection import diagnostics
    from offset_inspector.core.models import primitives
    from ..support import png_pixels
    meshes = [diagnostics.inspection_mesh([primitives.sphere(r, name=f"sphere{r:g}")])
              for _, r in spheres]
    values = [values_of(m) for m in meshes]
    scale = scale_of(np.concatenate(values))
    objects = []
    for mesh, value, (centre, radius) in zip(meshes, values, spheres):
        obj = inspection.write_named(f"sphere{radius:g} inspection", mesh,
                                     {attribute: value, inspection.COLOR: scale.colours(value)},
                                     scale)
        obj.location = centre
        objects.append(obj)
    picture = inspection.render_picture(path, scene, objects, scale, (0.55, -1.0, 0.42),
                                        "cycles", CYCLES_RESOLUTION, samples=CYCLES_SAMPLES)
    assert scene.render.engine == "CYCLES" and scene.cycles.samples == CYCLES_SAMPLES
    assert scene.cycles.device == "CPU"
    pixels = png_pixels(picture)
    assert pixels.shape == (CYCLES_RESOLUTION[1], CYCLES_RESOLUTION[0], 4)
    return pixels, scene.camera, values, scale


@pytest.fixture
def cusp_picture(scene, tmp_path):
    """Two spheres offset by d = -1.5 (inwards) painted with CUSP: on the sphere of radius 1
    d * kappa = 1.5 (the offset folds), on the one of radius 2 it is 0.75 (no fold).
    Returns (pixels, camera, [(centre, radius, cusp value)], scale)."""
    from offset_inspector.core.inspection import scales
    spheres = [((-2.5, 0.0, 0.0), 1.0), ((2.5, 0.0, 0.0), 2.0)]
    from offset_inspector.core.inspection import diagnostics
    pixels, camera, values, scale = painted_spheres(
        scene, tmp_path / "cusp.png", spheres,
        lambda m: diagnostics.inspect("CUSP", m, distance=-1.5)["oi_cusp"],
        lambda v: scales.scale_of("oi_cusp", v), "oi_cusp")
    expected = [1.5, 0.75]
    for value, cusp in zip(values, expected):  # the colours below are known exactly
        assert np.allclose(value, cusp, atol=1e-9)
    assert (scale.lo, scale.hi) == (0.0, 2.0)  # the cusp scale's least range: the fold inside
    return (pixels, camera, [(c, r, e) for (c, r), e in zip(spheres, expected)], scale)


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
    pixels, camera, spheres, scale = cusp_picture
    colour = linear(pixels)
    for centre, radius, cusp in spheres:
        inside = disc(scene, camera, centre, radius, 0.8)
        assert inside.sum() > 200
        expected = scale.colours(np.array([cusp]))[0, :3]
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
    model[int(0.73 * len(model)):] = True
    assert np.allclose(colour[~model], render.BACKGROUND, atol=0.012)  # 8-bit, dithered


def frame_pixels(pixels):
    """(column of x, row of y): pixel coordinates of bridge.legend's frame coordinates."""
    height, width = pixels.shape[:2]
    return (lambda x: (0.5 + 0.5 * x) * width), (lambda y: (0.5 - 0.5 * y) * height)


def light_letters(patch):
    """How many pixels of a picture patch are the legend's light grey text."""
    return int(((patch.min(axis=-1) > 0.3) & (np.ptp(patch, axis=-1) < 0.03)).sum())


def test_cycles_draws_the_legend_into_the_picture(cusp_picture):
    from offset_inspector.bridge import legend
    pixels, _, _, scale = cusp_picture
    colour = linear(pixels)
    column, row = frame_pixels(pixels)
    left, right = column(legend.BAR_X[0]), column(legend.BAR_X[1])
    bar_row = colour[int(row(np.mean(legend.BAR_Y)))]
    # the nine stops of the diverging map, blue to red, where the bar shows their values
    positions = np.clip(np.linspace(left, right, 9), left + 2, right - 2).astype(int)
    shown = scale.colours(scale.lo + (scale.hi - scale.lo) * (positions + 0.5 - left)
                          / (right - left))[:, :3]
    assert np.allclose(bar_row[positions], shown, atol=0.02)
    stops = scale.colours(np.linspace(scale.lo, scale.hi, 9))[:, :3]
    nearest = np.linalg.norm(bar_row[positions][:, None] - stops[None], axis=-1).argmin(axis=1)
    assert list(nearest) == list(range(9))  # each stop where it belongs: all nine, in order
    # the dark panel around it with the title above and min / max beside, in the text colour
    panel = colour[int(row(legend.PANEL_BOTTOM + 0.02)), int(column(-0.4)):int(column(0.4))]
    assert np.allclose(np.median(panel, axis=0), legend.PANEL_COLOR[:3], atol=0.005)
    half = 0.5 * legend.TEXT_SIZE
    title = colour[int(row(legend.TITLE_Y + half)):int(row(legend.TITLE_Y - half)),
                   int(column(-0.3)):int(column(0.3))]
    ends = int(0.1 * (right - left))  # min and max beside the bar's blue and red ends
    rows = slice(int(row(legend.ENDS_Y + half)), int(row(legend.ENDS_Y - half)))
    low, high = column(legend.BAR_X[0] - legend.ENDS_GAP), column(legend.BAR_X[1] + legend.ENDS_GAP)
    labels = [colour[rows, int(low) - ends:int(low)], colour[rows, int(high):int(high) + ends]]
    for text in (title, *labels):  # light grey letters: nothing else in the legend is
        assert light_letters(text) >= 3
    # nothing clamped, nothing beyond a tolerance: the note line under the bar stays empty
    note = colour[int(row(legend.NOTE_Y + half)):int(row(legend.NOTE_Y - half)),
                  int(column(-0.6)):int(column(0.6))]
    assert light_letters(note) == 0


def test_values_beyond_the_tolerance_show_in_the_one_colour_with_their_swatch(scene, tmp_path):
    """A gap of 2 everywhere on a sphere, on the gap scale of tolerance 1: the sphere shows
    OVER_COLOR (shaded as any colour), the legend's note line its swatch and count."""
    from offset_inspector.bridge import legend, render
    from offset_inspector.core.inspection import scales
    spheres = [((0.0, 0.0, 0.0), 1.0)]
    pixels, camera, values, scale = painted_spheres(
        scene, tmp_path / "over.png", spheres, lambda m: np.full(len(m.mesh.vertices), 2.0),
        lambda v: scales.scale_of("oi_gap", v, tolerance=1.0), "oi_gap")
    assert scale.above == len(values[0])
    colour = linear(pixels)
    inside = disc(scene, camera, *spheres[0], 0.8)
    ratio = colour[inside] / np.asarray(scales.OVER_COLOR[:3])
    shade = np.median(ratio, axis=1)
    # one hue everywhere (to the noise of a few samples: 0.04 of it on 5.0.1, 0.06 on 4.2.23's
    # Cycles), the brightest point the colour itself
    assert np.all(np.abs(ratio - shade[:, None]) < 0.08) and shade.max() > 0.97
    assert shade.min() > 1.0 - render.SHADE - 0.01
    column, row = frame_pixels(pixels)
    x0, x1 = legend.SWATCH_X
    swatch = colour[int(row(legend.NOTE_Y)), int(column(x0)) + 2:int(column(x1)) - 1]
    assert np.allclose(swatch, scales.OVER_COLOR[:3], atol=0.02)
    half = 0.5 * legend.TEXT_SIZE
    note = colour[int(row(legend.NOTE_Y + half)):int(row(legend.NOTE_Y - half)),
                  int(column(x1)):int(column(0.55))]
    assert light_letters(note) >= 20  # "> 1: beyond the tolerance (N)"
    # the bar: [0, tolerance] from the map's bottom colour
    bar_row = colour[int(row(np.mean(legend.BAR_Y)))]
    left = int(column(legend.BAR_X[0])) + 2
    assert np.allclose(bar_row[left], scale.colours([0.0])[0, :3], atol=0.02)


def test_a_cusp_map_with_loops_shows_them_and_their_legend_entry(scene, tmp_path):
    """Issue 13: the CUSP/LOOP legend. A sphere whose upper half is flagged oi_loop: those
    vertices in LOOP_COLOR (shaded), the others the cusp map's; the legend's loop line (on
    NOTE_Y, the clamped note raised above it) has the loop colour's swatch and its words."""
    from offset_inspector.bridge import inspection, legend
    from offset_inspector.core.inspection import diagnostics, scales
    from offset_inspector.core.models import primitives
    from ..support import png_pixels
    mesh = diagnostics.inspection_mesh([primitives.sphere(1.0, name="ball")])
    cusp = np.full(len(mesh.mesh.vertices), 0.5)
    looped = mesh.mesh.vertices[:, 2] > 0.0
    scale = scales.scale_of("oi_cusp", cusp, loop=looped)
    assert scale.looped == int(looped.sum())
    obj = inspection.write_named("ball inspection", mesh, {
        "oi_cusp": cusp, scales.LOOP: looped, inspection.COLOR: scale.colours(cusp, looped)},
        scale)
    picture = inspection.render_picture(tmp_path / "loops.png", scene, [obj], scale,
                                        (0.0, -1.0, 0.0), "cycles", CYCLES_RESOLUTION,
                                        samples=CYCLES_SAMPLES)
    pixels = png_pixels(picture)
    colour = linear(pixels)
    ball = disc(scene, scene.camera, (0.0, 0.0, 0.0), 1.0, 0.7)
    rows = np.arange(len(ball))[:, None] * np.ones(ball.shape[1])
    middle = int(np.median(np.nonzero(ball)[0]))  # the equator's row: z > 0 above it
    upper, lower = ball & (rows < middle - 3), ball & (rows > middle + 3)
    assert upper.sum() > 100 and lower.sum() > 100
    loop_hue = np.asarray(scales.LOOP_COLOR[:3]) / max(scales.LOOP_COLOR[:3])
    upper_hue = colour[upper] / colour[upper].max(axis=1, keepdims=True)
    assert np.allclose(np.median(upper_hue, axis=0), loop_hue, atol=0.08)
    map_hue = scale.colours([0.5])[0, :3] / scale.colours([0.5])[0, :3].max()
    lower_hue = colour[lower] / colour[lower].max(axis=1, keepdims=True)
    assert np.allclose(np.median(lower_hue, axis=0), map_hue, atol=0.08)
    column, row = frame_pixels(pixels)
    x0, x1 = legend.SWATCH_X
    swatch = colour[int(row(legend.NOTE_Y)), int(column(x0)) + 2:int(column(x1)) - 1]
    assert np.allclose(swatch, scales.LOOP_COLOR[:3], atol=0.03)
    half = 0.5 * legend.TEXT_SIZE
    words = colour[int(row(legend.NOTE_Y + half)):int(row(legend.NOTE_Y - half)),
                   int(column(x1)):int(column(0.55))]
    assert light_letters(words) >= 20  # "loop: nearer than |d| to the base, ..."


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
