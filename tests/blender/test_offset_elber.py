"""The offset operator with method ELBER on converted Blender NURBS: a new mesh object with the
exact offset data, the certified bound in the report / panel, the source unchanged."""
import numpy as np
import pytest

from ..support import last_result


def mesh_vertices(obj):
    co = np.zeros(len(obj.data.vertices) * 3)
    obj.data.vertices.foreach_get("co", co)
    matrix = np.array(obj.matrix_world)
    return co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]


@pytest.mark.parametrize("primitive", ["sphere", "torus"])
def test_elber_offset_of_a_converted_nurbs_primitive(bpy, primitive):
    from offset_inspector.bridge import nurbs_read

    getattr(bpy.ops.surface, f"primitive_nurbs_surface_{primitive}_add")()
    bpy.ops.offset_inspector.convert()
    source = bpy.context.object
    stored = source[nurbs_read.PROPERTY]
    before = [tuple(p.co) for s in source.data.splines for p in s.points]
    (base,) = nurbs_read.load(source)

    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.2,
                                           tolerance=1e-3) == {'FINISHED'}
    (result,) = bpy.context.selected_objects
    assert result is not source and result.type == 'MESH' and len(result.data.vertices) > 0
    (offset,) = nurbs_read.load(result)
    bound = offset.meta["certified_bound"]
    assert offset.meta["method"] == "elber" and 0 <= bound <= 1e-3
    assert last_result(bpy)[1][offset.name]["certified_bound"] == bound

    # the stored exact offset is within the bound of S + 0.2 N (radially), sampled densely
    u, v = (np.linspace(*domain, 61) for domain in base.domain)
    normals, degenerate, ders = base.normals(u, v, grid=True)
    assert not degenerate.any()
    gap = np.linalg.norm(offset.evaluate(u, v, grid=True) - ders[0, 0], axis=-1)
    assert np.abs(gap - 0.2).max() <= bound + 1e-12
    # the mesh is a tessellation of that offset: its vertices lie on it
    if primitive == "sphere":
        centre = np.array(source.matrix_world)[:3, 3]
        base_radius = np.linalg.norm(base.evaluate(u, v, grid=True) - centre, axis=-1)
        assert np.ptp(base_radius) < 1e-6  # Blender's NURBS sphere is exact (float32 points)
        outward = np.sign(np.mean(np.sum(normals * (ders[0, 0] - centre), axis=-1)))
        radii = np.linalg.norm(mesh_vertices(result) - centre, axis=-1)
        expected = base_radius.mean() + 0.2 * outward  # S_u x S_v may point in or out
        assert np.abs(radii - expected).max() <= bound + 1e-5  # float32 mesh

    # the source is unchanged
    assert source[nurbs_read.PROPERTY] == stored
    assert [tuple(p.co) for s in source.data.splines for p in s.points] == before
