"""The shell preview operator on converted NURBS and its live thickness update (the panel's
shell figures: tests/blender/test_panel.py)."""
import json

import numpy as np
import pytest
import trimesh

from ..support import converted, last_result


def mesh_arrays(obj):
    """(vertices (V, 3), polygons as lists) of a mesh object, read back from Blender."""
    mesh = obj.data
    co = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    corners = np.empty(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", corners)
    sizes = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.polygons.foreach_get("loop_total", sizes)
    return co.reshape(-1, 3).astype(float), np.split(corners, np.cumsum(sizes)[:-1])


def as_trimesh(obj):
    vertices, polygons = mesh_arrays(obj)
    triangles = [(p[0], p[j], p[j + 1]) for p in polygons for j in range(1, len(p) - 1)]
    return trimesh.Trimesh(vertices, np.array(triangles), process=False)


def attribute(obj, name, width=1):
    data = obj.data.attributes[name].data
    values = np.empty(len(data) * width, dtype=np.float32)
    data.foreach_get("value" if width == 1 else "color", values)
    return values.reshape(-1, width) if width > 1 else values


def test_shell_of_a_converted_patch_is_a_closed_solid_that_follows_the_thickness(bpy, scene):
    source = converted(bpy, "surface")
    stored = source["offset_inspector_data"]
    points_before = [tuple(p.co) for s in source.data.splines for p in s.points]
    settings = scene.offset_inspector
    settings.shell_thickness = 0.25
    assert bpy.ops.offset_inspector.shell_preview() == {'FINISHED'}
    shell = bpy.data.objects[f"{source.name} shell"]
    assert shell.type == 'MESH' and json.loads(shell["oi_shell_source"]) == [source.name]
    solid = as_trimesh(shell)
    assert solid.is_watertight and solid.is_winding_consistent and solid.volume > 0
    half = len(shell.data.vertices) // 2
    first, _ = mesh_arrays(shell)
    assert np.allclose(np.linalg.norm(first[half:] - first[:half], axis=1), 0.25, atol=1e-5)

    settings.shell_thickness = 0.6  # the live update: same topology, offset half moved
    moved, _ = mesh_arrays(shell)
    assert np.array_equal(moved[:half], first[:half])
    assert np.allclose(np.linalg.norm(moved[half:] - moved[:half], axis=1), 0.6, atol=1e-5)
    direction = (moved[half:] - moved[:half]) / 0.6
    assert np.allclose(direction, (first[half:] - first[:half]) / 0.25, atol=1e-5)

    settings.shell_thickness = -0.4  # the other side: faces turned, still a closed solid
    solid = as_trimesh(shell)
    assert solid.is_watertight and solid.volume > 0
    flipped, _ = mesh_arrays(shell)
    assert np.allclose(flipped[half:] - flipped[:half], -0.4 * direction, atol=1e-5)

    settings.distance = 0.3  # the shell follows the distance while dragging it
    assert settings.shell_thickness == pytest.approx(0.3)
    assert shell["oi_shell_thickness"] == pytest.approx(0.3)
    # the source is untouched
    assert source["offset_inspector_data"] == stored
    assert [tuple(p.co) for s in source.data.splines for p in s.points] == points_before


def test_sphere_shell_highlights_cusps_beyond_the_radius_only(bpy, scene):
    source = converted(bpy, "sphere")
    settings = scene.offset_inspector
    settings.shell_follows_distance = False
    settings.shell_thickness = -0.5
    bpy.ops.offset_inspector.shell_preview()
    shell = bpy.data.objects[f"{source.name} shell"]
    assert shell["oi_cusp_vertices"] == 0
    assert np.all(attribute(shell, "oi_cusp") < 1.0)
    # Blender's sphere (radius 1) may run either way round: find the side of its centre
    vertices, _ = mesh_arrays(shell)
    half = len(vertices) // 2
    outward = np.einsum("ij,ij->i", vertices[half:] - vertices[:half], vertices[:half]).mean() > 0
    inwards = 1.0 if outward else -1.0  # the sign of d moving towards the centre (-0.5 went out)
    settings.shell_thickness = 0.9 * inwards
    assert np.all(attribute(shell, "oi_cusp") < 1.0) and shell["oi_cusp_vertices"] == 0
    settings.shell_thickness = 1.3 * inwards  # beyond the radius: it folds everywhere
    cusp = attribute(shell, "oi_cusp")
    assert np.all(cusp >= 1.0)
    assert shell["oi_cusp_vertices"] == len(cusp) // 2
    colors = attribute(shell, "oi_color", 4)
    assert np.allclose(colors, colors[0], atol=1e-6) and colors[0, 0] > 5 * colors[0, 2]
    assert shell.data.color_attributes.active_color.name == "oi_color"


def test_shell_preview_refuses_a_selection_without_surface_data(bpy):
    source = converted(bpy, "surface")
    bpy.ops.offset_inspector.shell_preview()
    shell = bpy.data.objects[f"{source.name} shell"]
    count = len(shell.data.vertices)
    bpy.ops.mesh.primitive_cube_add()  # a mesh, the only selected: no exact data
    objects = len(bpy.data.objects)
    with pytest.raises(RuntimeError, match="no exact surface data"):
        bpy.ops.offset_inspector.shell_preview()
    assert len(bpy.data.objects) == objects and len(shell.data.vertices) == count
    source.hide_set(False)
    source.select_set(True)
    bpy.context.scene.offset_inspector.shell_follows_distance = False
    bpy.context.scene.offset_inspector.shell_thickness = 0.0  # moves the shell, but no new one
    with pytest.raises(RuntimeError, match="shell thickness is 0"):
        bpy.ops.offset_inspector.shell_preview()
    assert len(bpy.data.objects) == objects and len(shell.data.vertices) == count
    source.hide_set(True)
    assert source.hide_get() and not bpy.context.object.hide_get()


def test_running_again_rebuilds_the_same_shell_object(bpy, scene):
    source = converted(bpy, "torus")
    bpy.ops.offset_inspector.shell_preview(resolution=4)
    shell = bpy.data.objects[f"{source.name} shell"]
    count = len(shell.data.vertices)
    assert source.hide_get() and shell.select_get() and not source.select_get()
    bpy.ops.offset_inspector.shell_preview(resolution=6)  # the selected shell: its source
    assert bpy.data.objects[f"{source.name} shell"] == shell
    assert len(shell.data.vertices) > count and f"{source.name} shell.001" not in bpy.data.objects


DEFAULTS = ("default_method", "default_distance", "default_tolerance", "default_shell_thickness")


def test_preferences_give_the_defaults_until_a_scene_sets_its_own(addon, scene):
    import bpy
    prefs = bpy.context.preferences.addons[addon.__name__].preferences
    settings = scene.offset_inspector
    try:
        prefs.default_method, prefs.default_shell_thickness = 'PAIR', 2.5
        prefs.default_distance, prefs.default_tolerance = -0.75, 2e-4
        assert (settings.method, settings.shell_thickness) == ('PAIR', 2.5)
        assert settings.distance == pytest.approx(-0.75)
        assert settings.tolerance == pytest.approx(2e-4)
        settings.method, settings.distance = 'EXACT', 3.0
        prefs.default_method, prefs.default_distance = 'ELBER', 9.0
        assert (settings.method, settings.distance) == ('EXACT', 3.0)
        assert settings.tolerance == pytest.approx(2e-4)  # not set in the scene: still follows
    finally:
        for name in DEFAULTS:
            prefs.property_unset(name)


def imported(bpy, tmp_path, entities):
    """The entities written to an exchange file and imported: one object each, all selected."""
    from offset_inspector.core.formats import exchange
    path = tmp_path / "surfaces.json"
    exchange.write(str(path), entities)
    assert bpy.ops.offset_inspector.import_json(filepath=str(path)) == {'FINISHED'}
    return sorted(bpy.context.selected_objects, key=lambda obj: obj.name)


def shells_in(bpy):
    return [obj for obj in bpy.data.objects if "oi_shell_source" in obj.keys()]


def test_teapot_patches_as_32_objects_weld_into_one_watertight_shell(bpy, scene, tmp_path,
                                                                    addon, capfd):
    from offset_inspector.core.formats import bpt
    from offset_inspector.core.inspection import shell as core_shell
    from ..conftest import TEAPOT
    patches = bpt.read(str(TEAPOT))
    sources = imported(bpy, tmp_path, patches)
    assert len(sources) == 32
    settings = scene.offset_inspector
    settings.shell_follows_distance = False
    settings.shell_thickness = 0.05
    capfd.readouterr()
    assert bpy.ops.offset_inspector.shell_preview() == {'FINISHED'}
    report = capfd.readouterr().out
    (shell,) = shells_in(bpy)
    assert shell.name == "teapot.00 +31 shell" and shell.select_get()
    assert json.loads(shell["oi_shell_source"]) == [obj.name for obj in sources]
    assert all(obj.hide_get() for obj in sources)
    solid = as_trimesh(shell)
    assert solid.is_watertight and solid.is_winding_consistent
    engine = core_shell.build(patches, 0.05)
    assert len(shell.data.vertices) == 2 * engine.count
    separate = sum(2 * core_shell.build([patch], 0.05).count for patch in patches)
    assert 2 * engine.count < separate
    # the teapot's free boundaries at 8 samples per span: the body's and the lid's rims (4
    # patches x 8 edges each), the spout's base and tip, the handle's two ends (2 x 8 each)
    walls = attribute(shell, "oi_shell_layer") == 2
    assert np.count_nonzero(walls) == np.count_nonzero(engine.layer == 2) == 2 * 32 + 4 * 16
    assert "Surfaces 32, Objects 32, Vertices 4164, Boundary edges walled 128" in report
    assert last_result(bpy) == ("Shell Preview", {shell.name: {
        "thickness": pytest.approx(0.05), "surfaces": 32, "objects": 32,
        "vertices": len(shell.data.vertices), "boundary_edges_walled": 128,
        "cusp_vertices": shell["oi_cusp_vertices"]}})

    first, _ = mesh_arrays(shell)
    half = len(first) // 2
    settings.shell_thickness = 0.12  # the live slider moves the welded shell
    moved, _ = mesh_arrays(shell)
    assert np.array_equal(moved[:half], first[:half])
    assert np.allclose(np.linalg.norm(moved[half:] - moved[:half], axis=1), 0.12, atol=1e-5)
    assert shell["oi_shell_thickness"] == pytest.approx(0.12)

    addon.bridge.shell_objects._cache.clear()  # as after reloading the file
    settings.shell_thickness = 0.08  # rebuilt once from all 32 sources
    rebuilt, _ = mesh_arrays(shell)
    assert len(rebuilt) == 2 * engine.count and as_trimesh(shell).is_watertight
    assert np.allclose(np.linalg.norm(rebuilt[half:] - rebuilt[:half], axis=1), 0.08, atol=1e-5)


def test_bottle_as_two_objects_gives_the_one_object_shell(bpy, scene, tmp_path, addon):
    from offset_inspector.core.models import models
    settings = scene.offset_inspector
    settings.shell_follows_distance = False
    settings.shell_thickness = 1.5
    surfaces = models.bottle()
    body, shoulder = imported(bpy, tmp_path, surfaces)  # "Body", "Shoulder"
    # one object holding both surfaces: the reference
    together = bpy.data.objects.new("bottle", bpy.data.meshes.new("bottle"))
    scene.collection.objects.link(together)
    addon.bridge.nurbs_read.store(together, surfaces)
    addon.bridge.entity_objects.select_only(bpy.context, [together])
    bpy.ops.offset_inspector.shell_preview(resolution=6)
    reference = as_trimesh(bpy.data.objects["bottle shell"])
    assert reference.is_watertight and reference.volume > 0

    for obj in (body, shoulder):  # per-object shells first, as an earlier run made them
        addon.bridge.entity_objects.select_only(bpy.context, [obj])
        bpy.ops.offset_inspector.shell_preview(resolution=6)
    singles = [bpy.data.objects[f"{obj.name} shell"] for obj in (body, shoulder)]
    addon.bridge.entity_objects.select_only(bpy.context, singles)  # they stand for their sources
    assert bpy.ops.offset_inspector.shell_preview(resolution=6) == {'FINISHED'}
    welded = bpy.data.objects["Body +1 shell"]
    assert {obj.name for obj in shells_in(bpy)} == {"bottle shell", "Body +1 shell"}
    solid = as_trimesh(welded)
    assert solid.is_watertight and solid.is_winding_consistent
    assert len(welded.data.vertices) == len(reference.vertices)
    assert solid.volume == pytest.approx(reference.volume, rel=1e-9)
    assert body.hide_get() and shoulder.hide_get()

    count = len(welded.data.vertices)  # the selected welded shell: rebuilt in place
    addon.bridge.entity_objects.select_only(bpy.context, [welded])
    bpy.ops.offset_inspector.shell_preview(resolution=8)
    assert bpy.data.objects["Body +1 shell"] == welded and len(welded.data.vertices) > count
    assert welded["oi_shell_resolution"] == 8
    assert len(shells_in(bpy)) == 2
