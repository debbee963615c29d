"""Headless Workbench renders: a camera framing every object, studio lighting, a PNG file."""
import pathlib

import bpy
import numpy as np
from mathutils import Vector

CAMERA_NAME = "OI Camera"
FRAME_MARGIN = 1.08       # bounding boxes grown by this factor around their centre before fitting
VIEW_DIRECTION = (0.55, -1.0, 0.42)  # from the scene's centre towards the camera
BACKGROUND = (0.8, 0.82, 0.86)       # linear RGB of the world behind the objects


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
    ('OBJECT': each object's colour, 'VERTEX': the active colour attribute, 'MATERIAL')."""
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.display.render_aa = "8"
    shading = scene.display.shading
    shading.light = "STUDIO"
    shading.studio_light = "Default"
    shading.color_type = color_type
    shading.show_specular_highlight = True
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


def render_png(path, scene=None, color_type="OBJECT", resolution=(960, 540), objects=None):
    """Render the scene with Workbench to the PNG `path`, framing `objects` (default: all
    visible ones); return the path as a string."""
    scene = scene or bpy.context.scene
    setup_workbench(scene, color_type, resolution)
    frame_camera(scene, objects)
    path = pathlib.Path(path).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True, scene=scene.name)
    return str(path)
