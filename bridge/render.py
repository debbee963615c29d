"""Headless renders: a camera framing every object; Workbench with studio lighting, or Cycles
showing a colour attribute as it is (for diagnostic pictures); a PNG file.

Every picture ends in write_png (the one render tail: the PNG written whole, or an OSError); the
batch starts each scene with clear_scene."""
import errno
import pathlib

import bpy
import numpy as np
from mathutils import Vector

from .compat import node_tree

CAMERA_NAME = "OI Camera"
FRAME_MARGIN = 1.08       # bounding boxes grown by this factor around their centre before fitting
VIEW_DIRECTION = (0.55, -1.0, 0.42)  # from the scene's centre towards the camera
BACKGROUND = (0.8, 0.82, 0.86)       # linear RGB of the world behind the objects
CYCLES_SAMPLES = 16  # samples per pixel: antialiasing only, the shading below has no noise
SHADE = 0.3          # Cycles: an attribute colour darkens by this fraction at grazing view


def clear_scene():
    """Empty the current scene (the factory cube, light and camera) and purge orphan data.

    Not read_factory_settings: inside Blender that would disable the extension running this.
    """
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    bpy.data.orphans_purge(do_local_ids=True, do_linked_ids=True, do_recursive=True)


def world_bounding_corners(objects):
    """(8 * len(objects), 3) world-space corners of the objects' bounding boxes."""
    corners = [np.array([obj.matrix_world @ Vector(c) for c in obj.bound_box]) for obj in objects]
    return np.concatenate(corners) if corners else np.zeros((0, 3))


def visible_objects(scene):
    return [obj for obj in scene.objects
            if obj.type in {"MESH", "SURFACE", "CURVE"} and not obj.hide_render]


def frame_camera(scene, objects=None, direction=VIEW_DIRECTION, lens=50.0):
    """Create or reuse the camera CAMERA_NAME, looking along -direction at all objects' boxes."""
    bpy.context.view_layer.update()  # matrix_world is stale after moving objects
    corners = world_bounding_corners(visible_objects(scene) if objects is None else objects)
    if len(corners) == 0:
        raise ValueError("nothing to frame: the scene has no visible objects")
    centre = 0.5 * (corners.min(axis=0) + corners.max(axis=0))
    corners = centre + FRAME_MARGIN * (corners - centre)
    camera = _camera_object(scene, lens)
    forward = -Vector(direction).normalized()
    camera.rotation_euler = forward.to_track_quat("-Z", "Y").to_euler()
    camera.location = Vector(centre) - forward * float(np.ptp(corners, axis=0).max() * 3)
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    location, _scale = camera.camera_fit_coords(depsgraph, corners.reshape(-1).tolist())
    camera.location = location
    camera.data.clip_start = 0.01 * float(np.ptp(corners, axis=0).max())
    camera.data.clip_end = 100.0 * float(np.ptp(corners, axis=0).max())
    bpy.context.view_layer.update()
    return camera


def _camera_object(scene, lens):
    camera = bpy.data.objects.get(CAMERA_NAME)
    if camera is None or camera.type != "CAMERA":
        camera = bpy.data.objects.new(CAMERA_NAME, bpy.data.cameras.new(CAMERA_NAME))
    if camera.name not in scene.collection.objects:
        scene.collection.objects.link(camera)
    camera.data.lens = lens
    scene.camera = camera
    return camera


def setup_workbench(scene, color_type="OBJECT", resolution=(960, 540)):
    """Workbench with studio light, soft shadows and cavity; colour from `color_type`
    ('OBJECT': each object's colour, 'VERTEX': the active colour attribute, 'MATERIAL'). No
    specular highlights: they whiten a map's colours, and Blender 4.2.23 and 4.5.18 light a
    flat legend panel's specular differently (up to 9/255 at its far end)."""
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.display.render_aa = "8"
    shading = scene.display.shading
    shading.light = "STUDIO"
    shading.studio_light = "Default"
    shading.color_type = color_type
    shading.show_specular_highlight = False
    shading.show_shadows = True
    shading.shadow_intensity = 0.35
    shading.show_cavity = True
    shading.cavity_type = "WORLD"
    shading.show_object_outline = False
    scene.display.light_direction = (0.45, -0.35, 0.82)
    scene.display.shadow_shift = 0.1
    scene.display.shadow_focus = 0.2
    if scene.world is None:
        scene.world = bpy.data.worlds.new("OI World")
    scene.world.color = BACKGROUND
    scene.view_settings.view_transform = "Standard"


def frame_attribute_colours(scene, objects, direction, resolution=(960, 540)):
    """Workbench showing the active colour attribute of `objects` (a diagnostic picture), no
    shadows (a legend drawn in camera space must cast none), the camera looking along
    -direction at them; returns the camera."""
    setup_workbench(scene, "VERTEX", resolution)
    scene.display.shading.show_shadows = False
    return frame_camera(scene, objects, direction=direction)


def render_png(path, scene=None, color_type="OBJECT", resolution=(960, 540), objects=None):
    """Render the scene with Workbench to the PNG `path`, framing `objects` (default: all
    visible ones); return the path, resolved, as a string."""
    scene = scene or bpy.context.scene
    setup_workbench(scene, color_type, resolution)
    frame_camera(scene, objects)
    return write_png(scene, path)


