"""The offset operator with a baseline method (INDEPENDENT) on the two surfaces of the bottle,
imported from JSON: two new mesh objects, the gap along the common boundary reported."""
import numpy as np

from ..support import last_result, mesh_coordinates, offset_bottle


def test_independent_offsets_of_the_bottle_report_their_gap(bpy, tmp_path):
    from offset_inspector.bridge import nurbs_read

    sources, stored, results, offsets = offset_bottle(bpy, tmp_path / "bottle.json", 'INDEPENDENT',
                                                      2.0, 0.2)
    gap = offsets[0].meta["max_gap"]
    assert gap > 1e-6 and offsets[1].meta["max_gap"] == gap  # the baseline's gap, measured
    assert all(e.meta["method"] == "independent" and e.meta["max_error"] <= 0.2 for e in offsets)
    _, kept = last_result(bpy)
    assert kept["Body.offset"]["max_gap"] == gap and "max_crease_deg" in kept["Body.offset"]
    # the mesh lies on the offset: about 2 from the bottle's axis-symmetric body where it is a
    # cylinder of radius ~15.5 (z in 5..35), beyond the source's own radius
    body = next(o for o in results if o.name.startswith("Body"))
    co = mesh_coordinates(body)
    middle = (co[:, 2] > 10) & (co[:, 2] < 30)
    radius = np.hypot(co[middle, 0], co[middle, 1])
    assert middle.any() and np.all(radius > 15.0 + 1.5) and np.all(radius < 16.2 + 2.5)
    assert [o[nurbs_read.PROPERTY] for o in sources] == stored
