"""Offset with method EXACT in the real bpy (issue 15, "results a user can handle"): ONE object
per source surface, its pieces as one mesh told apart by oi_patch, every piece's exact data
stored on it; the quadratic spline's triangles are counted, not made offset objects (one
"<surface>.quadratic" per surface when asked); the grid is the operator's (0 x 0: the batch's
default); paint finds the pieces and their base. Bastl's Example 3 on a 1 x 1 grid (4
triangles, about a second)."""
import json

import numpy as np
import pytest

from ..support import last_result, run_command


def face_attribute(mesh, name):
    values = np.zeros(len(mesh.polygons), dtype=np.int32)
    mesh.attributes[name].data.foreach_get("value", values)
    return values


@pytest.fixture
def example3(bpy, addon, tmp_path):
    """Bastl's Example 3 surface imported (Import JSON), selected: (object, surface, file)."""
    surface = addon.core.methods.bastl.quadratic_spline.example3_surface()
    path = tmp_path / "example3.json"
    addon.core.formats.exchange.write(path, [surface])
    assert bpy.ops.offset_inspector.import_json(filepath=str(path)) == {'FINISHED'}
    return bpy.context.object, surface, path


def scene_state(bpy):
    return sorted(bpy.data.objects.keys()), len(bpy.data.meshes)


def test_exact_makes_one_object_per_surface_with_all_its_pieces(bpy, addon, example3):
    source, surface, path = example3
    stored = source["offset_inspector_data"]
    before = set(bpy.data.objects.keys())
    assert bpy.ops.offset_inspector.offset(method='EXACT', distance=0.1,
                                           grid=(1, 1)) == {'FINISHED'}
    made = set(bpy.data.objects.keys()) - before
    assert made == {"example3.offset"}  # it made 4 triangle objects + one per piece before
    obj = bpy.data.objects["example3.offset"]
    assert obj.type == 'MESH' and [o.name for o in bpy.context.selected_objects] == [obj.name]
    assert source["offset_inspector_data"] == stored
    pieces = addon.bridge.nurbs_read.load(obj)
    # the pieces are the method's, every one of them (the triangles are not offsets)
    (imported,) = addon.bridge.nurbs_read.exact_entities(source)  # (Blender's float32)
    expected = [r for r in addon.core.offset.offset([imported], "exact", 0.1, None,
                                                    grid=(1, 1))
                if r.meta.get("role") != "approximation"]
    assert [p.name for p in pieces] == [p.name for p in expected] and len(pieces) >= 4
    for piece, same in zip(pieces, expected):
        assert np.allclose(piece.points, same.points, rtol=0, atol=1e-7)  # (JSON text)
    assert {p.meta["method"] for p in pieces} == {"exact"}
    # one mesh, oi_patch = the piece's index, the faces of each piece its tessellation's
    patch = face_attribute(obj.data, "oi_patch")
    counts = [len(addon.core.inspection.tessellate.tessellate_triangular(
        p, addon.bridge.entity_objects.TRIANGLE_RESOLUTION).faces) for p in pieces]
    assert np.array_equal(np.bincount(patch, minlength=len(pieces)), counts)
    # the last result: one record, offsets and approximations counted apart
    operator, results = last_result(bpy)
    figures = results["example3.offset"]
    assert operator == "Offset Surfaces" and list(results) == ["example3.offset"]
    assert (figures["offset_pieces"], figures["approximation_triangles"], figures["grid"]) == (
        len(pieces), 4, "1x1")
    assert figures["max_error"] == max(p.meta["max_error"] for p in pieces)
    assert figures["spline_distance"] == pytest.approx(max(p.meta["spline_distance"]
                                                           for p in pieces))
    assert "approximation" not in figures

    # the same grid through the batch: the same pieces
    out = path.parent / "batch.json"
    done = run_command("offset", path, "--method", "exact", "--distance", "0.1",
                       "--grid", "1x1", "-o", out)
    assert done.returncode == 0, done.stderr
    batch = [e for e in addon.core.formats.exchange.read(out)
             if e.meta.get("role") != "approximation"]
    assert [e.name for e in batch] == [p.name for p in pieces]


