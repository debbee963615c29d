"""The exact method on Blender's own NURBS primitives, in the real bpy: the sphere (radius 2),
torus, cylinder and a surface patch with a control point moved, converted, approximated by the
C1 quadratic spline (Bastl Section 5, default grid) and offset triangle by triangle (Algorithms
1-3). Every piece point inside its trim lies at exactly |d| from its triangle along +-a_u x a_v
as asked, every a + d N of the triangle is covered, no piece without area. The whole surfaces
take tens of seconds (speed is a later slice of issue 15): a few triangles of each, among them
the ones that went wrong (the core tests hold them written down; here they are checked to be
what the engine makes of Blender's splines).
"""
import numpy as np
import pytest

from ..core.methods.bastl.test_exact_offset import (SPHERE_3, SPHERE_28, TORUS_5, TORUS_10,
                                                    TORUS_22, TORUS_55, assert_covers,
                                                    assert_exact)


@pytest.fixture
def spline_of(bpy):
    """spline_of(primitive, edit=None, **options): Blender's primitive added (edit(obj) run on
    it), converted by the extension's operator, and its quadratic spline's triangles."""
    from offset_inspector.bridge import nurbs_read
    from offset_inspector.core.methods.bastl import quadratic_spline

    def make(primitive, edit=None, **options):
        getattr(bpy.ops.surface, f"primitive_nurbs_surface_{primitive}_add")(**options)
        obj = bpy.context.object
        if edit is not None:
            edit(obj)
        assert bpy.ops.offset_inspector.convert() == {'FINISHED'}
        (surface,) = nurbs_read.exact_entities(obj)
        return quadratic_spline.approximate(surface, collapse_poles=False)  # as written down
    return make


def lift_a_point(obj):
    point = obj.data.splines[0].points[5]
    x, y, z, w = point.co
    point.co = (x, y, z + 1.0, w)


def offsets_are_exact(triangle, distances):
    from offset_inspector.core.methods.bastl import exact_offset
    for distance in distances:
        pieces = exact_offset.offset_patch(triangle, distance)
        assert not any(p.meta.get("flags") for p in pieces)
        assert_exact(triangle, pieces, distance, steps=30)
        assert_covers(triangle, pieces, distance, steps=24)


def test_the_core_tests_triangles_are_blender_s(spline_of):
    """The core tests' triangles were written down from Blender's splines before the spline
    kept seams closed (5fd6388): closing them moved the triangles by up to 0.056 (the gaps the
    free fit had left at the seams: the torus's 0.056), no more; these triangles, and the
    ones of today's fit (test below), are offset exactly."""
    sphere = spline_of("sphere", radius=2.0)
    torus = spline_of("torus")
    assert len(sphere) == 48 and len(torus) == 64
    for triangles, number, points in ((sphere, 3, SPHERE_3), (sphere, 28, SPHERE_28),
                                      (torus, 5, TORUS_5), (torus, 10, TORUS_10),
                                      (torus, 22, TORUS_22)):
        np.testing.assert_allclose(triangles[number].points, points, atol=0.06, rtol=0)


def test_sphere_torus_cylinder_and_edited_patch_triangles_offset_exactly(spline_of):
    """Sphere 28 (was over its edge u + v = 1) at d = +-0.5 (a positive d is inwards for
    Blender's sphere: its a_u x a_v points in), torus 5 (a parabolic line just outside an
    edge) at +-0.1, cylinder 4 (3 pieces), the edited patch's triangles 0 and 5 next to its
    lifted point, at +-0.1."""
    offsets_are_exact(spline_of("sphere", radius=2.0)[28], (0.5, -0.5))
    offsets_are_exact(spline_of("torus")[5], (0.1, -0.1))
    offsets_are_exact(spline_of("cylinder")[4], (0.1, -0.1))
    patch = spline_of("surface", edit=lift_a_point)
    for number in (0, 5):
        offsets_are_exact(patch[number], (0.1, -0.1))


def test_blender_s_float32_torus_has_no_flagged_triangle(spline_of):
    """Blender's torus as Blender stores it (float32 control points), at the default 4 x 4
    grid: triangle 55 is the core tests' TORUS_55 (its parabolic polynomial's tiny top terms
    gave a false line across it: 32 parts left out, flagged), offset in one exact covering
    piece at d = +-0.1; and no triangle of the 64 is flagged."""
    from offset_inspector.core.methods.bastl import exact_offset
    torus = spline_of("torus")
    np.testing.assert_allclose(torus[55].points, TORUS_55, atol=1e-12, rtol=0)
    offsets_are_exact(torus[55], (0.1, -0.1))
    for triangle in torus:
        pieces = exact_offset.offset_patch(triangle, 0.1)
        assert not any(p.meta.get("flags") for p in pieces), triangle.name


def test_the_engine_tests_blender_sphere_is_blender_s(bpy):
    """tests/support.blender_sphere, which the engine tests use for Blender's own sphere
    parameterisation (poles, the wrapped seam), is the sphere Blender adds (float32 apart)."""
    from offset_inspector.bridge import nurbs_read
    from ..support import blender_sphere
    bpy.ops.surface.primitive_nurbs_surface_sphere_add(radius=2.0)
    (real,) = nurbs_read.exact_entities(bpy.context.object)
    ours = blender_sphere(2.0)
    assert real.degree == ours.degree
    for a, b in zip(real.knots, ours.knots):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(real.points, ours.points, atol=1e-6, rtol=0)
    np.testing.assert_allclose(real.weights, ours.weights, atol=1e-6, rtol=0)
