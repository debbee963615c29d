"""The offset operator with method PAIR (Satoh et al.) on the two surfaces of the bottle,
imported from JSON: two new mesh objects on the offset, no gap and no crease reported."""
import numpy as np

from ..support import last_result, mesh_coordinates, offset_bottle


def test_pair_offsets_of_the_bottle_report_no_gap_and_no_crease(bpy, tmp_path):
    from offset_inspector.bridge import nurbs_read

    sources, stored, results, offsets = offset_bottle(bpy, tmp_path / "bottle.json", 'PAIR',
                                                      5.0, 0.1)
    for entity in offsets:
        meta = entity.meta
        assert meta["method"] == "pair" and meta["max_error"] <= 0.1 and meta["flags"] == []
        assert meta["max_gap"] <= 1e-9 * 80 and meta["max_crease_deg"] <= 1e-4
        assert entity.degree == (3, 3)
    operator, kept = last_result(bpy)
    assert operator == "Offset Surfaces" and sorted(kept) == [e.name for e in offsets]
    for entity in offsets:
        for key in ("tolerance", "max_gap", "max_crease_deg", "max_error"):
            assert kept[entity.name][key] == entity.meta[key]
    # the mesh lies on the offset: 5 beyond the body's cylinder of radius ~15.5 (z in 10..30)
    body = next(o for o in results if o.name.startswith("Body"))
    co = mesh_coordinates(body)
    middle = (co[:, 2] > 10) & (co[:, 2] < 30)
    radius = np.hypot(co[middle, 0], co[middle, 1])
    assert middle.any() and np.all(radius > 15.4 + 5 - 0.2) and np.all(radius < 16.0 + 5 + 0.2)
    assert [o[nurbs_read.PROPERTY] for o in sources] == stored
