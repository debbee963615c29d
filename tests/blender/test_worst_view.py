"""The batch shows the worst value: batch.inspect.views_showing finds, among the views, one whose
picture shows the worst vertex (bridge.inspection.picture_shows: in the frame, above the legend,
the first surface on the camera's ray) and adds one when none asked for does; index.html's
caption says where it is."""
import re

import numpy as np
import pytest

RADIUS = 1.0


@pytest.fixture
def sphere_records(scene):
    """Two unit spheres side by side as batch records, drawn as their inspection objects; a
    function giving (records, objects) whose oi_gap is largest at the first sphere's point
    facing `towards` (a unit direction)."""
    from offset_inspector.batch import inspect
    from offset_inspector.bridge import inspection
    from offset_inspector.core.inspection import diagnostics, scales
    from offset_inspector.core.models import primitives

    def make(towards):
        records, objects = [], []
        for number, offset in enumerate(((0.0, 0.0, 0.0), (3.0, 0.0, 0.0))):
            sphere = primitives.sphere(RADIUS, name=f"ball{number}")
            sphere.points = sphere.points + np.asarray(offset)  # (Cartesian, weights apart)
            mesh = diagnostics.inspection_mesh([sphere], inspect.RESOLUTION_PER_SPAN)
            values = diagnostics.inspect("DRAFT", mesh)
            facing = (mesh.mesh.vertices - offset) @ np.asarray(towards) / RADIUS
            values["oi_gap"] = np.clip(facing, 0.0, None) * (2.0 if number == 0 else 1.0)
            records.append({"name": sphere.name, "entities": [sphere], "inspection": mesh,
                            "values": values})
            scale = scales.scale_of("oi_gap", values["oi_gap"], tolerance=2.0)
            objects.append(inspection.write_named(f"{sphere.name} inspection", mesh, dict(
                values, **{inspection.COLOR: scale.colours(values["oi_gap"])}), scale))
        return records, objects
    return make


def unit(vector):
    vector = np.asarray(vector, dtype=float)
    return vector / np.linalg.norm(vector)


def test_the_worst_point_is_where_the_values_are_largest(sphere_records):
    from offset_inspector.batch import inspect
    towards = unit((0.3, 1.0, 0.2))
    records, _ = sphere_records(towards)
    place = inspect.worst_place(records, "oi_gap")
    assert place["object"] == "ball0" and place["entity"] == "ball0"
    assert place["value"] == pytest.approx(2.0, abs=0.01)
    assert np.dot(unit(place["position"]), towards) > 0.99
    assert 0.0 <= min(place["uv"]) and max(place["uv"]) <= 1.0


def test_a_view_asked_for_that_shows_the_worst_point_is_kept_and_named(sphere_records):
    from offset_inspector.batch import inspect
    front = inspect.VIEWS["front"]
    records, objects = sphere_records(unit(front))
    place = inspect.worst_place(records, "oi_gap")
    views = inspect.views_showing(place, objects, {"front": front})
    assert views == {"front": front} and place["views"] == ["front"]
    assert inspect.worst_note(place).endswith(": seen in the front view")


def test_a_hidden_worst_point_gets_a_view_that_shows_it(sphere_records):
    """The worst point faces away from the front camera (the sphere hides it): the first of the
    other views that sees it, the back view, is added; asked for all four views, the front one
    is still rendered and the back one named as the one showing it."""
    from offset_inspector.batch import inspect
    front = inspect.VIEWS["front"]
    records, objects = sphere_records(-unit(front))
    place = inspect.worst_place(records, "oi_gap")
    views = inspect.views_showing(place, objects, {"front": front})
    assert list(views) == ["front", "back"] and place["views"] == ["back"] and place["added"]
    note = inspect.worst_note(place)
    assert re.match(r"worst oi_gap 1\.99\d* on ball0 \(ball0 at \(u, v\) = \([0-9.]+, [0-9.]+\), "
                    r"position \(-?[0-9.]+, -?[0-9.]+, -?[0-9.]+\)\)", note), note
    assert note.endswith(": seen in the back view (added: no view asked for shows it)")
    place = inspect.worst_place(records, "oi_gap")
    assert inspect.views_showing(place, objects, inspect.VIEWS) == inspect.VIEWS
    assert "back" in place["views"] and "front" not in place["views"]


def test_picture_shows_a_point_only_in_front_and_in_frame_above_the_legend(scene, sphere_records):
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector
    from offset_inspector.bridge import inspection
    _, objects = sphere_records(unit((0.0, 0.0, 1.0)))
    camera = inspection.frame_picture(scene, objects, (0.0, -1.0, 0.0))
    tolerance = 1e-3
    assert inspection.picture_shows(scene, camera, (0.0, -RADIUS, 0.0), tolerance)
    assert not inspection.picture_shows(scene, camera, (0.0, RADIUS, 0.0), tolerance)  # behind
    assert not inspection.picture_shows(scene, camera, (0.0, -RADIUS, -50.0), tolerance)  # out
    # a point in empty space where the legend panel is (the picture's lowest tenth, at the
    # spheres' depth: nothing on the ray, yet not shown)
    depth = world_to_camera_view(scene, camera, Vector((1.5, -RADIUS, 0.0))).z
    corners = [camera.matrix_world @ c for c in camera.data.view_frame(scene=scene)]
    low = corners[1] + 0.05 * (corners[0] - corners[1]) + 0.5 * (corners[2] - corners[1])
    forward = camera.matrix_world.to_quaternion() @ Vector((0.0, 0.0, -1.0))
    point = camera.location + (low - camera.location) * (
        depth / (low - camera.location).dot(forward))
    assert 0.0 < world_to_camera_view(scene, camera, point).y < 0.1
    assert not inspection.picture_shows(scene, camera, tuple(point), tolerance)


def test_a_worst_value_that_looks_like_zero_seeks_no_view():
    """Issue 16's inputs' 1e-15 gap: on the gap scale [0, 1e-3] the zero colour; a crease at the
    log scale's floor is "<= floor"; a draft of 0 is the diverging scale's centre."""
    from offset_inspector.batch import inspect
    from offset_inspector.core.inspection import scales
    gap = scales.scale_of("oi_gap", [1e-15], tolerance=1e-3)
    assert inspect.looks_like_zero(gap, 1e-15) and not inspect.looks_like_zero(gap, 1e-5)
    crease = scales.scale_of("oi_crease_deg", [1e-7], angle_tolerance_deg=1.0)
    assert inspect.looks_like_zero(crease, 1e-7) and not inspect.looks_like_zero(crease, 1e-3)
    draft = scales.scale_of("oi_draft_deg", [-30.0, 30.0])
    assert inspect.looks_like_zero(draft, 0.0) and not inspect.looks_like_zero(draft, -30.0)
    place = {"attribute": "oi_gap", "value": 1e-15, "object": "a", "entity": "a",
             "uv": (0.0, 1.0), "position": (1.0, 2.0, 3.0), "views": None}
    assert inspect.worst_note(place) == ("worst oi_gap 1e-15 on a (a at (u, v) = (0, 1), position "
                                         "(1, 2, 3)): it looks like zero on the scale (no view "
                                         "sought)")
