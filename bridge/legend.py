"""The one legend renderer of every picture (the batch's renders, the demo's tour): text, colour
bars and swatches drawn in the camera's frame, and `draw_scale`, the legend of a
core.inspection.scales.Scale (its label, its range, "log" and "<= floor" where it is log, the
swatch of the values beyond the tolerance, the count of clamped values), on a dark panel at the
bottom of the picture. The panel's legend (ui/panel.py) shows the same Scale.legend_texts.

Frame coordinates x, y in [-1, 1] run from the left to the right and the bottom to the top of
the picture (the camera's shift_y followed); sizes are fractions of the half height. Everything
is a flat mesh parented to the camera just beyond its near clipping plane, coloured through its
`oi_color` attribute (the pictures show attribute colours; Cycles emits them unlit).
"""
import math

import bpy
import numpy as np

from ..core.inspection import scales
from . import mesh_write
from .render import world_bounding_corners

COLOR = "oi_color"
DEPTH = 3.0               # the overlay plane's distance in front of the camera, in clip_start units
BAR_STEPS = 64            # colour bar columns
TEXT_COLOR = (0.95, 0.95, 0.95, 1.0)    # linear RGBA of the text on the panel
LABEL_COLOR = (0.015, 0.015, 0.02, 1.0)  # ... of labels under the objects, on the background
PANEL_COLOR = (0.03, 0.03, 0.035, 1.0)
# the scale legend's layout (frame coordinates; text rows by their centre line): [caption], title,
# the bar with its end values beside it, one note line; the panel fits around what is drawn
PANEL_HALF_WIDTH, PANEL_MARGIN, PANEL_BOTTOM = 0.62, 0.04, -0.99
PANEL_STEP = 0.02         # the panel's half width is a multiple of this (10 pixels at 960)
CAPTION_Y, TITLE_Y, NOTE_Y = -0.61, -0.70, -0.925
BAR_X, BAR_Y = (-0.55, 0.55), (-0.845, -0.765)
ENDS_Y = 0.5 * (BAR_Y[0] + BAR_Y[1])
ENDS_GAP = 0.02           # between the bar's ends and their values
SWATCH_X = (-0.42, -0.35)  # the swatch of the values beyond the tolerance, on the note line
LOOP_RAISE = 0.045        # with a LOOP entry: the note line this much higher, the loop's on NOTE_Y
TEXT_SIZE = 0.07
ROW = 0.09                # a text row's height, for the panel's top edge


