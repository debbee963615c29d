"""The exact_patches operator in the real bpy: a selected NURBS surface becomes one mesh of its
quadratic spline approximation (4 m n triangles, oi_patch per face), with the exact patches
stored on it; the source is untouched (a plain NURBS selection, and one without surfaces:
tests/blender/test_nurbs_selection.py)."""
import numpy as np
import pytest

from ..support import last_result


def face_attribute(mesh, name):
    values = np.zeros(len(mesh.polygons), dtype=np.int32)
    mesh.attributes[name].data.foreach_get("value", values)
    return values


def test_a_surface_becomes_its_quadratic_triangles(bpy, addon):
    bpy.ops.surface.primitive_nurbs_surface_surface_add(location=(1, 2, 3))
    bpy.ops.offset_inspector.convert()
    source = bpy.context.object
    stored = source["offset_inspector_data"]
    assert bpy.ops.offset_inspector.exact_patches(grid=(2, 3)) == {'FINISHED'}
    result = bpy.context.object
    assert result.name == f"{source.name}.quadratic" and result.type == 'MESH'
    assert source["offset_inspector_data"] == stored
    assert [o.name for o in bpy.context.selected_objects] == [result.name]
    # Every triangle gives the same number of faces, numbered by its triangle index.
    patch = face_attribute(result.data, "oi_patch")
    assert np.array_equal(np.bincount(patch), np.full(24, len(patch) // 24))
    patches = addon.bridge.nurbs_read.load(result)
    assert [p.meta["triangle"] for p in patches] == list(range(24))
    assert all(p.kind == "triangular_bezier" and p.degree == 2 for p in patches)
    assert {p.meta["role"] for p in patches} == {"approximation"}
    # The mesh vertices are the stored patches' points (float32 in Blender).
    co = np.zeros(len(result.data.vertices) * 3)
    result.data.vertices.foreach_get("co", co)
    mesh = addon.operators.exact_patches.approximation_mesh(patches)
    assert np.abs(co.reshape(-1, 3) - mesh.vertices).max() < 1e-5 * np.ptp(mesh.vertices)
    # The approximation is close to the surface it came from, and says how close.
    surface = addon.bridge.nurbs_read.load(source)[0]
    quadratic_spline = addon.core.methods.bastl.quadratic_spline
    assert np.allclose([p.meta["max_error"] for p in patches],
                       quadratic_spline.patch_distance_errors(surface, patches))
    operator, kept = last_result(bpy)
    error = max(p.meta["spline_distance"] for p in patches)
    diameter = quadratic_spline.bounding_box_diameter(surface)
    assert operator == "Exact Offset Patches" and kept == {result.name: {
        "triangles": 24, "grid": "2x3", "spline_distance": error,
        "spline_distance_percent": pytest.approx(100 * error / diameter, rel=1e-12)}}