def write_png(scene, path):
    """Render `scene` as it is set up to the PNG `path` (its folder made when missing); return
    the path, resolved, as a string. An OSError (EIO) when the file is not a whole PNG after the
    render: Blender only says so on its console (a full disk, a file-size limit), it raises
    nothing.

    The pictures are opaque (no transparent film), so the PNG is RGB: with an RGBA one, 4.5's
    Workbench writes alpha 254/255 on every pixel (4.2 and 5.0: 255)."""
    path = pathlib.Path(path).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True, scene=scene.name)
    if not whole_png(path):
        raise OSError(errno.EIO, "Blender wrote no whole picture (is the disk full?)", str(path))
    return str(path)


def whole_png(path):
    """Whether the file is a PNG with its end chunk (IEND): written whole."""
    try:
        data = pathlib.Path(path).read_bytes()
    except OSError:
        return False
    return data.startswith(b"\x89PNG\r\n\x1a\n") and data[-12:-4] == b"\x00\x00\x00\x00IEND"


def setup_cycles(scene, shaded, unlit, attribute, samples=CYCLES_SAMPLES, shaded_material=None):
    """Cycles on the CPU showing the colour attribute `attribute` of the objects as it is.

    A diagnostic picture must show its map's colours, so no light source takes part: the
    `shaded` objects emit their colour c darkened towards grazing view, c * (1 - SHADE * f)
    with the Layer Weight facing f = 1 - |N . I| (exactly c where the surface faces the camera,
    the same hue everywhere: the shape shows without changing what the colour says); the
    `unlit` ones (a legend) emit c. Emission alone has no noise, so the samples only
    antialias, denoising is off and no ray bounces. The camera sees the world as BACKGROUND
    (with the Standard view transform of setup_workbench, the PNG holds these colours).
    shaded_material: what the shaded objects get instead (a colour computed per pixel:
    bridge.zebra_shader), made with `emission_material`."""
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 0
    _world_background(scene)
    for objects, material in ((shaded, shaded_material or _attribute_emission(attribute, SHADE)),
                              (unlit, _attribute_emission(attribute, 0.0))):
        for obj in objects:
            obj.data.materials.clear()
            obj.data.materials.append(material)


def _world_background(scene):
    """The world's Background node: BACKGROUND at strength 1, linked to the world output."""
    if scene.world is None:
        scene.world = bpy.data.worlds.new("OI World")
    tree = node_tree(scene.world)
    nodes, links = tree.nodes, tree.links
    background = next((n for n in nodes if n.type == 'BACKGROUND'), None) or \
        nodes.new("ShaderNodeBackground")
    output = next((n for n in nodes if n.type == 'OUTPUT_WORLD'), None) or \
        nodes.new("ShaderNodeOutputWorld")
    background.inputs["Color"].default_value = (*BACKGROUND, 1.0)
    background.inputs["Strength"].default_value = 1.0
    links.new(background.outputs["Background"], output.inputs["Surface"])


def _attribute_emission(attribute, shading):
    """Emission of the colour attribute times (1 - shading * facing); made once, by name."""
    def colour_of(nodes, links):
        colour = nodes.new("ShaderNodeAttribute")
        colour.attribute_type, colour.attribute_name = 'GEOMETRY', attribute
        return colour.outputs["Color"]
    name = f"OI {attribute} emission" + (f" shaded {shading:g}" if shading else "")
    return emission_material(name, colour_of, shading)


def emission_material(name, colour_of, shading):
    """The material `name` (made once: an existing one is returned as it is) emitting the
    colour socket colour_of(nodes, links) builds, times (1 - shading * facing) (Layer Weight
    facing = 1 - |N . I|: the colour itself where the surface faces the camera); not a light
    (emission sampling off: nothing is lit by it)."""
    material = bpy.data.materials.get(name)
    if material is not None:
        return material
    material = bpy.data.materials.new(name)
    material.cycles.emission_sampling = 'NONE'  # not a light: nothing is lit by it
    tree = node_tree(material)
    nodes, links = tree.nodes, tree.links
    for node in [n for n in nodes if n.type != 'OUTPUT_MATERIAL']:
        nodes.remove(node)
    output = next(n for n in nodes if n.type == 'OUTPUT_MATERIAL')
    colour = colour_of(nodes, links)
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Strength"].default_value = 1.0
    links.new(emission.outputs["Emission"], output.inputs["Surface"])
    if not shading:
        links.new(colour, emission.inputs["Color"])
        return material
    facing = nodes.new("ShaderNodeLayerWeight")
    facing.inputs["Blend"].default_value = 0.5  # Facing = 1 - |N . I|
    shade = nodes.new("ShaderNodeMath")
    shade.operation = 'MULTIPLY_ADD'           # facing * (-shading) + 1
    shade.inputs[1].default_value, shade.inputs[2].default_value = -shading, 1.0
    links.new(facing.outputs["Facing"], shade.inputs[0])
    scaled = nodes.new("ShaderNodeVectorMath")
    scaled.operation = 'SCALE'
    links.new(colour, scaled.inputs["Vector"])
    links.new(shade.outputs["Value"], scaled.inputs["Scale"])
    links.new(scaled.outputs["Vector"], emission.inputs["Color"])
    return material