class Overlay:
    """Flat meshes in the camera's frame of `scene` (its camera framed already); `objects`
    holds all it drew, `remove()` deletes them."""

    def __init__(self, scene):
        self.camera = camera = scene.camera
        self.depth = DEPTH * camera.data.clip_start
        half = self.depth * 0.5 * camera.data.sensor_width / camera.data.lens
        aspect = scene.render.resolution_y / scene.render.resolution_x
        # sensor fit AUTO: the sensor width spans the larger side of the picture
        self.half_width, self.half_height = (half, half * aspect) if aspect <= 1 else \
            (half / aspect, half)
        self.lift = 2.0 * max(self.half_width, self.half_height) * camera.data.shift_y
        self.objects = []

    def point(self, x, y, depth=1.0):
        return (x * self.half_width, y * self.half_height + self.lift, -depth * self.depth)

    def _mesh(self, name, vertices, faces, colours, sizes=None):
        obj = mesh_write.write_mesh(name, np.asarray(vertices, dtype=float), faces,
                                    sizes=sizes, point_attributes={COLOR: colours})
        mesh_write.set_active_color(obj.data, COLOR)
        obj.parent = self.camera
        obj.visible_shadow = False
        self.objects.append(obj)
        return obj

    def box(self, colour, x0, x1, y0, y1, depth=1.0):
        corners = [self.point(x, y, depth) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
        return self._mesh("OI legend box", corners, np.array([[0, 1, 2, 3]]),
                          np.tile(colour, (4, 1)))

    def bar(self, colours, x0, x1, y0, y1):
        """A horizontal bar of the linear RGBA `colours` from left to right, blended."""
        count = len(colours)
        xs = np.linspace(x0, x1, count)
        vertices = [self.point(x, y) for x in xs for y in (y0, y1)]
        quads = np.array([[2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1] for i in range(count - 1)])
        return self._mesh("OI legend bar", vertices, quads, np.repeat(colours, 2, axis=0))

    def text(self, body, x, y, size=TEXT_SIZE, align='CENTER', colour=TEXT_COLOR):
        """A line (or lines) of text whose centre line is at height y, `size` its line height,
        at x its centre, left or right end (align)."""
        curve = bpy.data.curves.new("OI legend text", 'FONT')
        curve.body, curve.align_x, curve.align_y = body, align, 'CENTER'
        holder = bpy.data.objects.new("OI legend text", curve)
        mesh = bpy.data.meshes.new_from_object(holder)
        bpy.data.objects.remove(holder)
        bpy.data.curves.remove(curve)
        vertices = np.zeros(3 * len(mesh.vertices))
        mesh.vertices.foreach_get("co", vertices)
        sizes = np.zeros(len(mesh.polygons), dtype=np.int32)
        mesh.polygons.foreach_get("loop_total", sizes)
        corners = np.zeros(len(mesh.loops), dtype=np.int32)
        mesh.loops.foreach_get("vertex_index", corners)
        bpy.data.meshes.remove(mesh)
        scale = size * self.half_height
        vertices = vertices.reshape(-1, 3) * (scale, scale, 0.0) + self.point(x, y, 0.999)
        return self._mesh(f"OI legend {body[:20]}", vertices, corners,
                          np.tile(colour, (len(vertices), 1)), sizes=sizes)

    def labels_below(self, groups, size=0.05, gap=0.06):
        """Text under each group of objects [(objects, text)], centred under it, all on one line
        under the lowest (their world bounding boxes projected onto the overlay plane), in the
        label colour (on the picture's background)."""
        inverse = np.array(self.camera.matrix_world.inverted())
        placed = []
        for objects, body in groups:
            local = world_bounding_corners(objects) @ inverse[:3, :3].T + inverse[:3, 3]
            projected = local[:, :2] * (self.depth / -local[:, 2:3])
            placed.append((0.5 * (projected[:, 0].min() + projected[:, 0].max()) / self.half_width,
                           (projected[:, 1].min() - self.lift) / self.half_height, body))
        lowest = min((y for _, y, _ in placed), default=0.0)
        for x, _, body in placed:
            lines = body.count("\n") + 1
            self.text(body, x, lowest - gap - 0.6 * size * lines, size, colour=LABEL_COLOR)

    def remove(self):
        for obj in self.objects:
            mesh = obj.data
            bpy.data.objects.remove(obj)
            bpy.data.meshes.remove(mesh)
        self.objects = []


def panel(overlay, first, caption=None):
    """The dark panel behind what the overlay drew from its object `first` on (and the caption,
    drawn now at its top): from PANEL_BOTTOM to a row above the title, wide enough for all of
    it (at least PANEL_HALF_WIDTH each side of the centre)."""
    if caption:
        overlay.text(caption, 0.0, CAPTION_Y)
    top = (CAPTION_Y if caption else TITLE_Y) + 0.5 * ROW
    reach = PANEL_HALF_WIDTH
    for obj in overlay.objects[first:]:
        xs = np.zeros(3 * len(obj.data.vertices))
        obj.data.vertices.foreach_get("co", xs)
        reach = max(reach, float(np.abs(xs[0::3]).max(initial=0.0)) / overlay.half_width
                    + PANEL_MARGIN)
    # rounded up to PANEL_STEP: the glyphs' meshes differ by a fraction of a pixel between
    # Blender versions (4.2.23 / 4.5.18), the panel must not
    reach = math.ceil(reach / PANEL_STEP - 1e-9) * PANEL_STEP
    overlay.box(PANEL_COLOR, -reach, reach, PANEL_BOTTOM, top, depth=1.002)


def draw_scale(overlay, scale, caption=None):
    """The legend of a Scale: [caption,] its title (the measure; "log" where log), the bar from
    lo (or "<= floor") to hi with its end values beside it, and one line below: the swatch of
    the values beyond the tolerance with their count, or how many values the scale clamped;
    a scale with a LOOP entry (an offset's cusp map with its loops) adds the loop colour's
    swatch and words on a line of their own below."""
    texts = scale.legend_texts()
    first = len(overlay.objects)
    overlay.text(texts["title"], 0.0, TITLE_Y)
    overlay.bar(scale.colours(scale.bar(BAR_STEPS + 1)), *BAR_X, *BAR_Y)
    overlay.text(texts["low"], BAR_X[0] - ENDS_GAP, ENDS_Y, align='RIGHT')
    overlay.text(texts["high"], BAR_X[1] + ENDS_GAP, ENDS_Y, align='LEFT')
    note_y = NOTE_Y + (LOOP_RAISE if texts["loop"] else 0.0)  # the loop's line: NOTE_Y
    if texts["over"]:
        swatch(overlay, scale.over_color, texts["over"], note_y)
    elif texts["clamped"]:
        overlay.text(texts["clamped"], 0.0, note_y)
    if texts["loop"]:
        swatch(overlay, scales.LOOP_COLOR, texts["loop"], NOTE_Y)
    panel(overlay, first, caption)
    return overlay.objects


def swatch(overlay, colour, text, y):
    """A colour box at SWATCH_X with its words beside it, on the line at height y."""
    overlay.box(colour, *SWATCH_X, y - 0.5 * TEXT_SIZE, y + 0.5 * TEXT_SIZE)
    overlay.text(text, SWATCH_X[1] + ENDS_GAP, y, align='LEFT')


def draw_swatches(overlay, title, items, caption=None):
    """[caption,] a title and a row of (linear RGBA, label) colour boxes, on the panel."""
    first = len(overlay.objects)
    overlay.text(title, 0.0, TITLE_Y)
    step = (BAR_X[1] - BAR_X[0]) / len(items)
    side = 0.6 * TEXT_SIZE
    y = ENDS_Y
    for index, (colour, label) in enumerate(items):
        x = BAR_X[0] + step * index
        width = 2.0 * side * overlay.half_height / overlay.half_width  # a square
        overlay.box(colour, x, x + width, y - side, y + side)
        overlay.text(label, x + width + ENDS_GAP, y, align='LEFT')
    panel(overlay, first, caption)
    return overlay.objects
