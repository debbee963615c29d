"""The offset operator with a baseline method (INDEPENDENT) on the two surfaces of the bottle,
imported from JSON: two new mesh objects, the gap along the common boundary reported."""
import numpy as np
import pytest

from offset_inspector.core import exchange, models


@pytest.fixture
def bpy(scene):
    import bpy
    return bpy


def test_independent_offsets_of_the_bottle_report_their_gap(bpy, tmp_path):
    from offset_inspector.bridge import nurbs_read

    path = tmp_path / "bottle.json"
    exchange.write(path, models.bottle())
    assert bpy.ops.offset_inspector.import_json(filepath=str(path)) == {'FINISHED'}
    sources = sorted(bpy.context.selected_objects, key=lambda o: o.name)
    assert [o.type for o in sources] == ["SURFACE", "SURFACE"]
    stored = [o[nurbs_read.PROPERTY] for o in sources]

    assert bpy.ops.offset_inspector.offset(method='INDEPENDENT', distance=2.0,
                                           tolerance=0.2) == {'FINISHED'}
    results = sorted(bpy.context.selected_objects, key=lambda o: o.name)
    assert len(results) == 2 and not set(results) & set(sources)
    assert all(o.type == 'MESH' and len(o.data.vertices) > 0 for o in results)
    offsets = [e for o in results for e in nurbs_read.load(o)]
    assert sorted(e.name for e in offsets) == ["Body.offset", "Shoulder.offset"]
    gap = offsets[0].meta["max_gap"]
    assert gap > 1e-6 and offsets[1].meta["max_gap"] == gap  # the baseline's gap, measured
    assert all(e.meta["method"] == "independent" and e.meta["max_error"] <= 0.2 for e in offsets)
    summary = bpy.context.scene.offset_inspector.last_result
    assert f"max_gap={gap}" in summary and "max_crease_deg=" in summary
    # the mesh lies on the offset: about 2 from the bottle's axis-symmetric body where it is a
    # cylinder of radius ~15.5 (z in 5..35), beyond the source's own radius
    body = next(o for o in results if o.name.startswith("Body"))
    co = np.zeros(len(body.data.vertices) * 3)
    body.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    middle = (co[:, 2] > 10) & (co[:, 2] < 30)
    radius = np.hypot(co[middle, 0], co[middle, 1])
    assert middle.any() and np.all(radius > 15.0 + 1.5) and np.all(radius < 16.2 + 2.5)
    assert [o[nurbs_read.PROPERTY] for o in sources] == stored
