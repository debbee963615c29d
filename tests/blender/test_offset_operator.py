"""The offset operator's behaviour common to every method: it refuses what it cannot offset,
with a message, and leaves the scene as it was (a selection without exact data:
tests/blender/test_nurbs_selection.py)."""
import pytest

from ..support import last_result, offset_bottle, run_command


def scene_state(bpy):
    return sorted(bpy.data.objects.keys()), len(bpy.data.meshes), len(bpy.data.curves)


def test_a_method_that_fails_changes_nothing(bpy, addon, monkeypatch):
    bpy.ops.surface.primitive_nurbs_surface_sphere_add()
    bpy.ops.offset_inspector.convert()
    sphere = bpy.context.object
    stored = sphere["offset_inspector_data"]
    before = scene_state(bpy)
    from dataclasses import replace
    methods = addon.core.methods

    def failing(entities, distance, tolerance, **options):
        raise addon.core.errors.InputError("elber: this run fails on purpose")
    monkeypatch.setitem(methods._BY_NAME, "elber", replace(methods.method("elber"),
                                                           offset_entities=failing))
    with pytest.raises(RuntimeError, match="elber: this run fails on purpose"):
        bpy.ops.offset_inspector.offset(method='ELBER', distance=0.5, tolerance=1e-3)
    assert scene_state(bpy) == before
    assert sphere["offset_inspector_data"] == stored


def test_tolerance_0_is_the_batch_rule_relative_to_the_model(bpy, addon, tmp_path):
    """The operator's default tolerance 0 hands None to core.offset, as the batch does without
    --tolerance: 1e-3 of the bounding-box diagonal, recorded in meta and the last result."""
    from offset_inspector.core.formats import exchange
    from offset_inspector.core.splines.bspline import bounding_box_diagonal
    op = bpy.ops.offset_inspector.offset
    assert op.get_rna_type().properties["tolerance"].default == 0.0
    bpy.ops.surface.primitive_nurbs_surface_surface_add(radius=40.0)  # diagonal 174: auto 0.17
    (surface,) = addon.bridge.nurbs_read.exact_entities(bpy.context.object)
    assert op(method='ELBER', distance=2.0) == {'FINISHED'}
    (result,) = addon.bridge.nurbs_read.load(bpy.context.object)
    auto = 1e-3 * bounding_box_diagonal(surface)
    assert auto > 0.1 and result.meta["tolerance"] == pytest.approx(auto, rel=1e-12)
    assert result.meta["certified_bound"] <= result.meta["tolerance"]
    assert last_result(bpy)[1][result.name]["tolerance"] == result.meta["tolerance"]

    source, out = tmp_path / "surface.json", tmp_path / "offset.json"
    exchange.write(source, [surface])
    done = run_command("offset", source, "--method", "elber", "--distance", "2", "-o", out)
    assert done.returncode == 0, done.stderr
    (batch,) = exchange.read(out)
    assert batch.meta["tolerance"] == result.meta["tolerance"]  # one rule for both

    assert op(method='ELBER', distance=2.0, tolerance=0.5) == {'FINISHED'}  # a length is one
    assert addon.bridge.nurbs_read.load(bpy.context.object)[0].meta["tolerance"] == 0.5


def test_tolerance_0_of_a_pair_is_relative_to_both_surfaces(bpy, addon, tmp_path):
    from offset_inspector.core.splines.bspline import bounding_box_diagonal
    sources, _, _, offsets = offset_bottle(bpy, tmp_path / "bottle.json", 'PAIR', 5.0, 0.0)
    bases = [e for obj in sources for e in addon.bridge.nurbs_read.load(obj)]
    auto = 1e-3 * bounding_box_diagonal(*bases)  # the bottle, 80 across
    for entity in offsets:
        assert entity.meta["tolerance"] == pytest.approx(auto, rel=1e-12)
        assert last_result(bpy)[1][entity.name]["tolerance"] == entity.meta["tolerance"]