def test_the_quadratic_spline_is_one_object_when_asked(bpy, addon, example3):
    before = set(bpy.data.objects.keys())
    assert bpy.ops.offset_inspector.offset(method='EXACT', distance=0.1, grid=(1, 1),
                                           keep_approximation=True) == {'FINISHED'}
    assert set(bpy.data.objects.keys()) - before == {"example3.offset", "example3.quadratic"}
    spline = bpy.data.objects["example3.quadratic"]
    triangles = addon.bridge.nurbs_read.load(spline)
    assert [t.meta["role"] for t in triangles] == ["approximation"] * 4
    assert np.array_equal(np.unique(face_attribute(spline.data, "oi_patch")), np.arange(4))
    assert [o.name for o in bpy.context.selected_objects] == ["example3.offset"]
    figures = last_result(bpy)[1]["example3.offset"]
    assert figures["approximation"] == "example3.quadratic"
    assert figures["approximation_triangles"] == 4


def test_paint_finds_the_pieces_and_their_base(bpy, addon, example3):
    """OFFSET_ERROR on the one object: every piece painted, measured against the exact offset
    of Example 3 itself (its base, found by name); within the method's own sampled figure."""
    assert bpy.ops.offset_inspector.offset(method='EXACT', distance=0.1,
                                           grid=(1, 1)) == {'FINISHED'}
    obj = bpy.context.object
    pieces = addon.bridge.nurbs_read.load(obj)
    assert bpy.ops.offset_inspector.paint(diagnostic='OFFSET_ERROR',
                                          distance=0.1) == {'FINISHED'}
    painted = bpy.data.objects["example3.offset inspection"]
    mesh = painted.data
    patch = face_attribute(mesh, "oi_patch")
    assert set(np.unique(patch)) == set(range(len(pieces)))  # every piece, told apart
    error = np.zeros(len(mesh.vertices))
    mesh.attributes["oi_offset_error"].data.foreach_get("value", error)
    trimmed = np.zeros(len(mesh.vertices), dtype=bool)
    mesh.attributes["oi_trimmed"].data.foreach_get("value", trimmed)
    inside = error[~trimmed]
    to_offset = max(p.meta["max_error_to_offset"] for p in pieces)
    assert 0 < inside.max() <= 1.01 * to_offset
    # the scale is [0, the pieces' tolerance] (core.inspection.scales), beyond it counted
    tolerance = max(p.meta["tolerance"] for p in pieces)
    assert mesh["oi_range_max"] == pytest.approx(tolerance, rel=1e-12)
    above = addon.core.inspection.scales.Scale.from_json(mesh["oi_scale"]).above
    assert above == np.sum(inside > tolerance)
    assert bpy.ops.offset_inspector.paint(diagnostic='CUSP', distance=0.1) == {'FINISHED'}
    assert mesh["oi_diagnostic"] == "oi_cusp"


@pytest.mark.parametrize("grid", [(0, 2), (3, 0)])
def test_a_grid_with_one_count_0_is_refused_and_changes_nothing(bpy, example3, grid):
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match=r"give both cell counts .* or 0 x 0 for the default"):
        bpy.ops.offset_inspector.offset(method='EXACT', distance=0.1, grid=grid)
    assert scene_state(bpy) == before


def test_grid_0_is_the_batch_default_and_other_methods_take_no_grid(bpy, addon, example3):
    """The operator's grid 0 x 0 hands None to core.offset, as the batch without --grid; a grid
    given is the grid; the other methods get none (elber refuses a grid option)."""
    offset = addon.operators.offset
    grid = bpy.ops.offset_inspector.offset.get_rna_type().properties["grid"]
    assert tuple(grid.default_array) == (0, 0)
    assert offset.core_grid((0, 0)) is None and offset.core_grid((2, 5)) == (2, 5)
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.1,
                                           grid=(2, 2)) == {'FINISHED'}
    assert "grid" not in json.dumps(last_result(bpy)[1])
